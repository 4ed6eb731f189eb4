#pragma once
// Finding the rectangular calibration board automatically, in a laser sweep and in an image.
//
// Laser (detectBoardInSweep): the sweep is a grid of points (scan line x beam, NaN = no return).
//  1. Planes are pulled out one after another by RANSAC (3-point hypotheses scored on a sample,
//     then least squares on the inliers); each plane's inliers are split into connected patches
//     on the scan grid. A patch whose in-plane extent (principal axes) matches the board's size
//     (within size_tolerance) is the board.
//  2. Edge points: along every scan line and every beam column, the first and last board point
//     of each run, moved half a grid step outwards (the edge lies between the last beam on the
//     board and the first beam off it), projected onto the plane.
//     A beam is a cone, not a ray: at a board in front of a farther background any part of the
//     footprint on the board returns the board, so the board is seen dilated by the footprint's
//     reach on each side, and a footprint that reaches further one way than the other (across the
//     scan plane: the lines' direction) moves the outline that way. With the grid's intensities
//     (edge_from_intensity), a run's end beams carry the fraction of their footprint on the board:
//     their intensity against the board's own further in (the median of the run's beams 3-5 steps
//     inwards, at nearly the same range and incidence), clipped to [0, 1]. The edge is then where
//     the covered fractions integrate to (the area rule: with a step response sampled every grid
//     step, the edge lies sum(f) - 1/2 steps beyond the last fully covered beam), i.e. each run's
//     edge moves inwards by sum(1 - f) steps over its partly covered end beams (at most 3). That
//     places the edge against the footprint's energy centroid (the beam's axis) on either side,
//     whatever the footprint's shape; where the background wins a partly covered beam instead,
//     the edge keeps that beam's share out.
//  3. The known width x height rectangle is fitted to the edge points in the plane
//     (Levenberg-Marquardt over centre and angle, Huber loss), started from the patch's centroid
//     and principal axes. Result: the board's pose (BoardPose, origin at its centre) and the
//     plane inliers (for the plane constraint).
//
// Image (detectBoardInImage): chessboard corners (findChessboardCorners, or the SB detector) on a
// normalised 8-bit image, sub-pixel refinement, then the board pose by solvePnP with the camera's
// intrinsics; returned as a BoardPose (centre origin, z away from the camera) for a chessboard
// whose inner corners sit margin metres inside the board's outer edge.
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/geometry/camera_model.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace rc::calibration {

struct LaserGrid {
  int lines = 0, beams = 0;
  std::vector<Eigen::Vector3f> points;  // lines * beams, row-major by line; NaN = no return
  // Optional: the returns' intensities (any linear unit), the same layout; empty = not measured.
  std::vector<float> intensities;
  const Eigen::Vector3f& at(int line, int beam) const { return points[size_t(line) * beams + beam]; }
};

struct RectBoard {
  double width = 0.30, height = 0.40;  // m (the paper's infrared board)
};

struct BoardDetectOptions {
  double plane_threshold_m = 0.03;  // RANSAC inlier distance (3 sigma of a 10 mm range noise)
  int ransac_iterations = 400;
  int max_planes = 10;              // planes examined before giving up
  int min_board_points = 60;
  double size_tolerance = 0.25;     // relative, on the patch's extents
  std::uint64_t seed = 1;
  // With the grid's intensities: each edge point moved inwards by the part of the footprint that
  // missed the board in the beams at the run's end (step 2 above). Without intensities, ignored.
  // Off by default: it removes the footprint's dilation (the edge points' residual halves) but not
  // the outlines' rotation about the table's axis that the pan bundle inherits, and on tuning seed
  // 101 the bundle's error at 70 deg grew (docs/calibration.md, "Where the bias is").
  bool edge_from_intensity = false;
};

struct LaserBoard {
  BoardPose pose;  // laser frame
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // plane normal, towards the sensor
  double d = 0;                                       // normal . X = d
  std::vector<Eigen::Vector3d> inliers;               // board points (laser frame)
  std::vector<Eigen::Vector3d> edge_points;           // edge estimates on the plane
  double plane_rms_m = 0, edge_rms_m = 0;
  // With edge_from_intensity and intensities: edge points whose run ends in partly covered beams
  // (moved inwards), and their mean move in grid steps (0 otherwise).
  int edge_points_partial = 0;
  double edge_mean_deficit_steps = 0;
};

// Throws CalibrationError(NotFound) when no patch of the board's size is found, InvalidInput on a
// malformed grid.
LaserBoard detectBoardInSweep(const LaserGrid& grid, const RectBoard& board,
                              const BoardDetectOptions& options = {});

// The board's points at least `inset` m inside its fitted rectangle and within max_off m of its
// plane, at most max_points of them (evenly strided; 0 = all): the plane constraint's data,
// without the edge returns that a conical beam mixes with the background. Inside is tested where
// each point's ray (from the sensor origin) meets the plane, so that the selection does not
// depend on the range noise.
std::vector<Eigen::Vector3d> interiorPoints(const LaserBoard& board, double inset = 0.02, double max_off = 0.03,
                                            size_t max_points = 1500);

struct ImageBoard {
  std::vector<cv::Point2f> corners;  // inner corners, as found
  BoardPose pose;                    // camera frame
  // The chessboard's own frame in the camera frame (solvePnP's): boardPoints(board) map to the
  // camera by T_camera_object (for refineExtrinsicsJoint).
  rc::geometry::Isometry3d T_camera_object = rc::geometry::Isometry3d::Identity();
  double pnp_rms_px = 0;
};

// A float image (e.g. thermal, °C) to 8 bits: linear between the 1st and 99th percentiles.
cv::Mat normaliseTo8Bit(const cv::Mat& image);

// Chessboard with board.inner corners of board.square, its outer edge `margin` beyond the outer
// inner corners (the paper's board: 5x7 inner corners, 0.05 m, margin 0.05 -> 0.3 x 0.4 m).
// image: 8-bit grey/BGR, or float (normalised first). Returns nullopt if no board is found.
std::optional<ImageBoard> detectBoardInImage(const cv::Mat& image, const Board& board, double margin,
                                             const rc::geometry::CameraModel& camera,
                                             const DetectOptions& options = {});

// The boards of refineExtrinsicsJoint: board i's corners (boardPoints order), their pixels and
// pose from images[i], its laser points from planes[i]. Throws std::invalid_argument if the two
// lists differ in length.
std::vector<JointBoard> jointBoards(const Board& board, const std::vector<ImageBoard>& images,
                                    const std::vector<PlaneConstraint>& planes);

// cv::Mat K and distortion of a CameraModel, and back.
rc::geometry::CameraModel cameraModel(const Result& r);

}  // namespace rc::calibration
