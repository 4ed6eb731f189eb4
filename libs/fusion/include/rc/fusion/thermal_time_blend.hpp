#pragma once
// Temperature from the two thermal frames around a point's beam stamp, blended in time.
//
// Why: the odometry's error over the fraction of a second between a beam and a thermal exposure
// is mostly a velocity error (a tracked robot's slip while it climbs: the tracks report 2-3 times
// the true progress), so a point projected into a frame exposed dt before or after its beam lands
// off by about e * dt, with e unknown. Sampling the frame just before (t_a <= t) and the one just
// after (t_b > t) and blending with the weights (t_b - t, t - t_a) / (t_b - t_a) cancels any error
// linear in time: the blend is the temperature at the point's true place to first order (exactly
// for a temperature field linear across the two sample positions). On the board experiment it
// halves the misclassified points (docs/fusion.md, board).
//
// A post-step on a fused cloud (like flagPartialFootprints, pipeline.hpp): only points the
// fuser gave a temperature or rejected as a mixed thermal pixel (FlagTemperature or
// FlagThermalEdge, not FlagMixedEdge) are resampled; the fuser's validity rules (glancing angle,
// distance, occlusion) stay those of its chosen view, and the partner frame, at most max_gap_s
// away, is taken as seeing the point the same way (its occlusion is not tested again). The mixed
// thermal pixel test (ThermalEdgeMode::Mixed) is applied to the blended value against the union of
// both frames' 3 x 3 neighbourhoods. Needs the motion-compensated cloud (xyz_world at each beam's
// own pose) and the same poses the fuser used.
#include <rc/fusion/fusion.hpp>

#include <vector>

namespace rc::fusion {

struct TimeBlendConfig {
  double max_gap_s = 0.2;        // the two frames at most this far apart (8 fps: 0.125 s)
  bool mixed_test = true;        // apply the mixed thermal pixel test to the blend
  double mixed_band = 0.46;      // as FusionConfig::thermal_mixed_band
  double edge_step_c = 4.0;      // as FusionConfig::thermal_edge_step_c
  // Right-multiplied onto every frame's camera pose (T_world_camera * camera_correction): the
  // per-sweep thermal refinement (thermal_alignment.hpp); identity = the frames' own poses.
  Isometry3d camera_correction = Isometry3d::Identity();
  // Ambiguous class: a blended sample closer to the cloud's hot threshold than the registration's
  // uncertainty can tell apart, |T - threshold| < ambiguity_sigma_px * |grad T| (grad T the image's
  // gradient at the sample, degC per px, blended as the samples are), is a point whose class a
  // registration error of ambiguity_sigma_px would flip: FlagThermalEdge, no temperature (counted
  // in `ambiguous`). 0 = off. Only with a finite hot threshold.
  double ambiguity_sigma_px = 0.0;
  // The pan table's share of that uncertainty, along the image direction a turn of the pan moves
  // the sample (rad; 0 = none): the rule's variance is then ambiguity_sigma_px^2 |grad T|^2 +
  // ambiguity_pan_sigma_rad^2 (grad T . g)^2, g the sample's image motion per radian of pan
  // (px/rad, a turn of the camera about pan_axis_camera), i.e. the sample is ambiguous where
  // |T - threshold| < sqrt of that. For a pan encoder read to one count, whose true angle lies
  // anywhere within the count: count / sqrt(12) (StreamFusionConfig::thermal_ambiguity_pan_counts).
  double ambiguity_pan_sigma_rad = 0.0;
  Eigen::Vector3d pan_axis_camera = Eigen::Vector3d::UnitY();  // the pan axis in the camera's optical frame (unit)
  void validate() const;         // throws InvalidInput
};

struct TimeBlendStats {
  size_t blended = 0;       // points given the blended temperature
  size_t became_edge = 0;   // had a temperature, the blend is a mixed pixel: FlagThermalEdge
  size_t edge_cleared = 0;  // were FlagThermalEdge, the blend is not mixed: temperature
  size_t no_pair = 0;       // candidates without two usable frames around them (left as they were)
  size_t ambiguous = 0;     // excluded by the ambiguity rule (ambiguity_sigma_px)
};

// In place. thermal: the frames the cloud was fused with (any order; frames without a pose at
// their stamp, or whose camera model does not see the point, give no pair). FlagHot follows the
// cloud's hot_threshold_c. Throws InvalidInput on a bad config or an inconsistent cloud.
TimeBlendStats blendThermalInTime(FusedCloud& cloud, const PoseBuffer& poses,
                                  const std::vector<const ThermalImage*>& thermal, const TimeBlendConfig& cfg);

}  // namespace rc::fusion
