#include <rc/io/cloud.hpp>
#include <rc/io/pcd.hpp>
#include <rc/mapping/map_io.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <sstream>

namespace rc::mapping {

rc::io::Cloud mapToCloud(const MapPoints& m) {
  rc::io::Cloud c;
  const size_t n = m.size();
  c.x.resize(n);
  c.y.resize(n);
  c.z.resize(n);
  c.red.resize(n);
  c.green.resize(n);
  c.blue.resize(n);
  for (size_t i = 0; i < n; ++i) {
    c.x[i] = m.xyz[i].x();
    c.y[i] = m.xyz[i].y();
    c.z[i] = m.xyz[i].z();
    c.red[i] = m.rgb[3 * i];
    c.green[i] = m.rgb[3 * i + 1];
    c.blue[i] = m.rgb[3 * i + 2];
  }
  c.property("temperature") = m.temperature_c;
  std::vector<float>& count = c.property("count");
  for (size_t i = 0; i < n; ++i) count[i] = float(m.count[i]);
  std::ostringstream h;
  h << "rc-map 1\nvoxel_m " << m.voxel_m;
  c.comment = h.str();
  return c;
}

void saveMap(const std::string& path, const MapPoints& m) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
  if (ext != ".ply" && ext != ".pcd") throw MappingError("map file '" + path + "': the name must end in .ply or .pcd");
  rc::io::writeCloud(path, mapToCloud(m));
}

rc::io::Json posesJson(const std::vector<SweepPose>& poses, const std::string& mode, int keyframes, int loops) {
  using rc::io::Json;
  auto pose = [](const Eigen::Isometry3d& T) {
    double m[12];
    poseTo12(T, m);
    Json a = Json::array();
    for (double v : m) a.push(Json::sig(v, 9));
    return a;
  };
  Json j = Json::object();
  j.set("mode", mode).set("keyframes", keyframes).set("loop_closures", loops);
  Json& sweeps = j["sweeps"] = Json::array();
  for (const auto& p : poses)
    sweeps.push(Json::object()
                    .set("sweep_id", p.sweep_id)
                    .set("stamp_us", p.stamp_us)
                    .set("keyframe", p.keyframe)
                    .set("T_world_robot", pose(p.T_world_robot))
                    .set("T_world_robot_odometry", pose(p.T_world_robot_odometry)));
  return j;
}

}  // namespace rc::mapping
