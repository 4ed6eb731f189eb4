#include "sim_rig.hpp"

#include <rc/geometry/rig.hpp>

#include <cmath>
#include <random>
#include <stdexcept>

namespace rc::experiments {

using rc::geometry::Isometry3d;

Isometry3d SimRig::T_robot_thermal(double pan_rad) const {
  Isometry3d P = Isometry3d::Identity();
  P.linear() = rc::geometry::Rz(pan_rad);
  return T_robot_pan * P * T_pan_thermal;
}

namespace {

rc::geometry::CameraModel modelOf(int w, int h, double hfov) {
  return rc::geometry::CameraModel::fromFov(w, h, hfov, 2 * std::atan(std::tan(hfov / 2) * h / w));
}

// A small rigid error: rotation vector (rx, ry, rz) and translation, applied in the mount's own
// frame (T * dT).
Isometry3d smallPose(const Eigen::Vector3d& rot, const Eigen::Vector3d& t) {
  Isometry3d d = Isometry3d::Identity();
  if (rot.norm() > 0) d.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
  d.translation() = t;
  return d;
}

}  // namespace

SimRig nominalRig(const std::string& rig_file, const std::vector<std::pair<std::string, std::string>>& overrides) {
  auto keys = rc::geometry::PropertiesFile::load(rig_file);
  for (const auto& [k, v] : overrides) keys.set(k, v);
  const auto rig = rc::geometry::readRig(keys);
  const auto cam = rc::geometry::readCameraMount(keys);
  const auto th = rc::geometry::readThermalMount(keys);
  SimRig r;
  r.kind = rig.actuator.kind;
  r.chain = rig.chain;
  r.T_robot_head = rig.T_robot_head;
  r.encoder_resolution_rad = rig.actuator.encoder_resolution_rad;
  r.T_robot_rgb = cam.T_robot_body * cam.T_body_optical();
  r.rgb_model = modelOf(cam.width, cam.height, cam.hfov_rad);
  r.T_robot_pan = th.T_robot_pan;
  r.T_pan_thermal = th.camera.T_robot_body * th.camera.T_body_optical();
  r.thermal_model = modelOf(th.camera.width, th.camera.height, th.camera.hfov_rad);
  r.pan_resolution_rad = th.pan_resolution_rad;
  return r;
}

void AssemblyErrorConfig::validate() const {
  auto nonneg = [](double v, const char* name) {
    if (!(std::isfinite(v) && v >= 0)) throw std::invalid_argument(std::string("AssemblyErrorConfig.") + name + " must be finite and >= 0");
  };
  nonneg(mount_translation_sigma_m, "mount_translation_sigma_m");
  nonneg(mount_rotation_sigma_rad, "mount_rotation_sigma_rad");
  nonneg(focal_sigma_rel, "focal_sigma_rel");
  nonneg(principal_point_sigma_px, "principal_point_sigma_px");
  nonneg(k1_sigma, "k1_sigma");
  nonneg(tangential_sigma, "tangential_sigma");
  nonneg(pan_axis_tilt_sigma_rad, "pan_axis_tilt_sigma_rad");
  nonneg(pan_axis_offset_sigma_m, "pan_axis_offset_sigma_m");
  nonneg(clock_offset_max_s, "clock_offset_max_s");
  if (!(focal_sigma_rel < 0.1)) throw std::invalid_argument("AssemblyErrorConfig.focal_sigma_rel must be < 0.1");
  for (double k : {rgb_k1, rgb_k2, thermal_k1, thermal_k2})
    if (!(std::isfinite(k) && std::abs(k) < 0.5)) throw std::invalid_argument("AssemblyErrorConfig: k1, k2 must lie within +-0.5");
}

RigTruth assembleRig(const SimRig& nominal, std::uint64_t seed, const AssemblyErrorConfig& cfg) {
  cfg.validate();
  RigTruth out;
  out.rig = nominal;
  if (!cfg.enabled) return out;
  // Its own stream (the seed's other draws, noise and paths, are not shifted by this one).
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 0x5157A55E3B1EULL);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto vec = [&](double s) { return Eigen::Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };
  auto mount = [&](const Isometry3d& T) {
    return Isometry3d(T * smallPose(vec(cfg.mount_rotation_sigma_rad), vec(cfg.mount_translation_sigma_m)));
  };
  SimRig& r = out.rig;
  // The laser: its head on the robot, the table's joint in the head, the laser on the table.
  r.T_robot_head = mount(nominal.T_robot_head);
  r.chain.T_head_joint = mount(nominal.chain.T_head_joint);
  r.chain.T_joint_laser = mount(nominal.chain.T_joint_laser);
  r.T_robot_rgb = mount(nominal.T_robot_rgb);
  // The pan table: its axis tilted and offset across itself, the camera on the pan head.
  const Eigen::Vector3d tilt(cfg.pan_axis_tilt_sigma_rad * n01(rng), cfg.pan_axis_tilt_sigma_rad * n01(rng), 0);
  const Eigen::Vector3d offset(cfg.pan_axis_offset_sigma_m * n01(rng), cfg.pan_axis_offset_sigma_m * n01(rng), 0);
  r.T_robot_pan = nominal.T_robot_pan * smallPose(tilt, offset);
  r.T_pan_thermal = mount(nominal.T_pan_thermal);
  auto lens = [&](rc::geometry::CameraModel m, double pp_sigma, double k1, double k2) {
    const double s = 1 + cfg.focal_sigma_rel * n01(rng);
    m.fx *= s;
    m.fy *= s;
    m.cx += pp_sigma * n01(rng);
    m.cy += pp_sigma * n01(rng);
    m.k1 = k1 + cfg.k1_sigma * n01(rng);
    m.k2 = k2;
    m.p1 = cfg.tangential_sigma * n01(rng);
    m.p2 = cfg.tangential_sigma * n01(rng);
    m.validate();
    return m;
  };
  r.rgb_model = lens(nominal.rgb_model, cfg.principal_point_sigma_px, cfg.rgb_k1, cfg.rgb_k2);
  r.thermal_model = lens(nominal.thermal_model, 0.5 * cfg.principal_point_sigma_px, cfg.thermal_k1, cfg.thermal_k2);
  std::uniform_real_distribution<double> u(-cfg.clock_offset_max_s, cfg.clock_offset_max_s);
  out.thermal_clock_offset_s = u(rng);
  return out;
}

rc::sim::ThermalSensor realThermalSensor(std::uint64_t seed, int samples_per_axis) {
  rc::sim::ThermalSensor s;
  s.seed = seed;
  s.samples_per_axis = samples_per_axis;
  s.vignetting_c = -1.0;
  s.fixed_pattern_sigma_c = 0.08;
  s.drift_sigma_c_per_min = 0.3;
  s.ffc_interval_s = 60;
  s.validate();
  return s;
}

double quantise(double angle_rad, double resolution_rad) {
  if (!(resolution_rad > 0)) return angle_rad;
  return std::round(angle_rad / resolution_rad) * resolution_rad;
}

}  // namespace rc::experiments
