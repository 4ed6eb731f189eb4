#include <rc/geometry/rig.hpp>

#include <cstdint>
#include <fstream>
#include <sstream>

namespace rc::geometry {

void ActuatorLimits::validate() const {
  if (kind != "nodding" && kind != "rotating") throw RigError("Rig.Kind must be 'nodding' or 'rotating', got '" + kind + "'");
  if (kind == "nodding" && !(min_rad < max_rad)) throw RigError("Rig.Actuator.MinAngle must be below Rig.Actuator.MaxAngle");
  if (!(max_speed_rad_s > 0)) throw RigError("Rig.Actuator.MaxSpeed must be > 0");
  if (!(max_accel_rad_s2 > 0)) throw RigError("Rig.Actuator.MaxAccel must be > 0");
  if (!(encoder_resolution_rad >= 0)) throw RigError("Rig.Actuator.EncoderResolution must be >= 0");
  if (!(reading_period_s > 0 && reading_period_s <= 0.1)) throw RigError("Rig.Actuator.ReadingPeriod must be in (0, 0.1] s");
}

namespace {
Isometry3d pose(RigKeys& keys, const std::string& key, const std::string& def) {
  try {
    return parseXyzRpy(keys.str(key, def));
  } catch (const std::invalid_argument& e) {
    throw RigError("config key '" + key + "' in " + keys.source() + ": " + e.what());
  }
}
}  // namespace

Rig readRig(RigKeys& keys) {
  Rig rig;
  const std::string kind = keys.str("Rig.Kind", "nodding");
  rig.actuator.kind = kind;
  if (kind == "rotating") {
    rig.chain = KinematicChain::rotating(keys.number("Rig.Beta", 60.0 * M_PI / 180.0), keys.number("Rig.L", 0.05));
    rig.actuator.min_rad = 0.0;
    rig.actuator.max_rad = 2 * M_PI;
    rig.actuator.max_speed_rad_s = 180.0 * 2 * M_PI / 60.0;  // 180 rpm
    rig.actuator.max_accel_rad_s2 = 20.0;
    rig.actuator.encoder_resolution_rad = 2 * M_PI / 4096.0;
  } else if (kind == "nodding") {
    rig.chain = KinematicChain::nodding();
  } else {
    throw RigError("config key 'Rig.Kind' in " + keys.source() + " must be 'nodding' or 'rotating', got '" + kind + "'");
  }
  rig.chain.T_head_joint = pose(keys, "Rig.HeadFromJoint", "0 0 0 0 0 0");
  if (keys.has("Rig.JointFromLaser")) rig.chain.T_joint_laser = pose(keys, "Rig.JointFromLaser", "0 0 0 0 0 0");
  if (keys.has("Rig.JointAxis")) {
    std::istringstream in(keys.str("Rig.JointAxis", ""));
    double x, y, z;
    if (!(in >> x >> y >> z)) throw RigError("config key 'Rig.JointAxis' in " + keys.source() + " must be three numbers");
    rig.chain.axis = Eigen::Vector3d(x, y, z).normalized();
  }
  rig.T_robot_head = pose(keys, "Rig.RobotFromHead", "0 0 0.5 0 0 0");
  auto& a = rig.actuator;
  a.min_rad = keys.number("Rig.Actuator.MinAngle", a.min_rad);
  a.max_rad = keys.number("Rig.Actuator.MaxAngle", a.max_rad);
  a.max_speed_rad_s = keys.number("Rig.Actuator.MaxSpeed", a.max_speed_rad_s);
  a.max_accel_rad_s2 = keys.number("Rig.Actuator.MaxAccel", a.max_accel_rad_s2);
  a.encoder_resolution_rad = keys.number("Rig.Actuator.EncoderResolution", a.encoder_resolution_rad);
  a.reading_period_s = keys.number("Rig.Actuator.ReadingPeriod", a.reading_period_s);
  a.validate();
  try {
    rig.chain.validate();
  } catch (const std::exception& e) {
    throw RigError(std::string(e.what()) + " (Rig.* keys in " + keys.source() + ")");
  }
  return rig;
}

Isometry3d CameraMount::T_body_optical() const {
  Isometry3d T = Isometry3d::Identity();
  // optical z = body x, optical x = -body y, optical y = -body z
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  if (portrait) T.linear() = T.linear() * Rz(M_PI / 2);
  return T;
}

CameraMount readCameraMount(RigKeys& keys) {
  CameraMount m;
  m.T_robot_body = pose(keys, "Rig.Camera.RobotFromCamera", "0.10 0 0.75 0 0 0");
  m.portrait = keys.flag("Rig.Camera.Portrait", false);
  m.width = keys.integer("Rig.Camera.Width", 640);
  m.height = keys.integer("Rig.Camera.Height", 480);
  m.hfov_rad = keys.number("Rig.Camera.HFov", 60.0 * M_PI / 180.0);
  if (m.width < 1 || m.height < 1 || !(m.hfov_rad > 0 && m.hfov_rad < M_PI))
    throw RigError("Rig.Camera.Width/Height/HFov in " + keys.source() + " are out of range");
  return m;
}

ThermalMount readThermalMount(RigKeys& keys) {
  ThermalMount t;
  t.T_robot_pan = pose(keys, "Rig.Thermal.RobotFromPan", "0 0 0.85 0 0 0");
  t.camera.T_robot_body = pose(keys, "Rig.Thermal.PanFromCamera", "0.03 0 0.05 0 0 0");
  t.camera.portrait = keys.flag("Rig.Thermal.Portrait", true);
  t.camera.width = keys.integer("Rig.Thermal.Width", 320);
  t.camera.height = keys.integer("Rig.Thermal.Height", 240);
  t.camera.hfov_rad = keys.number("Rig.Thermal.HFov", 50.0 * M_PI / 180.0);
  t.pan_min_rad = keys.number("Rig.Thermal.PanMin", t.pan_min_rad);
  t.pan_max_rad = keys.number("Rig.Thermal.PanMax", t.pan_max_rad);
  t.pan_max_speed_rad_s = keys.number("Rig.Thermal.PanMaxSpeed", t.pan_max_speed_rad_s);
  t.pan_max_accel_rad_s2 = keys.number("Rig.Thermal.PanMaxAccel", t.pan_max_accel_rad_s2);
  if (!(t.pan_min_rad < t.pan_max_rad) || !(t.pan_max_speed_rad_s > 0) || !(t.pan_max_accel_rad_s2 > 0))
    throw RigError("Rig.Thermal.Pan* in " + keys.source() + " must give min < max and positive speed and acceleration");
  return t;
}

// ---------------- PropertiesFile ----------------

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

}  // namespace

PropertiesFile PropertiesFile::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw RigError("cannot read the properties file '" + path + "'");
  PropertiesFile p;
  p.path_ = path;
  for (std::string line; std::getline(in, line);) {
    // Unescape \# \= \\ while finding the first unescaped '=' and cutting at an unescaped '#'.
    std::string key, value;
    bool in_value = false;
    for (size_t i = 0; i < line.size(); ++i) {
      char ch = line[i];
      if (ch == '\\' && i + 1 < line.size() && (line[i + 1] == '#' || line[i + 1] == '=' || line[i + 1] == '\\')) {
        ch = line[++i];
      } else if (ch == '#') {
        break;
      } else if (ch == '=' && !in_value) {
        in_value = true;
        continue;
      }
      (in_value ? value : key) += ch;
    }
    key = trim(key);
    if (!in_value || key.empty()) continue;
    p.set(key, trim(value));
  }
  return p;
}

void PropertiesFile::set(const std::string& key, const std::string& value) {
  if (value.empty())
    values_.erase(key);
  else
    values_[key] = value;
}

bool PropertiesFile::has(const std::string& key) const { return values_.count(key) > 0; }

std::string PropertiesFile::str(const std::string& key, const std::string& def) {
  const auto it = values_.find(key);
  return it == values_.end() ? def : it->second;
}

double PropertiesFile::number(const std::string& key, double def) {
  const auto it = values_.find(key);
  if (it == values_.end()) return def;
  try {
    size_t used = 0;
    const double x = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  throw RigError("config key '" + key + "' in " + path_ + " must be a finite number, got '" + it->second + "'");
}

int PropertiesFile::integer(const std::string& key, int def) {
  const auto it = values_.find(key);
  if (it == values_.end()) return def;
  try {
    size_t used = 0;
    const long x = std::stol(it->second, &used);
    if (used == it->second.size() && x >= INT32_MIN && x <= INT32_MAX) return int(x);
  } catch (const std::exception&) {
  }
  throw RigError("config key '" + key + "' in " + path_ + " must be an integer, got '" + it->second + "'");
}

bool PropertiesFile::flag(const std::string& key, bool def) {
  const auto it = values_.find(key);
  if (it == values_.end()) return def;
  const std::string& v = it->second;
  if (v == "1" || v == "true" || v == "yes" || v == "on") return true;
  if (v == "0" || v == "false" || v == "no" || v == "off") return false;
  throw RigError("config key '" + key + "' in " + path_ + " must be true or false, got '" + v + "'");
}

}  // namespace rc::geometry
