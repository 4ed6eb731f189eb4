#pragma once
// The thermal camera's pose relative to its pan table: T_pan_camera, so that at pan angle q
//     T_base_camera(q) = Rz(q) * T_pan_camera          (base: the pan table's fixed frame, z = axis)
//
// Data: the board (a chessboard) at one or more fixed placements, each seen at several pan
// angles. Unknowns: T_pan_camera and each placement's pose in the base frame, fitted together by
// Levenberg-Marquardt on the corners' reprojection error (the camera's intrinsics known).
//
// Pan rotations alone fix only four of the six degrees of freedom: the axis' direction and its
// line in the camera frame. The angle about the axis (where pan 0 looks) and the offset along it
// go with the boards' poses. They are taken from
//  - the boards' poses in the base frame, when given (e.g. found by the laser, whose pose on the
//    robot is known): then all six are estimated;
//  - otherwise from the nominal mount (the drawing's T_pan_camera): only those two components are
//    copied from it, the other four are measured.
// Each view's 180 deg board symmetry is resolved against the placement's first view.
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/geometry/camera_model.hpp>

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace rc::calibration {

struct PanView {
  double pan_rad = 0;
  int placement = 0;                 // index of the board placement (0..)
  std::vector<cv::Point2f> corners;  // the chessboard's inner corners (detected)
};

struct PanOptions {
  rc::geometry::Isometry3d nominal_T_pan_camera = rc::geometry::Isometry3d::Identity();
  // Per placement, the board's pose in the base frame (BoardPose convention: centre origin, x along
  // the width, z away from the sensors), or empty.
  std::vector<BoardPose> known_boards;
  double pixel_sigma = 0.5;
  int max_iterations = 200;
};

struct PanCalibration {
  rc::geometry::Isometry3d T_pan_camera = rc::geometry::Isometry3d::Identity();
  Eigen::Vector3d axis_camera = Eigen::Vector3d::UnitZ();   // pan axis direction, camera frame
  Eigen::Vector3d axis_point_camera = Eigen::Vector3d::Zero();  // its point nearest the camera centre
  std::vector<rc::geometry::Isometry3d> T_base_board;       // per placement (chessboard centre frame)
  double rms_px = 0;
  bool full_pose = false;  // true if known_boards fixed all six degrees of freedom
  int views = 0;
};

// Throws CalibrationError: fewer than 3 views, fewer than 2 distinct pan angles, a placement
// without views, known_boards of the wrong size.
PanCalibration calibratePan(const rc::geometry::CameraModel& camera, const Board& board, double margin,
                            const std::vector<PanView>& views, const PanOptions& options = {});

// The pan table's axis against the laser, with the camera on it: a bundle over board placements,
// each scanned once by the laser and seen by the camera at several pan angles.
//   T_laser_camera(q) = T_laser_base * Rz(q) * T_pan_camera,   T_laser_base = T_laser_base0 * D(c),
//   D(c) = [Rx(c0) Ry(c1), (c2, c3, 0)]  (the base's tilt across its axis and shift across it).
// A rotation about the axis and a shift along it are T_pan_camera's (the gauge), so D has four
// degrees of freedom. Unknowns: c, T_pan_camera and each placement's board pose in the laser frame;
// residuals: every view's corners (through the camera at its pan reading, / corner_sigma_px) and
// every placement's laser board points' distance to its board's plane (/ plane_sigma_m; measured
// along each point's ray from the laser frame's origin when JointOptions::range_residuals), with a
// Huber loss (JointOptions::huber), and the optional prior on c (PanAxisOptions). Without the base's correction (the drawing's T_laser_base0
// held), an error of the pan base or of the laser head's tilt against each other stays in every
// camera pose away from the views' pan angles.
struct PanJointView {
  int placement = 0;
  double pan_rad = 0;                           // the pan encoder's reading
  std::vector<Eigen::Vector3d> object_points;   // chessboard corners in the board's object frame (z = 0)
  std::vector<Eigen::Vector2d> pixels;          // their detected (distorted) pixels
  rc::geometry::Isometry3d T_camera_object = rc::geometry::Isometry3d::Identity();  // e.g. solvePnP
};

struct PanJointResult {
  rc::geometry::Isometry3d T_laser_base = rc::geometry::Isometry3d::Identity();
  rc::geometry::Isometry3d T_pan_camera = rc::geometry::Isometry3d::Identity();
  Eigen::Vector4d base_correction = Eigen::Vector4d::Zero();  // c: rx, ry (rad), tx, ty (m)
  std::vector<rc::geometry::Isometry3d> T_laser_board;        // per placement (object frame)
  double rms_px = 0, rms_plane_m = 0;              // corners (px; with pan_error_rad applied where estimated), planes (m)
  int outlines = 0;                                  // PanAxisOptions::outlines used
  double rms_outline_m = 0, rms_outline_rad = 0;     // their residuals (centre per axis, direction)
  int iterations = 0;
  // The fit's own quality: the 1 sigma of the camera's pose in the laser frame (position m,
  // rotation rad), from the inverse normal matrix (the sigmas taken as the data's, the boards
  // marginalised), worst over the views' pan angles and PanAxisOptions::sigma_pan_rad.
  double camera_sigma_m = 0, camera_sigma_rad = 0;
  // The covariance behind them, of (c, xi) with T_pan_camera = exp(xi) T_pan_camera_start (xi: rotation
  // vector, translation; the boards marginalised), and the fit's reduced chi-square (the weighted
  // residuals' sum of squares over m - n: about 1 when the sigmas are the data's).
  Eigen::Matrix<double, 10, 10> covariance = Eigen::Matrix<double, 10, 10>::Zero();
  double reduced_chi2 = 0;
  // Per view (views' order): the pan reading's error, true angle minus reading, as the fit's
  // residuals give it (its posterior mean; PanAxisOptions::pan_reading_sigma_rad > 0, else empty).
  std::vector<double> pan_error_rad;
};

// The pan mount of `fit` moved by the parameter offset `delta` (c, xi, as PanJointResult::covariance
// orders them; to first order about the fit): T_laser_base = fit.T_laser_base D(delta_c),
// T_pan_camera = exp(delta_xi) fit.T_pan_camera. For drawing rigs from the covariance.
void perturbPanMount(const PanJointResult& fit, const Eigen::Matrix<double, 10, 1>& delta,
                     rc::geometry::Isometry3d& T_laser_base, rc::geometry::Isometry3d& T_pan_camera);

// A placement's board outline as the laser found it (detectBoardInSweep's fitted rectangle, its
// LaserBoard::pose in the laser frame): the in-plane constraint the board's plane lacks. The
// conical beam dilates the laser's board outwards by about its footprint's radius on every side
// (4-10 mm), so the rectangle's size is biased, but its centre and its in-plane direction are not
// (to first order: the dilation is the same on opposite sides). Only those are used.
struct PanBoardOutline {
  bool valid = false;                                      // false: this placement has none
  Eigen::Vector3d centre_laser = Eigen::Vector3d::Zero();  // the rectangle's centre (laser frame, m)
  Eigen::Vector3d axis_laser = Eigen::Vector3d::UnitX();   // its width direction (unit; the sign is free)
  Eigen::Vector3d normal_laser = Eigen::Vector3d::UnitZ(); // its plane's normal (unit; the sign is free)
};

// refinePanAxisJoint's options: the residuals' sigmas and loss, and an optional prior on the base's
// correction D (the drawing's tolerance of the pan base against the laser head: a tilt of its axis
// and a shift across it), a residual c_i / sigma per component; 0 = no prior.
struct PanAxisOptions {
  JointOptions joint;
  double prior_tilt_sigma_rad = 0;  // on c0, c1
  double prior_shift_sigma_m = 0;   // on c2, c3
  // The laser's board outlines (empty = none, else one per placement): per valid outline three
  // residuals, the board's centre (T_object_outline's origin through the placement's board pose)
  // against the outline's centre along the outline's two in-plane axes (/ outline_sigma_m), and
  // the board's width direction against the outline's, turned about its normal (the angle modulo
  // pi, / outline_sigma_rad).
  std::vector<PanBoardOutline> outlines;
  // The outline's frame (origin at the board's centre, x along its width, z its normal) in the
  // views' object frame (the chessboard's: e.g. a translation to the corner grid's centre when
  // the pattern is centred on the board).
  rc::geometry::Isometry3d T_object_outline = rc::geometry::Isometry3d::Identity();
  double outline_sigma_m = 0.002;    // m: the rectangle's centre in its plane
  double outline_sigma_rad = 0.005;  // rad: its direction about its normal
  std::vector<double> sigma_pan_rad;  // further pan angles at which camera_sigma_* are evaluated
  // The pan reading's own error (rad, 1 sigma; 0 = the readings exact): each view's true angle is
  // its reading plus an unknown error of this sigma, one per view and common to its corners (an
  // encoder of step d: d / sqrt(12)). It is marginalised (the corners' covariance of a view is
  // corner_sigma^2 I + s^2 j j^T, j their image motion per radian of pan), so it enters the fit's
  // weights and its covariance; PanJointResult::pan_error_rad gives each view's posterior mean.
  double pan_reading_sigma_rad = 0;
  void validate() const;              // throws CalibrationError(InvalidInput) naming the field
};

// views: >= 2 placements, each with >= 2 views at distinct pan angles; laser_points[p]: the laser's
// points on placement p's board (laser frame), non-empty. Each view's 180 deg board symmetry is
// resolved against its placement's first view. Throws CalibrationError.
PanJointResult refinePanAxisJoint(const rc::geometry::CameraModel& camera,
                                  const rc::geometry::Isometry3d& T_laser_base0,
                                  const rc::geometry::Isometry3d& initial_T_pan_camera,
                                  const std::vector<PanJointView>& views,
                                  const std::vector<std::vector<Eigen::Vector3d>>& laser_points,
                                  const JointOptions& options = {});
PanJointResult refinePanAxisJoint(const rc::geometry::CameraModel& camera,
                                  const rc::geometry::Isometry3d& T_laser_base0,
                                  const rc::geometry::Isometry3d& initial_T_pan_camera,
                                  const std::vector<PanJointView>& views,
                                  const std::vector<std::vector<Eigen::Vector3d>>& laser_points,
                                  const PanAxisOptions& options);

// The camera pose in the base frame at a pan angle.
rc::geometry::Isometry3d panCameraPose(const rc::geometry::Isometry3d& T_pan_camera, double pan_rad);

// The pan axis in a camera frame (direction, and its point nearest the camera centre).
void panAxisInCamera(const rc::geometry::Isometry3d& T_pan_camera, Eigen::Vector3d& axis,
                     Eigen::Vector3d& point);

}  // namespace rc::calibration
