#pragma once
// The laser-camera extrinsics' inputs from boards seen by both sensors: the boards paired
// (matchBoards), their outer corners' pixels through the camera's lens and through its pinhole,
// Tsai's linear estimate on the pinhole pixels, and each board's plane constraint (the camera's
// plane with the laser's interior points). What rc-calibrate extrinsics, the calibration
// experiment and the calibration in the loop all start refineExtrinsics and
// refineExtrinsicsJoint from.
#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/geometry/camera_model.hpp>

#include <cstddef>
#include <vector>

namespace rc::calibration {

struct BoardPairs {
  BoardMatch match;
  std::vector<Eigen::Vector2d> pixels;          // match.camera_points through the camera's lens
  std::vector<Eigen::Vector2d> pixels_pinhole;  // ... through its pinhole (fx, fy, cx, cy)
  LinearExtrinsics linear;                      // linearExtrinsics on pixels_pinhole
  std::vector<PlaneConstraint> planes;          // one per board, in the boards' order
};

// laser[i] and image[i] are the same board. max_plane_points caps each board's laser points
// (interiorPoints: 0.02 m inset, 0.03 m off the plane; 0 = all). Throws CalibrationError (from
// matchBoards and linearExtrinsics) and std::invalid_argument when the lists differ in length.
BoardPairs pairBoards(const rc::geometry::CameraModel& camera, const std::vector<LaserBoard>& laser,
                      const std::vector<ImageBoard>& image, size_t max_plane_points = 0);

}  // namespace rc::calibration
