#include "sim_board.hpp"

#include <rc/calibration/board_detect.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <stdexcept>
#include <variant>

namespace rc::experiments {

namespace cal = rc::calibration;
using Eigen::Vector3d;
using rc::geometry::CameraModel;
using rc::geometry::Isometry3d;

BoardTruth boardTruth(const rc::sim::Scene& scene) {
  const int i = scene.findPrimitive("board");
  if (i < 0) throw std::runtime_error("scene has no primitive named 'board'");
  const auto* box = std::get_if<rc::sim::Box>(&scene.primitives()[size_t(i)].shape);
  if (!box) throw std::runtime_error("the scene's 'board' is not a box");
  BoardTruth b;
  const Eigen::Matrix3d R = box->R_world_box;
  b.normal = -R.col(0);
  b.centre = box->centre + b.normal * box->size.x() / 2;
  b.T_world_face = Isometry3d::Identity();
  b.T_world_face.linear().col(0) = -R.col(1);
  b.T_world_face.linear().col(1) = R.col(2);
  b.T_world_face.linear().col(2) = b.normal;
  b.T_world_face.translation() = b.centre;
  const double hw = box->size.y() / 2, hh = box->size.z() / 2;
  for (auto [u, v] : {std::pair{-hw, -hh}, {hw, -hh}, {hw, hh}, {-hw, hh}})
    b.outline.push_back(b.T_world_face * Vector3d(u, v, 0));
  return b;
}

// An optical frame at `pos` looking at `aim`, rolled about its axis.
Isometry3d lookAt(const Vector3d& pos, const Vector3d& aim, double roll) {
  const Vector3d z = (aim - pos).normalized();
  Vector3d x = z.cross(Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Vector3d::UnitX();
  x.normalize();
  const Vector3d y = z.cross(x);
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.linear() = T.linear() * rc::geometry::Rz(roll);
  T.translation() = pos;
  return T;
}

bool boardInView(const CameraModel& m, const Isometry3d& T_world_cam, const BoardTruth& b, double margin) {
  const Isometry3d T = T_world_cam.inverse();
  for (const auto& p : b.outline) {
    const auto px = m.project(T * p);
    if (!px || px->x() < margin || px->y() < margin || px->x() > m.width - 1 - margin ||
        px->y() > m.height - 1 - margin)
      return false;
  }
  // Facing the camera.
  return b.normal.dot(T_world_cam.translation() - b.centre) > 0;
}

cv::Mat renderGrey(rc::sim::Renderer& r, const CameraModel& m, const Isometry3d& T_world_cam, std::mt19937_64& rng) {
  std::vector<std::uint8_t> bgr(size_t(m.width) * m.height * 3);
  rc::sim::RgbOptions o;
  o.samples_per_axis = 3;
  r.renderRgb(T_world_cam, m, bgr.data(), o);
  // The board's silver and beige have the same luminance; they differ in colour (the beige tape
  // absorbs blue), so corners are found in blue minus red, as one would with the real board:
  // there the silver cells look like the (grey) background and the board like a chessboard with
  // a white border.
  cv::Mat img(m.height, m.width, CV_8UC3, bgr.data()), grey;
  std::vector<cv::Mat> ch;
  cv::split(img, ch);
  cv::Mat blue, red;
  ch[0].convertTo(blue, CV_32F);
  ch[2].convertTo(red, CV_32F);
  grey = cal::normaliseTo8Bit(cv::Mat(blue - red));
  cv::Mat noise(grey.size(), CV_32F);
  std::normal_distribution<float> n(0.f, 2.f);
  for (int y = 0; y < noise.rows; ++y)
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = n(rng);
  cv::Mat f;
  grey.convertTo(f, CV_32F);
  f += noise;
  f.convertTo(grey, CV_8U);
  return grey;
}

// A robot pose on the ground looking towards `target` with a yaw offset.
Isometry3d robotPose(const Vector3d& target_ground, double azimuth, double distance, double yaw_offset) {
  const Vector3d p = target_ground - distance * Vector3d(std::cos(azimuth), std::sin(azimuth), 0);
  return rc::geometry::fromXyzRpy(p.x(), p.y(), 0, 0, 0, azimuth + yaw_offset);
}

std::shared_ptr<const rc::sim::Scene> leanedScene(const rc::sim::Scene& scene, double lean_rad) {
  auto prims = scene.primitives();
  const int i = scene.findPrimitive("board");
  if (i < 0) throw std::runtime_error("scene has no primitive named 'board'");
  auto* box = std::get_if<rc::sim::Box>(&prims[size_t(i)].shape);
  if (!box) throw std::runtime_error("the scene's 'board' is not a box");
  box->R_world_box = rc::geometry::Ry(lean_rad);
  return std::make_shared<const rc::sim::Scene>(rc::sim::Scene::build(
      scene.name(), scene.materials(), prims, scene.environment(), scene.heatSources()));
}

std::optional<rc::geometry::Isometry3d> handHeldView(const BoardTruth& bt, bool thermal, std::mt19937_64& rng) {
  using Eigen::Vector3d;
  constexpr double kDeg = M_PI / 180.0;
  std::uniform_real_distribution<double> u(0, 1);
  const double dmin = thermal ? 0.55 : 0.6, dmax = thermal ? 1.0 : 1.5;
  const double d = dmin + (dmax - dmin) * u(rng);
  const double tilt = 50 * kDeg * std::sqrt(u(rng)), az = 2 * M_PI * u(rng);
  const Vector3d e1 = bt.T_world_face.linear().col(0), e2 = bt.T_world_face.linear().col(1);
  const Vector3d dir = (std::cos(tilt) * bt.normal + std::sin(tilt) * (std::cos(az) * e1 + std::sin(az) * e2)).normalized();
  const Vector3d pos = bt.centre + d * dir;
  if (pos.z() < 0.15) return std::nullopt;
  const Vector3d aim = bt.centre + (u(rng) - 0.5) * 0.5 * d * e1 + (u(rng) - 0.5) * 0.4 * d * e2;
  const double roll = (u(rng) - 0.5) * 60 * kDeg + (u(rng) < 0.3 ? M_PI / 2 : 0);
  return lookAt(pos, aim, roll);
}

std::vector<BoardStand> boardStands(const rc::sim::Scene& scene, const std::vector<double>& leans_deg,
                                    const rc::sim::LaserModel& laser) {
  constexpr double kDeg = M_PI / 180.0;
  std::vector<BoardStand> stands;
  for (double lean : leans_deg) {
    BoardStand s;
    s.lean_deg = lean;
    s.scene = leanedScene(scene, lean * kDeg);
    s.renderer = std::make_unique<rc::sim::Renderer>(s.scene);
    s.laser = std::make_unique<rc::sim::SimulatedLaser>(s.scene, laser);
    s.bt = boardTruth(*s.scene);
    stands.push_back(std::move(s));
  }
  return stands;
}

BoardPairs captureBoardPairs(const std::vector<BoardStand>& stands, int poses, const CameraModel& rgb_true,
                             const Isometry3d& T_robot_rgb, const CameraModel& rgb_cal, const cal::Board& board,
                             double margin, std::mt19937_64& rng, const StandSweep& sweep, const OnBoardPair& on_pair) {
  constexpr double kDeg = M_PI / 180.0;
  std::uniform_real_distribution<double> u(0, 1);
  BoardPairs out;
  for (int k = 0, tries = 0; k < poses && tries < 20 * poses; ++tries) {
    const BoardStand& st = stands[size_t(k) % stands.size()];
    const Vector3d ground(st.bt.centre.x(), st.bt.centre.y(), 0);
    const double az = (-40 + 80.0 * (k + 0.5) / poses + 8 * (u(rng) - 0.5)) * kDeg;
    const double dist = 1.3 + 0.8 * u(rng);
    const Isometry3d T_world_robot = robotPose(ground, az, dist, (u(rng) - 0.5) * 16 * kDeg);
    const Isometry3d T_world_cam = T_world_robot * T_robot_rgb;
    if (!boardInView(rgb_true, T_world_cam, st.bt, 10)) continue;
    const cv::Mat img = renderGrey(*st.renderer, rgb_true, T_world_cam, rng);
    const auto ib = cal::detectBoardInImage(img, board, margin, rgb_cal);
    if (!ib) continue;
    const cal::LaserGrid grid = sweep(st, T_world_robot, k, tries);
    cal::LaserBoard b;
    try {
      b = cal::detectBoardInSweep(grid, cal::RectBoard{0.30, 0.40});
    } catch (const cal::CalibrationError&) {
      continue;
    }
    if (on_pair) on_pair(k, st, T_world_robot, img, grid, b, *ib);
    out.image.push_back(*ib);
    out.laser.push_back(b);
    ++k;
  }
  return out;
}

}  // namespace rc::experiments
