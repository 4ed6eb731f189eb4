// Camera intrinsics: field of view, projection and undistortion against OpenCV, round trips.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <rc/simulation/camera.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using rc::sim::CameraModel;
constexpr double kPi = 3.14159265358979323846;

CameraModel withDistortion(CameraModel m, double k1, double k2, double p1, double p2, double k3) {
  m.k1 = k1;
  m.k2 = k2;
  m.p1 = p1;
  m.p2 = p2;
  m.k3 = k3;
  return m;
}

// Lenses of the kind calibrated on webcams and thermal cameras: barrel, pincushion, tangential.
std::vector<CameraModel> lenses() {
  const CameraModel w = CameraModel::webcam(), t = CameraModel::thermal();
  return {w, withDistortion(w, -0.28, 0.09, 0.0012, -0.0008, -0.012),
          withDistortion(w, 0.12, -0.03, -0.002, 0.001, 0.0),
          withDistortion(t, -0.35, 0.15, 0.002, 0.0015, -0.03),
          withDistortion(t, 0.05, 0.01, 0.0, 0.0, 0.002)};
}

std::string name(const CameraModel& m) {
  return std::to_string(m.width) + "x" + std::to_string(m.height) + " k1=" + std::to_string(m.k1);
}

TEST(Camera, ThermalFieldOfViewIs50By37_5Degrees) {
  const CameraModel m = CameraModel::thermal();
  EXPECT_EQ(m.width, 320);
  EXPECT_EQ(m.height, 240);
  m.validate();
  // A ray at the edge of the field of view lands on the image's outer edge (pixel edges at -0.5
  // and width - 0.5); closed forms, so 1e-9 px.
  const double h = 25.0 * kPi / 180, v = 18.75 * kPi / 180;
  EXPECT_NEAR(m.project({std::tan(h), 0, 1})->x(), 319.5, 1e-9);
  EXPECT_NEAR(m.project({-std::tan(h), 0, 1})->x(), -0.5, 1e-9);
  EXPECT_NEAR(m.project({0, std::tan(v), 1})->y(), 239.5, 1e-9);
  EXPECT_NEAR(m.project({0, -std::tan(v), 1})->y(), -0.5, 1e-9);
  // The optical axis hits the image centre.
  EXPECT_NEAR(m.project({0, 0, 5})->x(), 159.5, 1e-12);
  EXPECT_NEAR(m.project({0, 0, 5})->y(), 119.5, 1e-12);
  EXPECT_FALSE(m.project({0, 0, -1}));
  EXPECT_FALSE(m.project({1, 0, 0}));
}

TEST(Camera, WebcamIs640By480WithSquarePixelsAnd60Degrees) {
  const CameraModel m = CameraModel::webcam();
  EXPECT_EQ(m.width, 640);
  EXPECT_EQ(m.height, 480);
  EXPECT_NEAR(m.fx, m.fy, 1e-9);
  EXPECT_NEAR(2 * std::atan(320.0 / m.fx), 60.0 * kPi / 180, 1e-12);
  EXPECT_FALSE(m.distorted());
}

TEST(Camera, ProjectionEqualsOpenCvProjectPoints) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const CameraModel& m : lenses()) {
    std::vector<cv::Point3d> pts;
    for (int i = 0; i < 500; ++i)
      pts.emplace_back(0.6 * u(rng), 0.45 * u(rng), 1.0 + 2.0 * (u(rng) + 1));
    const cv::Matx33d K(m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
    const std::vector<double> dist = {m.k1, m.k2, m.p1, m.p2, m.k3};
    std::vector<cv::Point2d> ref;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, ref);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const auto px = m.project({pts[i].x, pts[i].y, pts[i].z});
      ASSERT_TRUE(px);
      // Same formula in double: agreement to rounding (1e-9 px).
      EXPECT_NEAR(px->x(), ref[i].x, 1e-9) << name(m);
      EXPECT_NEAR(px->y(), ref[i].y, 1e-9) << name(m);
    }
  }
}

TEST(Camera, PixelToRayToPixelRoundTripsWithin1e6Px) {
  for (const CameraModel& m : lenses()) {
    m.validate();
    double worst = 0;
    // A dense grid over the whole image, borders and corners included.
    for (int j = 0; j <= 60; ++j)
      for (int i = 0; i <= 80; ++i) {
        const Eigen::Vector2d px(-0.5 + m.width * i / 80.0, -0.5 + m.height * j / 60.0);
        const Eigen::Vector3d ray = m.ray(px);
        EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
        const auto back = m.project(3.7 * ray);
        ASSERT_TRUE(back);
        worst = std::max(worst, (*back - px).norm());
      }
    EXPECT_LT(worst, 1e-6) << name(m);
  }
}

TEST(Camera, UndistortIsTheInverseOfDistortAndMatchesOpenCv) {
  for (const CameraModel& m : lenses()) {
    if (!m.distorted()) continue;
    std::vector<cv::Point2d> px;
    for (int j = 0; j <= 12; ++j)
      for (int i = 0; i <= 16; ++i)
        px.emplace_back(m.width * i / 16.0 - 0.5, m.height * j / 12.0 - 0.5);
    const cv::Matx33d K(m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
    const std::vector<double> dist = {m.k1, m.k2, m.p1, m.p2, m.k3};
    std::vector<cv::Point2d> ref;
    // OpenCV's fixed-point iteration, run long enough to converge on these lenses.
    cv::undistortPoints(
        px, ref, K, dist, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-15));
    for (std::size_t k = 0; k < px.size(); ++k) {
      const Eigen::Vector2d xy = m.normalised({px[k].x, px[k].y});
      // 1e-7 in normalised units is 5e-5 px: far below the round-trip bound, far above
      // OpenCV's residual after 500 iterations.
      EXPECT_NEAR(xy.x(), ref[k].x, 1e-7) << name(m) << " px " << px[k];
      EXPECT_NEAR(xy.y(), ref[k].y, 1e-7) << name(m) << " px " << px[k];
      const Eigen::Vector2d d = m.distort(xy);
      EXPECT_NEAR(m.fx * d.x() + m.cx, px[k].x, 1e-9);
      EXPECT_NEAR(m.fy * d.y() + m.cy, px[k].y, 1e-9);
    }
  }
}

void expectInvalid(const CameraModel& m, const std::string& fragment) {
  try {
    m.validate();
    ADD_FAILURE() << "no error, expected one about " << fragment;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Camera, ValidateRejectsBadModels) {
  CameraModel m = CameraModel::webcam();
  m.width = 0;
  expectInvalid(m, "width");
  m = CameraModel::webcam();
  m.fx = 0;
  expectInvalid(m, "fx");
  m = CameraModel::webcam();
  m.fy = NAN;
  expectInvalid(m, "fy");
  m = CameraModel::webcam();
  m.cx = INFINITY;
  expectInvalid(m, "cx");
  m = CameraModel::webcam();
  m.k2 = NAN;
  expectInvalid(m, "finite");
  // Strong barrel distortion that folds back before the image corners: not invertible.
  expectInvalid(withDistortion(CameraModel::webcam(), -0.9, 0.0, 0, 0, 0), "invertible");
  expectInvalid(withDistortion(CameraModel::thermal(), 0.0, -3.0, 0, 0, 0), "not invertible");
}

}  // namespace
