#pragma once
// Keyframe rules and trajectory metrics.
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace rc::mapping {

// A sweep becomes a keyframe when the robot moved at least distance_m or turned at least
// angle_rad since the last keyframe, or max_gap sweeps passed without one (0 = no limit).
struct KeyframeRule {
  double distance_m = 0.15;
  double angle_rad = 0.15;
  int max_gap = 0;
  void validate() const;  // throws std::invalid_argument
  // sweeps_since: sweeps since the last keyframe (1 = the previous sweep was one).
  bool isKeyframe(const Eigen::Isometry3d& T_world_last_keyframe, const Eigen::Isometry3d& T_world_now, int sweeps_since) const;
};

struct TrajectoryErrors {
  double ate_rmse_m = 0;              // RMSE of the position errors (no alignment: same start)
  double final_drift_m = 0;           // position error of the last pose
  double max_rotation_error_deg = 0;  // largest rotation between estimate and truth
  double final_rotation_error_deg = 0;
  int poses = 0;
};

// Compares estimates with truth pose by pose (same length, >= 1; throws std::invalid_argument).
TrajectoryErrors trajectoryErrors(const std::vector<Eigen::Isometry3d>& estimate, const std::vector<Eigen::Isometry3d>& truth);

}  // namespace rc::mapping
