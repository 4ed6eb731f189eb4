#include "io.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace fu = rc::fusion;
namespace rt = rc::runtime;

namespace rc::fusioncomp {

namespace {

std::optional<fu::Isometry3d> poseKey(const cv::FileStorage& fs, const std::string& key, const std::string& path) {
  cv::Mat M;
  fs[key] >> M;
  if (M.empty()) return std::nullopt;
  if (!((M.rows == 4 || M.rows == 3) && M.cols == 4))
    throw rt::ConfigError(path + ": '" + key + "' must be a 4x4 or 3x4 matrix");
  M.convertTo(M, CV_64F);
  fu::Isometry3d T = fu::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T.matrix()(r, c) = M.at<double>(r, c);
  const Eigen::Matrix3d R = T.linear();
  if (!T.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
    throw rt::ConfigError(path + ": '" + key + "' is not a rigid transform (rotation not orthonormal)");
  return T;
}

double deg(rt::Config& cfg, const std::string& key, double def_deg) { return cfg.number(key, def_deg) * M_PI / 180.0; }

}  // namespace

Calibration readCalibration(const std::string& path) {
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) throw rt::ConfigError("cannot read calibration file '" + path + "'");
  } catch (const cv::Exception& e) {
    throw rt::ConfigError("'" + path + "' is not OpenCV YAML/XML: " + e.msg);
  }
  Calibration c;
  try {
    cv::Mat K, D;
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    int w = 0, h = 0;
    fs["image_width"] >> w;
    fs["image_height"] >> h;
    if (K.rows != 3 || K.cols != 3 || w < 1 || h < 1)
      throw rt::ConfigError(path + ": needs camera_matrix (3x3), image_width and image_height");
    K.convertTo(K, CV_64F);
    c.model.width = w;
    c.model.height = h;
    c.model.fx = K.at<double>(0, 0);
    c.model.fy = K.at<double>(1, 1);
    c.model.cx = K.at<double>(0, 2);
    c.model.cy = K.at<double>(1, 2);
    if (!D.empty()) {
      D = D.reshape(1, 1);
      D.convertTo(D, CV_64F);
      const double* d = D.ptr<double>();
      c.model.k1 = D.cols > 0 ? d[0] : 0;
      c.model.k2 = D.cols > 1 ? d[1] : 0;
      c.model.p1 = D.cols > 2 ? d[2] : 0;
      c.model.p2 = D.cols > 3 ? d[3] : 0;
      c.model.k3 = D.cols > 4 ? d[4] : 0;
    }
    c.T_robot_camera = poseKey(fs, "T_robot_camera", path);
    c.T_pan_camera = poseKey(fs, "T_pan_camera", path);
    c.T_camera_laser = poseKey(fs, "T_camera_laser", path);
  } catch (const cv::Exception& e) {
    throw rt::ConfigError(path + ": " + e.msg);
  }
  try {
    c.model.validate();
  } catch (const std::exception& e) {
    throw rt::ConfigError(path + ": " + e.what());
  }
  return c;
}

CoreConfig readCoreConfig(rt::Config& cfg) {
  CoreConfig c;
  auto& f = c.fusion;
  f.max_glancing_rad = deg(cfg, "Fusion.MaxGlancingDeg", 45.0);
  f.thermal_max_distance_m = cfg.number("Fusion.ThermalMaxDistance", f.thermal_max_distance_m);
  f.rgb_max_distance_m = cfg.number("Fusion.RgbMaxDistance", f.rgb_max_distance_m);
  f.image_time_margin_s = cfg.number("Fusion.ImageTimeMargin", f.image_time_margin_s);
  f.motion_compensation = cfg.flag("Fusion.MotionCompensation", true);
  f.mixed_jump_m = cfg.number("Fusion.MixedJump", f.mixed_jump_m);
  const std::string edge = cfg.str("Fusion.ThermalEdgeMode", "blend");
  if (edge == "blend")
    f.thermal_edge_mode = fu::ThermalEdgeMode::Blend;
  else if (edge == "nearest")
    f.thermal_edge_mode = fu::ThermalEdgeMode::Nearest;
  else if (edge == "reject")
    f.thermal_edge_mode = fu::ThermalEdgeMode::Reject;
  else if (edge == "mixed")
    f.thermal_edge_mode = fu::ThermalEdgeMode::Mixed;
  else
    throw rt::ConfigError("config key 'Fusion.ThermalEdgeMode' in " + cfg.source() +
                          " must be blend, nearest, reject or mixed");
  f.thermal_mixed_band = cfg.number("Fusion.ThermalMixedBand", f.thermal_mixed_band);
  if (!(f.thermal_mixed_band >= 0 && f.thermal_mixed_band < 0.5))
    throw rt::ConfigError("config key 'Fusion.ThermalMixedBand' in " + cfg.source() + " must be in [0, 0.5)");
  f.frame_prune_translation_m = cfg.number("Fusion.FramePruneTranslation", f.frame_prune_translation_m);
  f.frame_prune_rotation_rad = deg(cfg, "Fusion.FramePruneRotationDeg", f.frame_prune_rotation_rad * 180.0 / M_PI);
  if (!(f.frame_prune_translation_m >= 0 && std::isfinite(f.frame_prune_translation_m)))
    throw rt::ConfigError("config key 'Fusion.FramePruneTranslation' in " + cfg.source() + " must be >= 0 m (0 = off)");
  if (!(f.frame_prune_rotation_rad >= 0 && f.frame_prune_rotation_rad <= M_PI))
    throw rt::ConfigError("config key 'Fusion.FramePruneRotationDeg' in " + cfg.source() + " must be in [0, 180]");
  f.frontal_tie_rad = deg(cfg, "Fusion.FrontalTieDeg", 45.0);
  const std::string mixed = cfg.str("Fusion.MixedEdgeRule", "isolated");
  if (mixed == "isolated")
    f.mixed_edge_rule = fu::MixedEdgeRule::Isolated;
  else if (mixed == "any")
    f.mixed_edge_rule = fu::MixedEdgeRule::AnyJump;
  else if (mixed == "off")
    f.mixed_edge_rule = fu::MixedEdgeRule::Off;
  else
    throw rt::ConfigError("config key 'Fusion.MixedEdgeRule' in " + cfg.source() + " must be isolated, any or off");
  c.smooth.enabled = cfg.flag("Fusion.Smooth", true);
  c.smooth.half_beams = int(cfg.number("Fusion.SmoothHalfBeams", c.smooth.half_beams));
  c.smooth.half_lines = int(cfg.number("Fusion.SmoothHalfLines", c.smooth.half_lines));
  if (c.smooth.half_beams < 0 || c.smooth.half_beams > 32 || c.smooth.half_lines < 0 || c.smooth.half_lines > 8)
    throw rt::ConfigError("config keys 'Fusion.SmoothHalfBeams' / 'Fusion.SmoothHalfLines' in " + cfg.source() +
                          " must be in [0, 32] / [0, 8]");
  c.time_blend = cfg.flag("Fusion.TimeBlend", c.time_blend);
  c.time_blend_max_gap_s = cfg.number("Fusion.TimeBlendMaxGap", c.time_blend_max_gap_s);
  if (!(c.time_blend_max_gap_s > 0 && c.time_blend_max_gap_s <= 5))
    throw rt::ConfigError("config key 'Fusion.TimeBlendMaxGap' in " + cfg.source() + " must be in (0, 5] s");
  c.chunk.chunk_s = cfg.number("Fusion.ChunkSeconds", c.chunk.chunk_s);
  c.footprint.ratio = cfg.number("Fusion.FootprintRatio", c.footprint.ratio);
  c.footprint.enabled = c.footprint.ratio > 0;
  if (!(c.chunk.chunk_s >= 0)) throw rt::ConfigError("config key 'Fusion.ChunkSeconds' must be >= 0");
  if (!(c.footprint.ratio >= 0 && c.footprint.ratio < 1)) throw rt::ConfigError("config key 'Fusion.FootprintRatio' must be in [0, 1)");
  const std::string method = cfg.str("Fusion.HotMethod", "auto");
  if (method == "auto")
    c.hot.method = fu::HotThresholdMethod::Auto;
  else if (method == "otsu")
    c.hot.method = fu::HotThresholdMethod::Otsu;
  else if (method == "background")
    c.hot.method = fu::HotThresholdMethod::BackgroundRelative;
  else
    throw rt::ConfigError("config key 'Fusion.HotMethod' in " + cfg.source() + " must be auto, otsu or background");
  const std::string hot = cfg.str("Fusion.HotThreshold", "auto");
  if (hot == "auto") {
    f.hot_threshold_c = NAN;
  } else {
    try {
      f.hot_threshold_c = std::stof(hot);
    } catch (const std::exception&) {
      throw rt::ConfigError("config key 'Fusion.HotThreshold' must be 'auto' or a temperature in degC, got '" + hot + "'");
    }
  }
  c.victims.cluster_radius_m = cfg.number("Fusion.Victims.ClusterRadius", c.victims.cluster_radius_m);
  c.victims.min_points = cfg.integer("Fusion.Victims.MinPoints", c.victims.min_points);
  c.victims.min_mean_c = cfg.number("Fusion.Victims.MinMean", c.victims.min_mean_c);
  c.victims.max_mean_c = cfg.number("Fusion.Victims.MaxMean", c.victims.max_mean_c);
  c.victims.max_peak_c = cfg.number("Fusion.Victims.MaxPeak", c.victims.max_peak_c);
  c.victim_merge_m = cfg.number("Fusion.Victims.MergeDistance", c.victim_merge_m);
  c.victim_gap_m = cfg.number("Fusion.Victims.MergeGap", c.victim_gap_m);
  // The body from the laser points around the hot ones, over the evidence of the last N sweeps.
  c.victims.body.enabled = cfg.flag("Fusion.Victims.Body", c.victims.body.enabled);
  const int evidence = cfg.integer("Fusion.Victims.EvidenceSweeps", int(c.victim_evidence_sweeps));
  if (evidence < 0 || evidence > 1000)
    throw rt::ConfigError("config key 'Fusion.Victims.EvidenceSweeps' in " + cfg.source() +
                          " must be in 0..1000 (0 = each sweep merged on its own)");
  c.victim_evidence_sweeps = size_t(evidence);
  c.odometry_source = cfg.str("Fusion.OdometrySource", "auto");
  c.wait_timeout_s = cfg.number("Fusion.WaitTimeout", c.wait_timeout_s);
  c.sweep_history = size_t(std::max(1, cfg.integer("Fusion.SweepHistory", int(c.sweep_history))));
  c.frame_keep_s = cfg.number("Fusion.FrameKeep", c.frame_keep_s);
  c.odometry_keep_s = cfg.number("Fusion.OdometryKeep", c.odometry_keep_s);
  try {
    f.validate();
    c.victims.validate();
  } catch (const std::exception& e) {
    throw rt::ConfigError(std::string("Fusion.* in ") + cfg.source() + ": " + e.what());
  }

  // Mounts from the rig, then the calibration files.
  const auto cam = rt::readCameraMount(cfg);
  const auto th = rt::readThermalMount(cfg);
  c.T_robot_rgb = cam.T_robot_body * cam.T_body_optical();
  c.thermal_mount.T_robot_pan = th.T_robot_pan;
  c.thermal_mount.T_pan_camera = th.camera.T_robot_body * th.camera.T_body_optical();
  const std::string rgb_cal = cfg.str("Fusion.Calibration.Rgb", "").empty() ? "" : cfg.path("Fusion.Calibration.Rgb", "");
  if (!rgb_cal.empty()) {
    const auto k = readCalibration(rgb_cal);
    c.rgb_model = k.model;
    if (k.T_robot_camera) {
      c.T_robot_rgb = *k.T_robot_camera;
    } else if (k.T_camera_laser) {
      const auto rig = rt::readRig(cfg);
      c.T_robot_rgb = rig.T_robot_head * rig.chain.T_head_laser(0.0) * k.T_camera_laser->inverse();
    }
  }
  const std::string th_cal = cfg.str("Fusion.Calibration.Thermal", "").empty() ? "" : cfg.path("Fusion.Calibration.Thermal", "");
  if (!th_cal.empty()) {
    const auto k = readCalibration(th_cal);
    c.thermal_model = k.model;
    if (k.T_pan_camera) c.thermal_mount.T_pan_camera = *k.T_pan_camera;
  }
  return c;
}

std::optional<std::string> resolveOutputPath(const std::string& dir, const std::string& name, std::string* reason) {
  namespace fs = std::filesystem;
  auto fail = [&](const std::string& r) -> std::optional<std::string> {
    if (reason) *reason = r;
    return std::nullopt;
  };
  if (name.empty()) return fail("must name a file inside the output folder, e.g. 'sweep.ply'");
  if (name.find('\0') != std::string::npos) return fail("contains a NUL character");
  const fs::path p(name);
  if (p.is_absolute() || name[0] == '/' || name[0] == '\\')
    return fail("'" + name + "' is absolute: give a path relative to the output folder " + dir);
  for (const auto& part : p)
    if (part == "..") return fail("'" + name + "' contains '..': files are written inside the output folder only");
  const std::string ext = p.extension().string();
  if (ext != ".ply" && ext != ".pcd") return fail("'" + name + "' must end in .ply or .pcd");
  if (p.filename() == ext) return fail("'" + name + "' has no file name before the extension");
  return (fs::path(dir) / p).lexically_normal().string();
}

fu::FusedCloud concatenate(const std::vector<std::shared_ptr<const fu::FusedCloud>>& sweeps) {
  fu::FusedCloud out;
  if (sweeps.empty()) return out;
  const auto& first = *sweeps.front();
  const auto& last = *sweeps.back();
  out.sweep_id = -1;
  out.start_us = first.start_us;
  out.end_us = last.end_us;
  out.T_world_robot_start = first.T_world_robot_start;
  out.T_world_robot_end = last.T_world_robot_end;
  out.hot_threshold_c = last.hot_threshold_c;
  for (const auto& sp : sweeps) {
    const auto& s = *sp;
    auto app = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
    app(out.xyz_world, s.xyz_world);
    app(out.xyz_sensor, s.xyz_sensor);
    app(out.rgb, s.rgb);
    app(out.temperature_c, s.temperature_c);
    app(out.intensity, s.intensity);
    app(out.glancing_rad, s.glancing_rad);
    app(out.stamps_us, s.stamps_us);
    app(out.flags, s.flags);
    app(out.thermal_frame_ids, s.thermal_frame_ids);
    out.grid_index.insert(out.grid_index.end(), s.size(), -1);
  }
  return out;
}

void writePcd(const std::string& path, const fu::FusedCloud& c) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open '" + path + "' for writing");
  const size_t n = c.size();
  f << "# .PCD v0.7 - fused sweep " << c.sweep_id << " (rc fusion)\n"
    << "VERSION 0.7\nFIELDS x y z rgb temperature intensity flags\nSIZE 4 4 4 4 4 4 4\n"
    << "TYPE F F F U F F U\nCOUNT 1 1 1 1 1 1 1\nWIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n
    << "\nDATA binary\n";
  std::vector<char> buf(n * 28);
  for (size_t i = 0; i < n; ++i) {
    char* p = buf.data() + i * 28;
    const uint32_t rgb = (uint32_t(c.rgb[3 * i]) << 16) | (uint32_t(c.rgb[3 * i + 1]) << 8) | uint32_t(c.rgb[3 * i + 2]);
    const uint32_t flags = c.flags[i];
    std::memcpy(p, &c.xyz_world[3 * i], 12);
    std::memcpy(p + 12, &rgb, 4);
    std::memcpy(p + 16, &c.temperature_c[i], 4);
    std::memcpy(p + 20, &c.intensity[i], 4);
    std::memcpy(p + 24, &flags, 4);
  }
  f.write(buf.data(), std::streamsize(buf.size()));
  if (!f) throw std::runtime_error("write to '" + path + "' failed");
}

void writeCloud(const std::string& path, const fu::FusedCloud& cloud) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".pcd")
    writePcd(path, cloud);
  else
    fu::writeFusedPly(path, cloud);
}

}  // namespace rc::fusioncomp
