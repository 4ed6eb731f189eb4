#pragma once
// The simulated calibration board and the views of it that the calibration experiment and the
// calibration in the loop (sim_calibration) both render: the board's pose from the scene, a
// camera looking at it, whether it is in view, a noisy grey image in which its corners show, a
// robot pose before it, and the scene with the board leaned back.
#include <rc/calibration/board_detect.hpp>
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <opencv2/core.hpp>

#include <functional>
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

// The board stand for the laser-camera extrinsics: the scene with the board leaned back by
// lean_deg, its renderer, its simulated laser and the board's truth.
struct BoardStand {
  double lean_deg = 0;
  std::shared_ptr<const rc::sim::Scene> scene;
  std::unique_ptr<rc::sim::Renderer> renderer;
  std::unique_ptr<rc::sim::SimulatedLaser> laser;
  BoardTruth bt;
};
// One stand per lean (deg), each laser built from `laser`.
std::vector<BoardStand> boardStands(const rc::sim::Scene& scene, const std::vector<double>& leans_deg,
                                    const rc::sim::LaserModel& laser);

// The extrinsics capture: the robot before the stands in turn (stand k % n for pair k), at an
// azimuth sweeping -40..40 deg over `poses` pairs (+-4 deg jitter), 1.3-2.1 m from the board's
// foot and yawed by up to +-8 deg (three draws from rng), the RGB camera (true model rgb_true,
// true mount T_robot_rgb) rendering the board with noise (rng) and the laser sweeping it
// (`sweep`, given the stand, the robot pose, the pair index k and the attempt index tries). A pose
// counts when the board is in view, the image detector (`board` with `margin`, rgb_cal) and the
// sweep detector (the 0.30 x 0.40 m board) find it; at most 20 x poses attempts. on_pair (optional) sees each pair before it is kept.
struct BoardPairs {
  std::vector<rc::calibration::LaserBoard> laser;
  std::vector<rc::calibration::ImageBoard> image;
};
using StandSweep = std::function<rc::calibration::LaserGrid(const BoardStand&, const rc::geometry::Isometry3d& T_world_robot,
                                                            int k, int tries)>;
using OnBoardPair = std::function<void(int k, const BoardStand&, const rc::geometry::Isometry3d& T_world_robot,
                                       const cv::Mat& image, const rc::calibration::LaserGrid& grid,
                                       const rc::calibration::LaserBoard&, const rc::calibration::ImageBoard&)>;
BoardPairs captureBoardPairs(const std::vector<BoardStand>& stands, int poses, const rc::geometry::CameraModel& rgb_true,
                             const rc::geometry::Isometry3d& T_robot_rgb, const rc::geometry::CameraModel& rgb_cal,
                             const rc::calibration::Board& board, double margin, std::mt19937_64& rng, const StandSweep& sweep, const OnBoardPair& on_pair = {});

}  // namespace rc::experiments
