#include <rc/calibration/placement_rig.hpp>

#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rc::calibration {

void PlacementMotions::addOdometry(int64_t stamp_us, const Eigen::Isometry3d& T_odom_robot) {
  if (!T_odom_robot.matrix().allFinite())
    throw CalibrationError(CalibrationError::Kind::InvalidInput,
                           "PlacementMotions::addOdometry: non-finite pose at stamp " + std::to_string(stamp_us) + " us");
  // After every reading with a stamp <= stamp_us: in order, an append.
  const auto at = std::upper_bound(odom_stream_.begin(), odom_stream_.end(), stamp_us,
                                   [](int64_t s, const auto& a) { return s < a.first; });
  odom_stream_.insert(at, {stamp_us, T_odom_robot});
}

Eigen::Isometry3d PlacementMotions::odometryAt(int64_t t) const {
  if (odom_stream_.empty()) return Eigen::Isometry3d::Identity();
  const auto it = std::lower_bound(odom_stream_.begin(), odom_stream_.end(), t,
                                   [](const auto& a, int64_t s) { return a.first < s; });
  if (it == odom_stream_.begin()) return it->second;
  if (it == odom_stream_.end()) return std::prev(it)->second;
  const auto& a = *std::prev(it);
  const auto& b = *it;
  const double f = b.first > a.first ? double(t - a.first) / double(b.first - a.first) : 0.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(a.second.rotation()).slerp(f, Eigen::Quaterniond(b.second.rotation())).toRotationMatrix();
  T.translation() = (1 - f) * a.second.translation() + f * b.second.translation();
  return T;
}

void PlacementMotions::addSweepStamps(int sweep_id, int64_t start_us, const std::vector<int64_t>& stamps_us) {
  if (stamps_us.empty() || odom_stream_.empty()) return;
  double mean_us = 0;  // relative to the start: no overflow, no loss
  for (auto st : stamps_us) mean_us += double(st - start_us);
  mean_us /= double(stamps_us.size());
  start_mid_[sweep_id] = odometryAt(start_us).inverse() * odometryAt(start_us + int64_t(std::llround(mean_us)));
}

void PlacementMotions::addSweep(int sweep_id, const Eigen::Isometry3d& T_world_robot_odometry) {
  odometry_[sweep_id] = T_world_robot_odometry;
}

bool PlacementMotions::addRegistration(int source_id, int target_id, const Eigen::Isometry3d& T_target_source) {
  const auto s = odometry_.find(source_id), t = odometry_.find(target_id);
  if (s == odometry_.end() || t == odometry_.end()) return false;
  MotionPair p{t->second.inverse() * s->second, T_target_source};
  const auto mt = start_mid_.find(target_id), ms = start_mid_.find(source_id);
  if (mt != start_mid_.end() && ms != start_mid_.end()) {  // else both at their starts
    p.target_start_mid = mt->second;
    p.source_start_mid = ms->second;
  }
  pairs_.push_back(p);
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
  start_mid_.clear();
  odom_stream_.clear();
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

void rewriteRigKeys(const std::string& in_path, const std::string& out_path,
                    const std::vector<std::pair<std::string, std::string>>& values, const std::vector<std::string>& comment) {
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
}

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
  rewriteRigKeys(in_path, out_path, values, comment);
  return c;
}

}  // namespace rc::calibration
