#pragma once
// The simulated calibration board and the views of it that the calibration experiment and the
// calibration in the loop (sim_calibration) both render: the board's pose from the scene, a
// camera looking at it, whether it is in view, a noisy grey image in which its corners show, a
// robot pose before it, and the scene with the board leaned back.
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <random>
#include <vector>

namespace rc::experiments {

// The board's geometry in the world (from the scene's `board` box): its front face's frame.
struct BoardTruth {
  rc::geometry::Isometry3d T_world_face;  // centre of the -x face, x: along u (right), y: up (v), z: outward normal
  Eigen::Vector3d centre, normal;
  std::vector<Eigen::Vector3d> outline;  // the four outer corners
};

// Throws std::runtime_error if the scene has no box named `board`.
BoardTruth boardTruth(const rc::sim::Scene& scene);
// An optical frame at `pos` looking at `aim`, rolled about its axis.
rc::geometry::Isometry3d lookAt(const Eigen::Vector3d& pos, const Eigen::Vector3d& aim, double roll);
// A hand-held view for intrinsics: the camera 0.55-1 m (thermal) or 0.6-1.5 m (RGB) from the board's
// centre, up to 50 deg off its normal, aimed within a quarter (across) and a fifth (up) of that
// distance of the centre, rolled by up to 30 deg (three times in ten by 90 deg more). Seven draws
// from rng; nullopt after the first three when the camera would be below 0.15 m.
std::optional<rc::geometry::Isometry3d> handHeldView(const BoardTruth& bt, bool thermal, std::mt19937_64& rng);
// The whole board (its outline `margin` px inside the image) in view, and facing the camera.
bool boardInView(const rc::geometry::CameraModel& m, const rc::geometry::Isometry3d& T_world_cam, const BoardTruth& b, double margin);
// The RGB view as the corner detector gets it (blue minus red, 8-bit) with Gaussian pixel noise.
cv::Mat renderGrey(rc::sim::Renderer& r, const rc::geometry::CameraModel& m, const rc::geometry::Isometry3d& T_world_cam, std::mt19937_64& rng);
// A robot pose on the ground looking towards `target` with a yaw offset.
rc::geometry::Isometry3d robotPose(const Eigen::Vector3d& target_ground, double azimuth, double distance, double yaw_offset);
// The scene with the board box turned by lean_rad about the world y axis (R_world_box = Ry).
std::shared_ptr<const rc::sim::Scene> leanedScene(const rc::sim::Scene& scene, double lean_rad);

}  // namespace rc::experiments
