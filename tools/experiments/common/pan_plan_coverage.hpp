#pragma once
// A coverage-only estimate of the thermal coverage a scanning plan gives (docs/thermal-coverage.md,
// "A fast estimate"): the robot on its path (rc::sim::RobotSim, the true pose), the rotating
// laser's beams cast into the scene (one centre ray per beam, every beam_step-th beam), the thermal
// camera's frames at 8 fps on the pan plan, and fusion's time rules applied geometrically:
//  - a sweep is a half turn of the table, cut as laser3d cuts; it is split into chunks of chunk_s
//    (grown while the robot stands still, ChunkConfig::still_*); a point takes a temperature from
//    a frame exposed within image_margin_s of its chunk (or, failing that, within
//    fallback_margin_s) that sees it: inside the image, <= max_distance_m, <= 45 deg incidence
//    (the surface's true normal) and not hidden (a ray cast from the camera centre);
//  - the map is the keyframe sweeps' points (the mapper's rule on the true poses) in 3 cm voxels;
//    a voxel carries a temperature when any of its points does;
//  - rc::fusion::thermalCoverage over the voxels and the path's poses every 0.25 s.
// What it leaves out: the thermal rendering and the images' content (only whether a frame saw a
// point matters), range noise, smoothing and mixed edges, the odometry and the mapper's errors.
// It is a cheap ranking of plans (a building in tens of CPU seconds instead of minutes); the full
// victims experiment gives the figures (tests/experiments/experiment_victims.py).
#include "pan_plan.hpp"

#include <rc/fusion/thermal_coverage.hpp>
#include <rc/geometry/rig.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rc::experiments {

struct CoverageEstimateConfig {
  double table_speed_rad_s = 2 * M_PI / 10.0;  // the laser table, 6 rpm
  double thermal_fps = 8.0;
  int beam_step = 2;                 // every beam_step-th beam of the 1081 is cast, >= 1
  double chunk_s = 0.5;              // fusion's ChunkConfig (the library defaults)
  double image_margin_s = 0.25;
  double fallback_margin_s = 2.5;    // 0: no thermal fallback
  // The frames a sweep is fused with at all: those exposed within this of the sweep's first line
  // and end (the sweep assembler's margin, StreamFusion's max(FusionConfig::image_time_margin_s,
  // the fallback's margin)).
  double sweep_frames_margin_s = 0.5;
  double still_translation_m = 0.005;
  double still_rotation_rad = 0.25 * M_PI / 180;
  double max_distance_m = 8.0;       // fusion's thermal_max_distance_m
  double map_voxel_m = 0.03;         // the mapper's map_voxel_m
  double keyframe_distance_m = 0.15;  // the mapper's KeyframeRule
  double keyframe_angle_rad = 0.15;
  double path_sample_s = 0.25;       // the coverage's viewpoints along the true path
  double tail_s = 10.0;              // simulated after the path ends (the experiment's two sweeps)
  double max_s = 1e9;                // at most this much simulated time (the experiment's --max-s)
  // Diagnostics: a point without a temperature is also checked against the frames within this of
  // its chunk (CoverageEstimate::voxel_late); 0: not checked.
  double late_margin_s = 0.0;
  void validate() const;             // throws std::invalid_argument naming the field
};

struct CoverageEstimate {
  rc::fusion::ThermalCoverageResult coverage;  // over the voxels (point_class per voxel)
  std::vector<float> voxel_xyz;                // the voxels' centroids, 3 per voxel, world frame
  std::vector<float> voxel_t;                  // 1 with a temperature, NaN without
  // Per voxel without a temperature (late_margin_s > 0): 1 when a frame within late_margin_s of
  // one of its points' chunks saw it (the plan's timing missed it), else 0.
  std::vector<std::uint8_t> voxel_late;
  // Per voxel, its points' true surface normals: bit 0 one facing up or down (|n_z| > 0.8: floor,
  // ceiling, a table top), bit 1 one standing (|n_z| < 0.6: walls, furniture sides).
  std::vector<std::uint8_t> voxel_normals;
  std::vector<Eigen::Isometry3d> path;         // the true robot pose every path_sample_s
  double simulated_s = 0;
  long sweeps = 0, keyframes = 0, points = 0, points_with_t = 0;
  long points_fallback = 0;  // of them, by the fallback's frames
};

// pan_at_us: the pan's true angle at a time (us, the world starts at t0_us). The robot follows
// path_text on scene_file's terrain from t0_us; the laser table spins from rest at t0_us.
CoverageEstimate estimateCoverage(const std::string& scene_file, const std::string& path_text,
                                  const std::string& rig_file, const std::function<double(std::int64_t)>& pan_at_us,
                                  std::int64_t t0_us, const CoverageEstimateConfig& cfg = {});

}  // namespace rc::experiments
