#include "conversions.hpp"

#include <cmath>

namespace rc::novelty_component {

rc::novelty::Points pointsFromXyz(const rc::FloatSeq& xyz, const std::string& argument) {
  if (xyz.size() % 3 != 0)
    throw rc::InvalidArgument(argument, "length " + std::to_string(xyz.size()) + " is not a multiple of 3");
  if (xyz.size() < 150) throw rc::InvalidArgument(argument, "fewer than 50 points");
  rc::novelty::Points p(xyz.size() / 3);
  for (size_t i = 0; i < p.size(); ++i) {
    p[i] = Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (!p[i].allFinite()) throw rc::InvalidArgument(argument, "point " + std::to_string(i) + " is not finite");
  }
  return p;
}

rc::Pose poseToSlice(const Eigen::Isometry3d& T) {
  const auto& m = T.matrix();
  return rc::Pose{m(0, 0), m(0, 1), m(0, 2), m(0, 3), m(1, 0), m(1, 1), m(1, 2), m(1, 3), m(2, 0), m(2, 1), m(2, 2), m(2, 3)};
}

Eigen::Isometry3d poseFromSlice(const rc::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix().topRows<3>() << p.m00, p.m01, p.m02, p.tx, p.m10, p.m11, p.m12, p.ty, p.m20, p.m21, p.m22, p.tz;
  return T;
}

rc::NoveltyReport reportToSlice(const rc::novelty::DetectionResult& r, int64_t stamp_us, size_t reference_points,
                                size_t current_points) {
  rc::NoveltyReport out;
  out.stampUs = stamp_us;
  out.referencePoints = int(reference_points);
  out.currentPoints = int(current_points);
  out.referenceComponents = int(r.reference_mixture.size());
  out.currentComponents = int(r.current_mixture.size());
  out.emd = r.emd;
  out.seconds = r.seconds;
  int id = 0;
  for (const auto& o : r.objects) {
    rc::Novelty n;
    n.id = id++;
    n.appeared = o.appeared;
    n.points = int(o.points.size());
    n.cx = o.centroid.x(), n.cy = o.centroid.y(), n.cz = o.centroid.z();
    n.xyz.reserve(3 * o.points.size());
    for (const auto& q : o.points) n.xyz.insert(n.xyz.end(), {q.x(), q.y(), q.z()});
    if (o.has_shape) {
      n.shape.a1 = o.shape.a.x(), n.shape.a2 = o.shape.a.y(), n.shape.a3 = o.shape.a.z();
      n.shape.e1 = o.shape.e1, n.shape.e2 = o.shape.e2;
      n.shape.worldFromObject = poseToSlice(o.shape.T_world_object);
      n.shape.residual = o.shape.residual_m;
    } else {
      n.shape.worldFromObject = poseToSlice(Eigen::Isometry3d::Identity());
      n.shape.residual = -1;
    }
    out.novelties.push_back(std::move(n));
  }
  return out;
}

std::string dataFile(const std::string& data_dir, const std::string& name) {
  if (name.empty()) throw rc::InvalidArgument("fileName", "empty");
  if (name[0] == '/' || name[0] == '\\') throw rc::InvalidArgument("fileName", "must be relative to the data folder");
  size_t start = 0;
  while (start <= name.size()) {
    const size_t end = name.find_first_of("/\\", start);
    const std::string part = name.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (part == "..") throw rc::InvalidArgument("fileName", "'..' is not allowed");
    if (end == std::string::npos) break;
    start = end + 1;
  }
  auto ends = [&](const std::string& s) {
    return name.size() >= s.size() && std::equal(s.rbegin(), s.rend(), name.rbegin(),
                                                 [](char a, char b) { return a == std::tolower(b); });
  };
  if (!ends(".ply") && !ends(".pcd")) throw rc::InvalidArgument("fileName", "must end in .ply or .pcd");
  return data_dir + "/" + name;
}

}  // namespace rc::novelty_component
