#include <rc/calibration/placement_rig.hpp>

#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rc::calibration {

void PlacementMotions::addSweep(int sweep_id, const Eigen::Isometry3d& T_world_robot_odometry) {
  odometry_[sweep_id] = T_world_robot_odometry;
}

bool PlacementMotions::addRegistration(int source_id, int target_id, const Eigen::Isometry3d& T_target_source) {
  const auto s = odometry_.find(source_id), t = odometry_.find(target_id);
  if (s == odometry_.end() || t == odometry_.end()) return false;
  pairs_.push_back({t->second.inverse() * s->second, T_target_source});
  return true;
}

double PlacementMotions::turnedRad() const {
  double sum = 0;
  for (const auto& p : pairs_) sum += Eigen::AngleAxisd(p.odometry.rotation()).angle();
  return sum;
}

double PlacementMotions::drivenM() const {
  double sum = 0;
  for (const auto& p : pairs_) sum += p.odometry.translation().norm();
  return sum;
}

void PlacementMotions::clear() {
  odometry_.clear();
  pairs_.clear();
  rejected_ = loops_ = 0;
}

LaserPlacedMounts placeMounts(const LaserPlacedMounts& m, const Eigen::Isometry3d& C) {
  LaserPlacedMounts out;
  out.T_robot_head = C * m.T_robot_head;
  out.T_robot_rgb = C * m.T_robot_rgb;
  out.T_robot_pan = C * m.T_robot_pan;
  return out;
}

namespace {

std::string poseText(const Eigen::Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.8f %.8f %.8f", v[0], v[1], v[2], v[3], v[4], v[5]);
  return buf;
}

// The key a properties line sets ("" for comments and blank lines).
std::string keyOf(const std::string& line) {
  size_t i = 0;
  while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
  if (i == line.size() || line[i] == '#') return "";
  const size_t eq = line.find('=', i);
  if (eq == std::string::npos) return "";
  size_t e = eq;
  while (e > i && std::isspace(static_cast<unsigned char>(line[e - 1]))) --e;
  return line.substr(i, e - i);
}

}  // namespace

RigCorrection correctRigFile(const std::string& in_path, const std::string& out_path, const Eigen::Isometry3d& X,
                             const std::vector<std::string>& comment) {
  auto keys = rc::geometry::PropertiesFile::load(in_path);
  RigCorrection c;
  c.before.T_robot_head = rc::geometry::readRig(keys).T_robot_head;
  c.before.T_robot_rgb = rc::geometry::readCameraMount(keys).T_robot_body;
  c.before.T_robot_pan = rc::geometry::readThermalMount(keys).T_robot_pan;
  c.after = placeMounts(c.before, X.inverse());
  const std::vector<std::pair<std::string, std::string>> values = {
      {"Rig.RobotFromHead", poseText(c.after.T_robot_head)},
      {"Rig.Camera.RobotFromCamera", poseText(c.after.T_robot_rgb)},
      {"Rig.Thermal.RobotFromPan", poseText(c.after.T_robot_pan)}};
  std::ifstream in(in_path);
  if (!in) throw rc::geometry::RigError("cannot read rig file '" + in_path + "'");
  std::ostringstream out;
  for (const auto& l : comment) out << "# " << l << "\n";
  std::vector<bool> written(values.size(), false);
  std::string line;
  while (std::getline(in, line)) {
    const std::string k = keyOf(line);
    bool replaced = false;
    for (size_t i = 0; i < values.size(); ++i)
      if (k == values[i].first) {
        if (!written[i]) out << k << "=" << values[i].second << "\n";  // a repeated key: the last wins in
        written[i] = true;                                               // the reader; one line here
        replaced = true;
      }
    if (!replaced) out << line << "\n";
  }
  for (size_t i = 0; i < values.size(); ++i)
    if (!written[i]) out << values[i].first << "=" << values[i].second << "\n";
  const std::string text = out.str();
  std::ofstream f(out_path, std::ios::trunc);
  if (!(f << text) || !f.flush()) throw std::runtime_error("cannot write rig file '" + out_path + "'");
  return c;
}

}  // namespace rc::calibration
