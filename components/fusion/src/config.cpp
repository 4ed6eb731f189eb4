#include "config.hpp"

#include <rc/calibration/camera_yaml.hpp>
#include <rc/runtime/rig.hpp>

#include <cmath>
#include <utility>
#include <vector>

namespace fu = rc::fusion;
namespace rt = rc::runtime;

namespace rc::fusioncomp {

namespace {

// An angle given in degrees; the default (rad) is returned as it is.
double deg(rt::Config& cfg, const std::string& key, double def_rad) {
  const double d = cfg.number(key, def_rad * 180.0 / M_PI);
  return cfg.has(key) ? d * M_PI / 180.0 : def_rad;
}

// A key naming one of `names`; the default is the name of `def`.
template <class E>
E choice(rt::Config& cfg, const std::string& key, E def, const std::vector<std::pair<std::string, E>>& names) {
  std::string def_name, list;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i].second == def) def_name = names[i].first;
    list += (i ? i + 1 == names.size() ? " or " : ", " : "") + names[i].first;
  }
  const std::string v = cfg.str(key, def_name);
  for (const auto& [n, e] : names)
    if (n == v) return e;
  throw rt::ConfigError("config key '" + key + "' in " + cfg.source() + " must be " + list);
}

fu::CameraModel calibrationFile(const std::string& path, rc::calibration::CameraYaml* out) {
  try {
    *out = rc::calibration::readCameraYaml(path);
  } catch (const rc::calibration::CameraYamlError& e) {
    throw rt::ConfigError(e.what());
  }
  return out->model;
}

}  // namespace

fu::StreamFusionConfig readFusionConfig(rt::Config& cfg) {
  fu::StreamFusionConfig c;
  auto& f = c.fusion;
  f.max_glancing_rad = deg(cfg, "Fusion.MaxGlancingDeg", f.max_glancing_rad);
  f.thermal_max_distance_m = cfg.number("Fusion.ThermalMaxDistance", f.thermal_max_distance_m);
  f.rgb_max_distance_m = cfg.number("Fusion.RgbMaxDistance", f.rgb_max_distance_m);
  f.image_time_margin_s = cfg.number("Fusion.ImageTimeMargin", f.image_time_margin_s);
  f.motion_compensation = cfg.flag("Fusion.MotionCompensation", f.motion_compensation);
  f.mixed_jump_m = cfg.number("Fusion.MixedJump", f.mixed_jump_m);
  f.thermal_edge_mode = choice(cfg, "Fusion.ThermalEdgeMode", f.thermal_edge_mode,
                               {{"blend", fu::ThermalEdgeMode::Blend},
                                {"nearest", fu::ThermalEdgeMode::Nearest},
                                {"reject", fu::ThermalEdgeMode::Reject},
                                {"mixed", fu::ThermalEdgeMode::Mixed}});
  f.thermal_mixed_band = cfg.number("Fusion.ThermalMixedBand", f.thermal_mixed_band);
  if (!(f.thermal_mixed_band >= 0 && f.thermal_mixed_band < 0.5))
    throw rt::ConfigError("config key 'Fusion.ThermalMixedBand' in " + cfg.source() + " must be in [0, 0.5)");
  f.frame_prune_translation_m = cfg.number("Fusion.FramePruneTranslation", f.frame_prune_translation_m);
  f.frame_prune_rotation_rad = deg(cfg, "Fusion.FramePruneRotationDeg", f.frame_prune_rotation_rad);
  if (!(f.frame_prune_translation_m >= 0 && std::isfinite(f.frame_prune_translation_m)))
    throw rt::ConfigError("config key 'Fusion.FramePruneTranslation' in " + cfg.source() + " must be >= 0 m (0 = off)");
  if (!(f.frame_prune_rotation_rad >= 0 && f.frame_prune_rotation_rad <= M_PI))
    throw rt::ConfigError("config key 'Fusion.FramePruneRotationDeg' in " + cfg.source() + " must be in [0, 180]");
  f.frontal_tie_rad = deg(cfg, "Fusion.FrontalTieDeg", f.frontal_tie_rad);
  f.mixed_edge_rule = choice(cfg, "Fusion.MixedEdgeRule", f.mixed_edge_rule,
                             {{"isolated", fu::MixedEdgeRule::Isolated}, {"any", fu::MixedEdgeRule::AnyJump}, {"off", fu::MixedEdgeRule::Off}});
  f.echo_mixed_rule = choice(cfg, "Fusion.EchoMixedRule", f.echo_mixed_rule,
                             {{"add", fu::EchoMixedRule::Add}, {"replace", fu::EchoMixedRule::Replace}, {"off", fu::EchoMixedRule::Off}});
  c.smooth.enabled = cfg.flag("Fusion.Smooth", c.smooth.enabled);
  c.smooth.half_beams = int(cfg.number("Fusion.SmoothHalfBeams", c.smooth.half_beams));
  c.smooth.half_lines = int(cfg.number("Fusion.SmoothHalfLines", c.smooth.half_lines));
  if (c.smooth.half_beams < 0 || c.smooth.half_beams > 32 || c.smooth.half_lines < 0 || c.smooth.half_lines > 8)
    throw rt::ConfigError("config keys 'Fusion.SmoothHalfBeams' / 'Fusion.SmoothHalfLines' in " + cfg.source() +
                          " must be in [0, 32] / [0, 8]");
  f.normal_half_beams = int(cfg.number("Fusion.NormalHalfBeams", f.normal_half_beams));
  f.normal_half_lines = int(cfg.number("Fusion.NormalHalfLines", f.normal_half_lines));
  if (f.normal_half_beams < 1 || f.normal_half_beams > 64 || f.normal_half_lines < 1 || f.normal_half_lines > 16)
    throw rt::ConfigError("config keys 'Fusion.NormalHalfBeams' / 'Fusion.NormalHalfLines' in " + cfg.source() +
                          " must be in [1, 64] / [1, 16]");
  c.time_blend = cfg.flag("Fusion.TimeBlend", c.time_blend);
  c.time_blend_max_gap_s = cfg.number("Fusion.TimeBlendMaxGap", c.time_blend_max_gap_s);
  if (!(c.time_blend_max_gap_s > 0 && c.time_blend_max_gap_s <= 5))
    throw rt::ConfigError("config key 'Fusion.TimeBlendMaxGap' in " + cfg.source() + " must be in (0, 5] s");
  c.chunk.chunk_s = cfg.number("Fusion.ChunkSeconds", c.chunk.chunk_s);
  c.chunk.thermal_fallback_margin_s = cfg.number("Fusion.ThermalFallbackSeconds", c.chunk.thermal_fallback_margin_s);
  if (!(c.chunk.thermal_fallback_margin_s >= 0 && c.chunk.thermal_fallback_margin_s <= 5))
    throw rt::ConfigError("config key 'Fusion.ThermalFallbackSeconds' in " + cfg.source() + " must be in [0, 5] s");
  c.footprint.ratio = cfg.number("Fusion.FootprintRatio", c.footprint.enabled ? c.footprint.ratio : 0.0);
  c.footprint.enabled = c.footprint.ratio > 0;
  if (!(c.chunk.chunk_s >= 0)) throw rt::ConfigError("config key 'Fusion.ChunkSeconds' must be >= 0");
  if (!(c.footprint.ratio >= 0 && c.footprint.ratio < 1)) throw rt::ConfigError("config key 'Fusion.FootprintRatio' must be in [0, 1)");
  c.hot.method = choice(cfg, "Fusion.HotMethod", c.hot.method,
                        {{"auto", fu::HotThresholdMethod::Auto},
                         {"otsu", fu::HotThresholdMethod::Otsu},
                         {"background", fu::HotThresholdMethod::BackgroundRelative}});
  const std::string hot = cfg.str("Fusion.HotThreshold", std::isnan(f.hot_threshold_c) ? "auto" : std::to_string(f.hot_threshold_c));
  if (hot == "auto") {
    f.hot_threshold_c = NAN;
  } else {
    try {
      f.hot_threshold_c = std::stof(hot);
    } catch (const std::exception&) {
      throw rt::ConfigError("config key 'Fusion.HotThreshold' must be 'auto' or a temperature in degC, got '" + hot + "'");
    }
  }
  auto& v = c.victims;
  v.detection.cluster_radius_m = cfg.number("Fusion.Victims.ClusterRadius", v.detection.cluster_radius_m);
  v.detection.min_points = cfg.integer("Fusion.Victims.MinPoints", v.detection.min_points);
  v.detection.min_mean_c = cfg.number("Fusion.Victims.MinMean", v.detection.min_mean_c);
  v.detection.max_mean_c = cfg.number("Fusion.Victims.MaxMean", v.detection.max_mean_c);
  v.detection.max_peak_c = cfg.number("Fusion.Victims.MaxPeak", v.detection.max_peak_c);
  v.merge_m = cfg.number("Fusion.Victims.MergeDistance", v.merge_m);
  v.gap_m = cfg.number("Fusion.Victims.MergeGap", v.gap_m);
  // The body from the laser points around the hot ones, over the evidence of the last N sweeps.
  v.detection.body.enabled = cfg.flag("Fusion.Victims.Body", v.detection.body.enabled);
  const int evidence = cfg.integer("Fusion.Victims.EvidenceSweeps", int(v.evidence_sweeps));
  if (evidence < 0 || evidence > 1000)
    throw rt::ConfigError("config key 'Fusion.Victims.EvidenceSweeps' in " + cfg.source() +
                          " must be in 0..1000 (0 = each sweep merged on its own)");
  v.evidence_sweeps = size_t(evidence);
  // Reported once seen in this many sweeps (docs/victims.md, "Accumulating evidence").
  const int sightings = cfg.integer("Fusion.Victims.MinSightings", int(v.min_sightings));
  if (sightings < 1 || sightings > 1000)
    throw rt::ConfigError("config key 'Fusion.Victims.MinSightings' in " + cfg.source() + " must be in 1..1000");
  v.min_sightings = size_t(sightings);
  v.refine_from_all_sightings = cfg.flag("Fusion.Victims.Refine", v.refine_from_all_sightings);
  v.fold_contained = cfg.flag("Fusion.Victims.FoldContained", v.fold_contained);
  // A warm floor and a view's stray warm patch are no victims (docs/victims.md, "Detection").
  const double hot_height = cfg.number("Fusion.Victims.MinHotHeight", v.detection.body.model.min_hot_p90_m);
  if (!(hot_height >= 0 && hot_height < 1))
    throw rt::ConfigError("config key 'Fusion.Victims.MinHotHeight' in " + cfg.source() + " must be in [0, 1) m (0 = off)");
  v.detection.body.model.min_hot_p90_m = hot_height;
  const double consistency = cfg.number("Fusion.Victims.MinHotConsistency", v.detection.min_hot_consistency);
  if (!(consistency >= 0 && consistency <= 1))
    throw rt::ConfigError("config key 'Fusion.Victims.MinHotConsistency' in " + cfg.source() + " must be in [0, 1] (0 = off)");
  v.detection.min_hot_consistency = consistency;
  // Every sweep's victim evidence kept for getVictimsPlaced (docs/victims.md, "Placement in the map").
  const int kept = cfg.integer("Fusion.Victims.KeptSweeps", int(c.victim_evidence_max));
  if (kept < 0 || kept > 100000)
    throw rt::ConfigError("config key 'Fusion.Victims.KeptSweeps' in " + cfg.source() +
                          " must be in 0..100000 (0 = no evidence kept: getVictimsPlaced refuses)");
  c.victim_evidence_max = size_t(kept);
  auto& a = c.assembly;
  a.odometry_source = cfg.str("Fusion.OdometrySource", a.odometry_source);
  a.wait_timeout_s = cfg.number("Fusion.WaitTimeout", a.wait_timeout_s);
  c.sweep_history = size_t(std::max(1, cfg.integer("Fusion.SweepHistory", int(c.sweep_history))));
  a.frame_keep_s = cfg.number("Fusion.FrameKeep", a.frame_keep_s);
  a.odometry_keep_s = cfg.number("Fusion.OdometryKeep", a.odometry_keep_s);
  try {
    c.validate();
  } catch (const std::exception& e) {
    throw rt::ConfigError(std::string("Fusion.* in ") + cfg.source() + ": " + e.what());
  }

  // Mounts from the rig, then the calibration files.
  const auto cam = rt::readCameraMount(cfg);
  const auto th = rt::readThermalMount(cfg);
  a.T_robot_rgb = cam.T_robot_body * cam.T_body_optical();
  a.thermal_mount.T_robot_pan = th.T_robot_pan;
  a.thermal_mount.T_pan_camera = th.camera.T_robot_body * th.camera.T_body_optical();
  const std::string rgb_cal = cfg.str("Fusion.Calibration.Rgb", "").empty() ? "" : cfg.path("Fusion.Calibration.Rgb", "");
  if (!rgb_cal.empty()) {
    rc::calibration::CameraYaml k;
    a.rgb_model = calibrationFile(rgb_cal, &k);
    if (k.T_robot_camera) {
      a.T_robot_rgb = *k.T_robot_camera;
    } else if (k.T_camera_laser) {
      const auto rig = rt::readRig(cfg);
      a.T_robot_rgb = rig.T_robot_head * rig.chain.T_head_laser(0.0) * k.T_camera_laser->inverse();
    }
  }
  const std::string th_cal = cfg.str("Fusion.Calibration.Thermal", "").empty() ? "" : cfg.path("Fusion.Calibration.Thermal", "");
  if (!th_cal.empty()) {
    rc::calibration::CameraYaml k;
    a.thermal_model = calibrationFile(th_cal, &k);
    if (k.T_pan_camera) a.thermal_mount.T_pan_camera = *k.T_pan_camera;
  }
  return c;
}

}  // namespace rc::fusioncomp
