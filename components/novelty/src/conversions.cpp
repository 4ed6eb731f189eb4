#include "conversions.hpp"

#include <rc/io/output_path.hpp>
#include <rc/runtime/pose.hpp>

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
      n.shape.worldFromObject = rc::runtime::toSlice(o.shape.T_world_object);
      n.shape.residual = o.shape.residual_m;
    } else {
      n.shape.worldFromObject = rc::runtime::toSlice(Eigen::Isometry3d::Identity());
      n.shape.residual = -1;
    }
    out.novelties.push_back(std::move(n));
  }
  return out;
}

std::string dataFile(const std::string& data_dir, const std::string& name) {
  try {
    return rc::io::safeOutputPath(data_dir, name);
  } catch (const rc::io::OutputPathError& e) {
    throw rc::InvalidArgument("fileName", e.what());
  }
}

}  // namespace rc::novelty_component
