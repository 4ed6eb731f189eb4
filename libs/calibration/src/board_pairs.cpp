#include <rc/calibration/board_pairs.hpp>

#include <stdexcept>

namespace rc::calibration {

BoardPairs pairBoards(const rc::geometry::CameraModel& camera, const std::vector<LaserBoard>& laser,
                      const std::vector<ImageBoard>& image, size_t max_plane_points) {
  if (laser.size() != image.size())
    throw std::invalid_argument("pairBoards: " + std::to_string(laser.size()) + " laser boards but " +
                                std::to_string(image.size()) + " image boards");
  std::vector<BoardPose> lb, cb;
  for (size_t i = 0; i < laser.size(); ++i) {
    lb.push_back(laser[i].pose);
    cb.push_back(image[i].pose);
  }
  BoardPairs out;
  out.match = matchBoards(lb, cb);
  for (const auto& c : out.match.camera_points) {
    out.pixels.push_back(*camera.project(c));
    out.pixels_pinhole.emplace_back(camera.fx * c.x() / c.z() + camera.cx, camera.fy * c.y() / c.z() + camera.cy);
  }
  out.linear = linearExtrinsics(out.match.laser_points, out.pixels_pinhole, camera.cx, camera.cy);
  for (size_t i = 0; i < laser.size(); ++i) {
    PlaneConstraint pc;
    pc.normal_camera = cb[i].T_sensor_board.linear().col(2);
    pc.d_camera = pc.normal_camera.dot(cb[i].T_sensor_board.translation());
    pc.laser_points = interiorPoints(laser[i], 0.02, 0.03, max_plane_points);
    out.planes.push_back(std::move(pc));
  }
  return out;
}

}  // namespace rc::calibration
