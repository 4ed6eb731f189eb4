// Validation of the inputs and configuration, sweep assembly from lines.
#include <rc/fusion/fusion.hpp>
#include <rc/sensors/laser_types.hpp>

#include <cmath>
#include <cstring>
#include <sstream>

namespace rc::fusion {
namespace {

// A literal message costs nothing until it is needed (these checks run per beam).
void require(bool ok, const char* what) {
  if (!ok) throw InvalidInput(what);
}
void require(bool ok, const std::string& what) {
  if (!ok) throw InvalidInput(what);
}
bool finitePos(double v) { return std::isfinite(v) && v > 0; }

void validateModel(const CameraModel& m, const char* who) {
  try {
    m.validate();
  } catch (const std::exception& e) {
    throw InvalidInput(std::string(who) + ": camera model: " + e.what());
  }
}

}  // namespace

void LaserRig::validate() const {
  try {
    chain.validate();
  } catch (const std::exception& e) {
    throw InvalidInput(std::string("LaserRig.chain: ") + e.what());
  }
  require(T_robot_head.matrix().allFinite(), "LaserRig.T_robot_head is not finite");
  require(std::isfinite(range_min_m) && range_min_m >= 0, "LaserRig.range_min_m must be finite and >= 0");
  require(std::isfinite(range_max_m) && range_max_m > range_min_m, "LaserRig.range_max_m must be finite and > range_min_m");
}

void SweepData::append(const LaserLineData& line) {
  const size_t n = line.ranges_m.size();
  require(n > 0, "LaserLineData.ranges_m is empty");
  require(line.joint_rad.size() == n, "LaserLineData.joint_rad: " + std::to_string(line.joint_rad.size()) +
                                          " values for " + std::to_string(n) + " ranges");
  require(line.intensities.empty() || line.intensities.size() == n,
          "LaserLineData.intensities: " + std::to_string(line.intensities.size()) + " values for " +
              std::to_string(n) + " ranges");
  require(line.echo_counts.empty() || line.echo_counts.size() == n,
          "LaserLineData.echo_counts: " + std::to_string(line.echo_counts.size()) + " values for " +
              std::to_string(n) + " ranges");
  require(finitePos(line.beam_time_s) || line.beam_time_s == 0, "LaserLineData.beam_time_s must be finite and >= 0");
  require(std::isfinite(line.angle_min_rad) && std::isfinite(line.angle_step_rad),
          "LaserLineData: beam angles must be finite");
  bool finite = true;
  for (float q : line.joint_rad) finite &= std::isfinite(q);
  require(finite, "LaserLineData.joint_rad holds a non-finite angle");
  if (lines == 0) {
    beams = int(n);
    beam_time_s = line.beam_time_s;
    angle_min_rad = line.angle_min_rad;
    angle_step_rad = line.angle_step_rad;
    sweep_id = line.sweep_id;
  } else {
    require(int(n) == beams, "LaserLineData: " + std::to_string(n) + " beams, the sweep has " + std::to_string(beams));
    require(line.beam_time_s == beam_time_s && line.angle_min_rad == angle_min_rad &&
                line.angle_step_rad == angle_step_rad,
            "LaserLineData: beam geometry differs from the sweep's first line");
    require(line.stamp_us > line_stamps_us.back(), "LaserLineData.stamp_us is not after the previous line's");
  }
  // Intensities: keep the column either complete or empty.
  if (line.intensities.empty() && !intensities.empty()) intensities.resize(intensities.size() + n, 0.0f);
  if (!line.intensities.empty() && intensities.empty() && lines > 0) intensities.assign(ranges_m.size(), 0.0f);
  line_stamps_us.push_back(line.stamp_us);
  ranges_m.insert(ranges_m.end(), line.ranges_m.begin(), line.ranges_m.end());
  if (!line.intensities.empty()) intensities.insert(intensities.end(), line.intensities.begin(), line.intensities.end());
  joint_rad.insert(joint_rad.end(), line.joint_rad.begin(), line.joint_rad.end());
  // Echo counts: whole (every line so far has them) or empty.
  if (!line.echo_counts.empty() && echo_counts.size() == size_t(lines) * n)
    echo_counts.insert(echo_counts.end(), line.echo_counts.begin(), line.echo_counts.end());
  else
    echo_counts.clear();
  ++lines;
}

void SweepData::clear() {
  *this = SweepData{};
}

int64_t SweepData::startUs() const {
  require(lines > 0 && !line_stamps_us.empty(), "SweepData is empty");
  return line_stamps_us.front();
}

int64_t SweepData::endUs() const {
  require(lines > 0 && !line_stamps_us.empty(), "SweepData is empty");
  return line_stamps_us.back() + int64_t(std::llround((beams - 1) * beam_time_s * 1e6));
}

void SweepData::validate() const {
  // The messages are built only on failure (validate runs on every sweep and chunk).
  require(lines >= 0 && beams >= 0, "SweepData: negative lines or beams");
  require(lines == 0 || beams > 0, "SweepData.beams must be > 0");
  const size_t n = size_t(lines) * size_t(beams);
  if (line_stamps_us.size() != size_t(lines))
    throw InvalidInput("SweepData.line_stamps_us: " + std::to_string(line_stamps_us.size()) + " stamps for " +
                       std::to_string(lines) + " lines");
  if (ranges_m.size() != n)
    throw InvalidInput("SweepData.ranges_m: " + std::to_string(ranges_m.size()) + " values for " +
                       std::to_string(lines) + " x " + std::to_string(beams));
  if (joint_rad.size() != n)
    throw InvalidInput("SweepData.joint_rad: " + std::to_string(joint_rad.size()) + " values for " +
                       std::to_string(lines) + " x " + std::to_string(beams));
  if (!intensities.empty() && intensities.size() != n)
    throw InvalidInput("SweepData.intensities: " + std::to_string(intensities.size()) + " values for " +
                       std::to_string(n));
  if (!echo_counts.empty() && echo_counts.size() != n)
    throw InvalidInput("SweepData.echo_counts: " + std::to_string(echo_counts.size()) + " values for " +
                       std::to_string(n));
  require(std::isfinite(beam_time_s) && beam_time_s >= 0, "SweepData.beam_time_s must be finite and >= 0");
  require(std::isfinite(angle_min_rad) && std::isfinite(angle_step_rad), "SweepData: beam angles must be finite");
  for (int l = 1; l < lines; ++l)
    if (!(line_stamps_us[l] > line_stamps_us[l - 1]))
      throw InvalidInput("SweepData.line_stamps_us not increasing at line " + std::to_string(l));
  // Finite: |q| <= FLT_MAX (false for NaN), as bits so that the loop vectorises.
  uint32_t bad = 0;
  const float* __restrict q = joint_rad.data();
  for (size_t k = 0; k < n; ++k) {
    uint32_t u;
    std::memcpy(&u, q + k, sizeof u);
    bad |= uint32_t((u & 0x7fffffffu) >= 0x7f800000u);
  }
  require(!bad, "SweepData.joint_rad holds a non-finite angle");
}

SweepData SweepData::fromSensors(const rc::sensors::Sweep& s, const rc::sensors::LaserSpec& spec) {
  SweepData d;
  d.sweep_id = s.sweep_id;
  d.lines = s.lines;
  d.beams = s.beams;
  d.beam_time_s = spec.beam_time_s;
  d.angle_min_rad = spec.angle_min_rad;
  d.angle_step_rad = spec.angle_step_rad;
  d.line_stamps_us = s.line_stamps_us;
  d.ranges_m = s.ranges_m;
  d.intensities = s.intensities;
  d.joint_rad = s.joint_rad;
  d.echo_counts = s.echo_counts;
  d.validate();
  return d;
}

Isometry3d PanMount::T_robot_camera(double pan_rad) const {
  Isometry3d Rz = Isometry3d::Identity();
  Rz.linear() = rc::geometry::Rz(pan_rad);
  return T_robot_pan * Rz * T_pan_camera;
}

void RgbImage::validate() const {
  validateModel(model, "RgbImage");
  require(bgr.size() == size_t(model.width) * model.height * 3,
          "RgbImage.bgr: " + std::to_string(bgr.size()) + " bytes for " + std::to_string(model.width) + " x " +
              std::to_string(model.height) + " x 3");
  require(T_robot_camera.matrix().allFinite(), "RgbImage.T_robot_camera is not finite");
  require(!T_world_camera || T_world_camera->matrix().allFinite(), "RgbImage.T_world_camera is not finite");
}

void ThermalImage::validate() const {
  validateModel(model, "ThermalImage");
  require(temperature_c.size() == size_t(model.width) * model.height,
          "ThermalImage.temperature_c: " + std::to_string(temperature_c.size()) + " values for " +
              std::to_string(model.width) + " x " + std::to_string(model.height));
  require(T_robot_camera.matrix().allFinite(), "ThermalImage.T_robot_camera is not finite");
  require(!T_world_camera || T_world_camera->matrix().allFinite(), "ThermalImage.T_world_camera is not finite");
}

void FusionConfig::validate() const {
  require(std::isfinite(max_glancing_rad) && max_glancing_rad > 0 && max_glancing_rad <= M_PI / 2,
          "FusionConfig.max_glancing_rad must be in (0, pi/2]");
  require(finitePos(thermal_max_distance_m), "FusionConfig.thermal_max_distance_m must be finite and > 0");
  require(std::isfinite(rgb_max_glancing_rad) && rgb_max_glancing_rad > 0 && rgb_max_glancing_rad <= M_PI / 2,
          "FusionConfig.rgb_max_glancing_rad must be in (0, pi/2]");
  require(finitePos(rgb_max_distance_m), "FusionConfig.rgb_max_distance_m must be finite and > 0");
  require(std::isfinite(frontal_tie_rad) && frontal_tie_rad >= 0, "FusionConfig.frontal_tie_rad must be >= 0");
  require(std::isfinite(image_time_margin_s) && image_time_margin_s >= 0, "FusionConfig.image_time_margin_s must be >= 0");
  require(zbuffer_cell_px >= 0 && zbuffer_cell_px <= 256, "FusionConfig.zbuffer_cell_px must be in [0, 256]");
  require(std::isfinite(occlusion_abs_m) && occlusion_abs_m >= 0, "FusionConfig.occlusion_abs_m must be >= 0");
  require(std::isfinite(occlusion_rel) && occlusion_rel >= 0, "FusionConfig.occlusion_rel must be >= 0");
  require(std::isfinite(thermal_edge_step_c) && thermal_edge_step_c > 0, "FusionConfig.thermal_edge_step_c must be > 0");
  require(std::isfinite(mixed_jump_m) && mixed_jump_m > 0, "FusionConfig.mixed_jump_m must be > 0");
  require(std::isfinite(mixed_jump_rel) && mixed_jump_rel >= 0, "FusionConfig.mixed_jump_rel must be >= 0");
  require(finitePos(normal_max_neighbour_m), "FusionConfig.normal_max_neighbour_m must be > 0");
  require(normal_half_beams >= 1 && normal_half_beams <= 64, "FusionConfig.normal_half_beams must be in [1, 64]");
  require(normal_half_lines >= 1 && normal_half_lines <= 16, "FusionConfig.normal_half_lines must be in [1, 16]");
  require(normal_crease_rad > 0 && normal_crease_rad <= M_PI / 2, "FusionConfig.normal_crease_rad must be in (0, pi/2]");
  require(finitePos(pose_tolerance_m), "FusionConfig.pose_tolerance_m must be > 0");
  require(std::isnan(hot_threshold_c) || std::isfinite(hot_threshold_c), "FusionConfig.hot_threshold_c must be finite or NaN");
  require(std::isfinite(thermal_mixed_band) && thermal_mixed_band >= 0 && thermal_mixed_band < 0.5,
          "FusionConfig.thermal_mixed_band must be in [0, 0.5)");
  require(std::isfinite(frame_prune_translation_m) && frame_prune_translation_m >= 0,
          "FusionConfig.frame_prune_translation_m must be finite and >= 0");
  require(std::isfinite(frame_prune_rotation_rad) && frame_prune_rotation_rad > 0 && frame_prune_rotation_rad <= M_PI,
          "FusionConfig.frame_prune_rotation_rad must be in (0, pi]");
}

void FusedCloud::resize(size_t n) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  xyz_world.resize(3 * n, 0.0f);
  xyz_sensor.resize(3 * n, 0.0f);
  rgb.resize(3 * n, 0);
  temperature_c.resize(n, nan);
  intensity.resize(n, 0.0f);
  glancing_rad.resize(n, nan);
  stamps_us.resize(n, 0);
  flags.resize(n, 0);
  thermal_frame_ids.resize(n, -1);
  grid_index.resize(n, -1);
}

void FusedCloud::validate() const {
  const size_t n = stamps_us.size();
  auto chk = [&](size_t got, size_t want, const char* name) {
    if (got != want)
      throw InvalidInput(std::string("FusedCloud.") + name + ": " + std::to_string(got) + " values, expected " +
                         std::to_string(want));
  };
  chk(xyz_world.size(), 3 * n, "xyz_world");
  chk(xyz_sensor.size(), 3 * n, "xyz_sensor");
  chk(rgb.size(), 3 * n, "rgb");
  chk(temperature_c.size(), n, "temperature_c");
  chk(intensity.size(), n, "intensity");
  chk(glancing_rad.size(), n, "glancing_rad");
  chk(flags.size(), n, "flags");
  chk(thermal_frame_ids.size(), n, "thermal_frame_ids");
  chk(grid_index.size(), n, "grid_index");
}

}  // namespace rc::fusion
