// rc::calibration::pairBoards on noise-free boards of a known laser-camera transform: the matched
// corners, their pixels through the lens and the pinhole, Tsai's linear estimate (exact on exact
// data) and each board's plane constraint (the camera's plane, the laser's interior points).
#include <rc/calibration/board_pairs.hpp>
#include <rc/geometry/kinematics.hpp>

#include <gtest/gtest.h>

#include <random>
#include <stdexcept>

namespace {

namespace cal = rc::calibration;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::geometry::fromXyzRpy;

// The camera's optical frame 0.3 m above the laser, looking along the laser's x axis.
Isometry3d truthCameraLaser() {
  Isometry3d T_laser_body = fromXyzRpy(0.02, -0.01, 0.30, 0.02, -0.03, 0.04);
  Isometry3d T_body_optical = Isometry3d::Identity();
  T_body_optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return (T_laser_body * T_body_optical).inverse();
}

struct Boards {
  std::vector<cal::LaserBoard> laser;
  std::vector<cal::ImageBoard> image;
};

// Boards 0.3 x 0.4 m about 1.5 m in front; each laser board holds a 0.01 m grid of points on its
// face (30 x 40, half a step in from the edges), of which 26 x 36 lie at least 0.02 m inside them.
Boards makeBoards(const Isometry3d& T_camera_laser, int n) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  Boards out;
  for (int b = 0; b < n; ++b) {
    cal::LaserBoard lb;
    lb.pose.T_sensor_board = fromXyzRpy(1.5 + 0.3 * u(rng), 0.4 * u(rng), 0.3 * u(rng), 0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng));
    lb.normal = lb.pose.T_sensor_board.linear().col(2);
    lb.d = lb.normal.dot(lb.pose.T_sensor_board.translation());
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 40; ++j) lb.inliers.push_back(lb.pose.T_sensor_board * Vector3d(-0.145 + 0.01 * i, -0.195 + 0.01 * j, 0));
    cal::ImageBoard ib;
    ib.pose = lb.pose;
    ib.pose.T_sensor_board = T_camera_laser * lb.pose.T_sensor_board;
    out.laser.push_back(lb);
    out.image.push_back(ib);
  }
  return out;
}

TEST(PairBoards, ExactBoardsGiveTheTransformAndThePlanes) {
  const Isometry3d T = truthCameraLaser();
  auto cam = rc::geometry::CameraModel::webcam();
  cam.k1 = -0.2, cam.k2 = 0.05;  // pixels through the lens differ from the pinhole's
  const Boards b = makeBoards(T, 4);
  const auto p = cal::pairBoards(cam, b.laser, b.image);
  ASSERT_EQ(p.match.laser_points.size(), 16u);  // four outer corners a board
  ASSERT_EQ(p.pixels.size(), 16u);
  ASSERT_EQ(p.pixels_pinhole.size(), 16u);
  for (size_t i = 0; i < 16; ++i) {
    const Vector3d& c = p.match.camera_points[i];
    EXPECT_EQ(p.pixels[i], *cam.project(c)) << i;
    EXPECT_NEAR(p.pixels_pinhole[i].x(), cam.fx * c.x() / c.z() + cam.cx, 1e-9) << i;
    EXPECT_GT((p.pixels[i] - p.pixels_pinhole[i]).norm(), 1e-3) << i;  // the distortion is in pixels only
    EXPECT_LT((T * p.match.laser_points[i] - c).norm(), 1e-9) << i;   // the same corner in both frames
  }
  // Noise-free corners: the linear method is exact up to rounding.
  EXPECT_LT(cal::translationError(p.linear.T_camera_laser, T), 1e-6);
  EXPECT_LT(cal::rotationError(p.linear.T_camera_laser, T), 1e-6);
  ASSERT_EQ(p.planes.size(), 4u);
  for (size_t k = 0; k < 4; ++k) {
    const auto& cb = b.image[k].pose.T_sensor_board;
    EXPECT_LT((p.planes[k].normal_camera - cb.linear().col(2)).norm(), 1e-12);
    EXPECT_NEAR(p.planes[k].d_camera, cb.linear().col(2).dot(cb.translation()), 1e-12);
    EXPECT_EQ(p.planes[k].laser_points.size(), size_t(26 * 36)) << k;  // the 0.02 m inset
  }
  // The cap strides the interior points.
  EXPECT_EQ(cal::pairBoards(cam, b.laser, b.image, 100).planes[0].laser_points.size(), 100u);
}

TEST(PairBoards, ListsOfDifferentLengthsAreRefused) {
  const Boards b = makeBoards(truthCameraLaser(), 3);
  auto image = b.image;
  image.pop_back();
  EXPECT_THROW(cal::pairBoards(rc::geometry::CameraModel::webcam(), b.laser, image), std::invalid_argument);
}

}  // namespace
