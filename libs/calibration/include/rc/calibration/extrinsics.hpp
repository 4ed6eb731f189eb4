#pragma once
// Laser-camera extrinsics: T_camera_laser from 3D points measured by the laser (its frame) and
// their pixels in the camera image.
//
//  1. linearExtrinsics: the cost-efficient system's linear method, Tsai's for non-coplanar
//     points. With x = u - cx, y = v - cy (undistorted pixels) and a point P in the laser frame,
//     x / y = fx (r1.P + Tx) / (fy (r2.P + Ty)), i.e. for every point
//        [y P^T, y, -x P^T, -x] . v = 0,   v = g [a r1, a Tx, r2, Ty], a = fx / fy.
//     The n >= 7 rows form A v = 0; v is A's right singular vector of the smallest singular
//     value. |r2| = 1 gives |g|, |a r1| gives a; g's sign puts the points in front of the
//     camera; r3 = r1 x r2 and R is made orthonormal (nearest rotation, SVD). Tz and fx then
//     follow by linear least squares from fx (r1.P + Tx) - x Tz = x r3.P (and the same in y
//     with fy = fx / a).
//  2. refineExtrinsics: Levenberg-Marquardt on the 6-DoF pose, minimising the reprojection error
//     (through the full CameraModel with distortion) and, optionally, the distance of the laser's
//     board points to the board plane the camera observed (Zhang & Pless 2004), each residual
//     divided by its sigma, with a Huber loss.
//  3. matchBoards: pairs the board seen by the laser (its rectangle) with the board seen by the
//     camera (its pose from the chessboard), resolving each board's 180 deg symmetry, and gives
//     the 3D-2D correspondences of the board's outer corners.
//
// Errors: CalibrationError with a kind (too few points, degenerate geometry, bad input).
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/pose.hpp>

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::calibration {

class CalibrationError : public std::runtime_error {
 public:
  enum class Kind {
    TooFewPoints,  // fewer correspondences / views than the method needs
    Degenerate,    // coplanar or collinear points, parallel boards, a rank-deficient system
    InvalidInput,  // sizes differ, non-finite values, points behind the camera
    NotFound,      // a board was not found in the data
  };
  CalibrationError(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

const char* kindName(CalibrationError::Kind kind);

struct LinearExtrinsics {
  rc::geometry::Isometry3d T_camera_laser = rc::geometry::Isometry3d::Identity();
  double fx = 0, fy = 0;        // estimated by the method (the camera's own come from intrinsics)
  double rms_px = 0;            // reprojection RMS of the pinhole model with (fx, fy, cx, cy)
  double singular_ratio = 0;    // smallest / second smallest singular value of A (noise measure)
};

// points: laser frame (m); pixels: undistorted pixel coordinates (pinhole with the camera's cx,
// cy). Needs n >= 7 non-coplanar points in front of the camera. Throws CalibrationError.
LinearExtrinsics linearExtrinsics(const std::vector<Eigen::Vector3d>& points,
                                  const std::vector<Eigen::Vector2d>& pixels, double cx, double cy);

// A board plane seen by the camera, n . X = d in the camera frame (n unit), and laser points on
// that board (laser frame, measured along rays from the laser frame's origin).
struct PlaneConstraint {
  Eigen::Vector3d normal_camera = Eigen::Vector3d::UnitZ();
  double d_camera = 1.0;
  std::vector<Eigen::Vector3d> laser_points;
};

struct RefineOptions {
  double pixel_sigma = 1.0;     // px, of a correspondence's pixel (the laser corner's error in px)
  double plane_sigma_m = 0.01;  // m, of a laser point's distance to the plane (range noise)
  double huber = 3.0;           // Huber threshold on normalised residuals; <= 0 = plain squares
  int max_iterations = 100;
  bool use_correspondences = true;
  bool use_planes = true;
  // Plane residuals as range errors along the laser's rays (from the laser frame's origin), the
  // laser's noise model, rather than orthogonal distances (biased orientations at oblique
  // incidence). rms_plane_m is then a range RMS.
  bool range_residuals = true;
};

struct RefineResult {
  rc::geometry::Isometry3d T_camera_laser = rc::geometry::Isometry3d::Identity();
  double rms_px = 0;       // over the correspondences (distorted pixels)
  double rms_plane_m = 0;  // over the plane points
  int iterations = 0;
  bool converged = false;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // (rot, trans)
};

// pixels are as measured (distorted); the camera model projects with its distortion. The pose is
// perturbed as exp([w, t]) * T. Throws CalibrationError if there is nothing to fit or the
// problem does not constrain all six degrees of freedom.
RefineResult refineExtrinsics(const rc::geometry::CameraModel& camera,
                              const rc::geometry::Isometry3d& initial_T_camera_laser,
                              const std::vector<Eigen::Vector3d>& points,
                              const std::vector<Eigen::Vector2d>& pixels,
                              const std::vector<PlaneConstraint>& planes,
                              const RefineOptions& options = {});

// Joint refinement (a small bundle adjustment): the extrinsics together with every board's pose
// in the camera frame and, optionally, the focal length (fx and fy scaled together, the aspect
// kept) and the principal point. Residuals:
//  - each board's chessboard corners, reprojected from the board pose through the camera model
//    (distortion included), over corner_sigma_px;
//  - each laser point on a board, its range error to that board's plane (the plane of the board
//    pose, so of the corners as well) along its ray from the laser frame's origin, over
//    plane_sigma_m.
// The laser's ranges are metric and unbiased, the corners' scale comes from the focal length: the
// planes therefore tell the focal length, which Zhang's method on other views leaves uncertain by
// ~0.05 % (a 1-2 mm error in every board's depth at 2 m). No edge or corner of the laser's board
// is used: a conical beam biases the edges outwards.
struct JointBoard {
  std::vector<Eigen::Vector3d> object_points;  // chessboard corners in the board frame (z = 0)
  std::vector<Eigen::Vector2d> pixels;         // their measured (distorted) pixels
  rc::geometry::Isometry3d T_camera_board = rc::geometry::Isometry3d::Identity();  // initial, e.g. solvePnP
  std::vector<Eigen::Vector3d> laser_points;   // laser points on this board (laser frame)
};

struct JointOptions {
  double corner_sigma_px = 0.1;  // the chessboard corners' sub-pixel noise
  double plane_sigma_m = 0.01;   // the laser's range noise
  double huber = 3.0;            // on normalised residuals; <= 0 = plain squares
  bool estimate_focal = false;   // one common scale of fx and fy (needs boards over a wide depth range)
  bool estimate_principal_point = false;
  bool range_residuals = true;   // as RefineOptions::range_residuals
  int max_iterations = 60;
};

struct JointResult {
  rc::geometry::Isometry3d T_camera_laser = rc::geometry::Isometry3d::Identity();
  rc::geometry::CameraModel camera;                        // with the refined fx, fy (cx, cy)
  std::vector<rc::geometry::Isometry3d> T_camera_board;    // refined board poses
  double rms_px = 0, rms_plane_m = 0;
  int iterations = 0;
  bool converged = false;
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();  // of the extrinsics (rot, trans)
};

// Needs >= 3 boards whose planes are not parallel, each with >= 4 corners and some laser points.
// Throws CalibrationError.
JointResult refineExtrinsicsJoint(const rc::geometry::CameraModel& camera,
                                  const rc::geometry::Isometry3d& initial_T_camera_laser,
                                  const std::vector<JointBoard>& boards, const JointOptions& options = {});

// A rectangular board's pose in a sensor frame: origin at the rectangle's centre, x along the
// side of length width, y along height, z = x cross y pointing away from the sensor.
struct BoardPose {
  rc::geometry::Isometry3d T_sensor_board = rc::geometry::Isometry3d::Identity();
  double width = 0.3, height = 0.4;  // m
  // Corners in the sensor frame, counter-clockwise in the board frame: (-w/2,-h/2), (w/2,-h/2),
  // (w/2,h/2), (-w/2,h/2).
  std::array<Eigen::Vector3d, 4> corners() const;
};

struct BoardMatch {
  std::vector<Eigen::Vector3d> laser_points;   // outer corners, laser frame
  std::vector<Eigen::Vector3d> camera_points;  // the same corners from the camera's board pose
  std::vector<bool> flipped;                   // per board: laser board turned by 180 deg
  rc::geometry::Isometry3d T_camera_laser_rigid = rc::geometry::Isometry3d::Identity();  // 3D-3D fit
  double rigid_rms_m = 0;
};

// Pairs laser and camera boards (same order, same size), choosing each board's 180 deg turn
// so that one rigid transform fits all corners best. Needs >= 2 boards whose planes are not
// parallel. Throws CalibrationError.
BoardMatch matchBoards(const std::vector<BoardPose>& laser_boards,
                       const std::vector<BoardPose>& camera_boards);

// Least-squares rigid transform B = T * A (Kabsch/Umeyama without scale); >= 3 non-collinear.
rc::geometry::Isometry3d rigidFit(const std::vector<Eigen::Vector3d>& A,
                                  const std::vector<Eigen::Vector3d>& B);

// Pose errors: translation (m) and rotation angle (rad) of estimate vs truth.
double translationError(const rc::geometry::Isometry3d& estimate, const rc::geometry::Isometry3d& truth);
double rotationError(const rc::geometry::Isometry3d& estimate, const rc::geometry::Isometry3d& truth);

// exp of a 6-vector (w rotation vector, t translation) as a rigid transform (t taken directly).
rc::geometry::Isometry3d expPose(const Eigen::Matrix<double, 6, 1>& xi);

}  // namespace rc::calibration
