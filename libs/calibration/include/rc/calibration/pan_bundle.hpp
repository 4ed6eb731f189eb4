#pragma once
// The thermal camera on its pan table against the laser, from board placements each scanned once
// by the parked laser and seen by the camera at several pan readings: the three fits the
// calibration in the loop runs (tools/experiments/common/sim_calibration.cpp, step 4) and
// `rc-calibrate pan-bundle` runs on a capture (docs/calibration.md, "pan-bundle"), with their
// refusals:
//  1. calibratePan with each placement's laser board as a known pose in the drawn pan base frame
//     (its start);
//  2. the joint fit: refineExtrinsicsJoint with the pan head as the "laser" frame (every view's
//     corners and its placement's laser points on the board's plane, carried into the pan head's
//     frame at the view's pan reading through the drawn base); refused with fewer than
//     min_placements placements or a camera 1 sigma beyond max_sigma_*;
//  3. the pan axis bundle (refinePanAxisJoint): the pan base against the laser head with the
//     drawing's tolerance as a prior and each placement's laser rectangle's centre and direction
//     (outlines); refused when its camera 1 sigma at any of sigma_pan_rad exceeds max_sigma_*.
// A refused step leaves the result at the step before (the drawing for step 2).
#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/pan.hpp>

#include <string>
#include <vector>

namespace rc::calibration {

struct PanBundleView {
  double pan_rad = 0;  // the pan encoder's reading
  ImageBoard board;    // detectBoardInImage's board in this view (camera frame)
};

struct PanBundlePlacement {
  LaserBoard laser;                  // detectBoardInSweep's board in the placement's sweep (laser head frame)
  std::vector<PanBundleView> views;  // >= 2, at distinct pan readings
};

struct PanBundleOptions {
  JointOptions joint;                     // corners 0.1 px, laser 10 mm along the rays, Huber 3
  double prior_tilt_sigma_rad = 0.006;    // step 3's prior on the base's tilt across its axis (0 = none)
  double prior_shift_sigma_m = 0.003;     // and on its shift across it
  bool outlines = true;                   // step 3 takes each placement's laser rectangle (centre, direction)
  double outline_sigma_m = 0.001;         // m: the rectangle's centre in its plane
  double outline_sigma_rad = 0.0035;      // rad: its direction about its normal
  int bundle_points = 1500;               // laser points per placement in step 3 (0 = all)
  // Step 3: the pan reading's own error per view (rad, 1 sigma; PanAxisOptions::pan_reading_sigma_rad;
  // 0 = the readings taken as exact).
  double pan_reading_sigma_rad = 0;
  int view_points = 300;                  // laser points per view in step 2
  double inset_m = 0.02, max_off_m = 0.03;  // interiorPoints: inside the rectangle, off its plane
  // Pan angles (rad) at which step 3's camera 1 sigma is evaluated besides the views' own:
  // -70..70 deg in steps of 10 (the fusion's pan range).
  std::vector<double> sigma_pan_rad = defaultSigmaPans();
  double max_sigma_m = 0.005, max_sigma_rad = 0.003;  // refusal bounds on the camera's 1 sigma
  int min_placements = 3;  // fewer leave the camera free along the boards' planes
  bool axis = true;        // step 3 (false: the drawn base is kept)
  static std::vector<double> defaultSigmaPans();
  void validate() const;   // throws CalibrationError(InvalidInput) naming the field
};

struct PanBundleResult {
  // "fitted", or "refused (Kind): why"; axis_status "off" when options.axis is false or step 2
  // was refused.
  std::string pan_status = "off", axis_status = "off";
  bool pan_fitted = false, axis_fitted = false;
  // The estimate: the camera's optical frame on the pan head (T_base_camera(q) = Rz(q) T_pan_camera),
  // the pan base in the laser head's frame and on the robot (T_robot_head T_head_base; the drawn
  // base where step 3 was not fitted).
  rc::geometry::Isometry3d T_pan_camera = rc::geometry::Isometry3d::Identity();
  rc::geometry::Isometry3d T_head_base = rc::geometry::Isometry3d::Identity();
  rc::geometry::Isometry3d T_robot_pan = rc::geometry::Isometry3d::Identity();
  int placements = 0, views = 0;
  double start_rms_px = 0;                                  // step 1
  double joint_rms_px = 0, joint_rms_plane_m = 0;           // step 2
  double joint_sigma_m = 0, joint_sigma_rad = 0;            // step 2's camera 1 sigma
  int joint_iterations = 0;
  PanJointResult axis;                                      // step 3 (valid when axis_fitted or sigma-refused)
};

// T_robot_head, T_robot_pan: the drawn laser head and pan base on the robot (Rig.RobotFromHead,
// Rig.Thermal.RobotFromPan; only the pan base in the head frame matters); nominal_T_pan_camera:
// the drawn optical frame on the pan head.
// Placements in capture order (their index is the placement id). Refusals are results, not
// exceptions: a CalibrationError of a step (too few placements, a degenerate fit, a sigma beyond
// its bound, any other) refuses it, as in the experiment. Bad options or a placement with fewer
// than 2 views throw CalibrationError(InvalidInput).
PanBundleResult calibratePanBundle(const rc::geometry::CameraModel& camera, const Board& board, double margin,
                                   const rc::geometry::Isometry3d& T_robot_head,
                                   const rc::geometry::Isometry3d& T_robot_pan,
                                   const rc::geometry::Isometry3d& nominal_T_pan_camera,
                                   const std::vector<PanBundlePlacement>& placements,
                                   const PanBundleOptions& options = {});

}  // namespace rc::calibration
