#pragma once
// The laser's rigid placement on the robot from a drive: hand-eye calibration of the scan
// registration's motions against the odometry's.
//
// The self-calibration of the laser's mount on its table (laser_mount.hpp) makes a sweep straight;
// the sweep's rigid placement on the robot (the head's mount, the table axis' tilt, the rotation
// about the axis) leaves it straight and is taken from the drawing. If the pipeline places every
// point at X * p (p: the point in the true robot frame, X: the placement error, a few mrad), a
// registration between two sweeps returns B = X A X^-1 for the robot's true motion A between them:
//
//   B X = X A   <=>   rotvec(B) = R_X rotvec(A),   t_B = R_X t_A + (I - R_B) t_X.
//
// The odometry measures A (its translation up to a scale s: wheel radius and slip, t_A = s *
// t_odom). A ground robot's drive constrains R_X fully when it both turns (the turns' axes give the
// two tilts) and drives straight (the legs' directions give the yaw and the pitch); t_X only across
// the turn axes (x, y), weakly (a turn of a rad moves the sensor by a |t_X|): a prior holds it.
//
// Method: alternating closed forms, each weighted by the motions' noise and a Huber weight:
//   1. R_X: Wahba's problem (SVD) on the rotation-vector pairs (rotvec(A), rotvec(B)) and the
//      translation pairs (s t_A, t_B - (I - R_B) t_X);
//   2. (t_X, s): linear least squares on t_B - s R_X t_A - (I - R_B) t_X = 0 with the priors
//      t_X ~ N(0, prior_translation_sigma_m^2), s ~ N(1, prior_scale_sigma^2);
// until the step is small. The rotation's information is H = sum w [R a]x^T [R a]x over both kinds
// of pairs (a perturbation R <- Exp(d) R); a direction with too little information (the drive did
// not turn, or did not drive straight) is Degenerate.
//
// The correction of a rig: T_robot_head_corrected = X^-1 * T_robot_head, and the same X^-1 on every
// mount calibrated against the laser (the cameras), which keeps their relation to the laser.
//
// Errors: CalibrationError (InvalidInput: non-finite motions; TooFewPoints: fewer than min_pairs;
// Degenerate: a rotation direction the motions do not constrain).
#include <rc/calibration/extrinsics.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace rc::calibration {

// One interval of the drive: the robot's motion between two stamps as the odometry measures it
// (T_start_end in the odometry's robot frame) and as the registration of the sweeps taken at those
// stamps finds it (T_target_source: the later sweep in the earlier one's frame).
//
// A sweep is not taken in an instant: every line is placed by the odometry's pose at its own stamp,
// so a point seen at time t carries the placement error conjugated by the robot's motion since the
// sweep's start, M(t) X M(t)^-1. A robot that turns while it scans tilts its sweep about an axis
// that turns with it, and the sweep as a whole carries X as seen from the robot's pose at about the
// sweep's mean stamp, not at its start. With M_target, M_source the odometry's motions from each
// sweep's start to its mean point stamp (T_start_mid), the pair holds exactly (to first order in
// the motion's change across a sweep) between those frames:
//
//   B' = M_target^-1 B M_source = X A' X^-1,   A' = M_target^-1 A M_source,
//
// which the estimator uses. Identity (the default): the sweep taken as if at its start; the
// estimate then falls short of X where the robot turns during a sweep (a gain of about 1/2 on a
// pair whose source sweep turns throughout, unit test).
struct MotionPair {
  Eigen::Isometry3d odometry = Eigen::Isometry3d::Identity();      // A (translation up to the scale)
  Eigen::Isometry3d registration = Eigen::Isometry3d::Identity();  // B
  Eigen::Isometry3d target_start_mid = Eigen::Isometry3d::Identity();  // M_target: odometry, start -> mean stamp
  Eigen::Isometry3d source_start_mid = Eigen::Isometry3d::Identity();  // M_source: odometry, start -> mean stamp
};

struct PlacementHandEyeOptions {
  double rotation_sigma_rad = 0.004;     // 1 sigma of a pair's rotation-vector mismatch (both sides), > 0
  double translation_sigma_m = 0.02;     // 1 sigma of a pair's translation mismatch, > 0
  double prior_translation_sigma_m = 0.005;  // prior on t_X (the drawing's tolerance), > 0
  bool estimate_scale = true;            // false: s = 1
  double prior_scale_sigma = 0.1;        // prior on s about 1, > 0
  double huber_sigmas = 3.0;             // residuals beyond this many sigma weigh less, > 0
  double max_rotation_sigma_rad = 0.01;  // Degenerate when a rotation direction's 1 sigma exceeds it, > 0
  int min_pairs = 6;                     // >= 2
  int max_iterations = 50;               // >= 1
  double tolerance = 1e-9;               // stop when the step's rad / m norm is below, > 0
  void validate() const;                 // throws std::invalid_argument naming the field
};

struct PlacementHandEyeResult {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();  // B X = X A: T_placed_true
  double odometry_scale = 1;                             // s: true translation / odometry's
  Eigen::Vector3d rotation_sigma_rad = Eigen::Vector3d::Zero();     // 1 sigma of rotvec(R_X), robot axes
  Eigen::Vector3d translation_sigma_m = Eigen::Vector3d::Zero();    // 1 sigma of t_X (prior-limited where unobserved)
  double scale_sigma = 0;
  // RMS over the pairs of the residuals' norms with X = identity, s = 1 (before) and with the estimate.
  double rms_rotation_before_rad = 0, rms_rotation_after_rad = 0;
  double rms_translation_before_m = 0, rms_translation_after_m = 0;
  int pairs = 0;
  int downweighted = 0;  // pairs with a Huber weight < 1 at the end
  int iterations = 0;
};

// Deterministic for (pairs, options). Throws CalibrationError (see above).
PlacementHandEyeResult estimatePlacementHandEye(const std::vector<MotionPair>& pairs,
                                                const PlacementHandEyeOptions& options = {});

}  // namespace rc::calibration
