// Panorama geometry: pan angle <-> columns, and stitching frames of a known temperature world.
#include <rc/sensors/panorama.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::sensors;

namespace {
rc::geometry::Isometry3d opticalFromBody(bool portrait) {
  rc::geometry::Isometry3d T = rc::geometry::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  if (portrait) T.linear() = T.linear() * rc::geometry::Rz(M_PI / 2);
  return T;
}
// A world whose temperature depends on azimuth only: 20 + 10 * az (degC per rad).
PanFrame render(const rc::geometry::CameraModel& cam, const rc::geometry::Isometry3d& T, double pan) {
  PanFrame f;
  f.pan_rad = pan;
  f.temperature_c.resize(size_t(cam.width) * cam.height);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector2d xn = cam.normalised(Eigen::Vector2d(x, y));
      const Eigen::Vector3d d = rc::geometry::Rz(pan) * (T.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1));
      f.temperature_c[size_t(y) * cam.width + x] = float(20 + 10 * std::atan2(d.y(), d.x()));
    }
  return f;
}
}  // namespace

TEST(Panorama, PortraitThermalCameraGivesThePapersExtent) {
  // 320x240 over 50 deg across 320 px, mounted portrait: 37.5 deg horizontally, 50 deg vertically;
  // panned -90..+90 deg the panorama spans 217.5 deg x 50 deg.
  const auto cam = rc::geometry::CameraModel::fromFov(320, 240, 50 * M_PI / 180, 2 * std::atan(std::tan(25 * M_PI / 180) * 0.75));
  const auto T = opticalFromBody(true);
  std::vector<PanFrame> frames;
  for (int k = 0; k < 9; ++k) frames.push_back(render(cam, T, (-90 + 22.5 * k) * M_PI / 180));
  const auto g = stitchPanorama(frames, cam, T);
  const double width_deg = g.width * g.rad_per_column * 180 / M_PI;
  const double height_deg = g.height * g.rad_per_row * 180 / M_PI;
  // The frame's horizontal extent is 2 atan(120 / f) = 38.2 deg for a pinhole whose 320 px span
  // 50 deg (37.5 deg in the paper's linear figures); one column of rounding.
  const double f = 160 / std::tan(25 * M_PI / 180);
  EXPECT_NEAR(width_deg, 180 + 2 * std::atan(120 / f) * 180 / M_PI, 0.2);
  EXPECT_NEAR(height_deg, 50.0, 0.2);
  // Column <-> azimuth: every covered pixel reads the world's 20 + 10 az.
  int checked = 0;
  for (int r = 0; r < g.height; r += 7)
    for (int c = 0; c < g.width; c += 7) {
      const float t = g.temperature_c[size_t(r) * g.width + c];
      if (std::isnan(t)) continue;
      const double az = g.az_left_rad - (c + 0.5) * g.rad_per_column;
      EXPECT_NEAR(t, 20 + 10 * az, 0.05) << r << " " << c;  // bilinear sampling of a smooth field
      ++checked;
    }
  EXPECT_GT(checked, 0.9 * (g.width / 7) * (g.height / 7));
}

TEST(Panorama, RejectsBadInput) {
  const auto cam = rc::geometry::CameraModel::fromFov(32, 24, 0.8, 0.6);
  EXPECT_THROW(stitchPanorama({}, cam, opticalFromBody(false)), std::invalid_argument);
  PanFrame bad;
  bad.temperature_c.resize(10);
  EXPECT_THROW(stitchPanorama({bad}, cam, opticalFromBody(false)), std::invalid_argument);
}
