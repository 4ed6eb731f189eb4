// rc::fusion::blendThermalInTime: the temperature of a point from the two thermal frames around
// its beam stamp, weighted by time. A camera slides sideways in front of a wall (z = 2 m) whose
// temperature is linear in x; the odometry over-reports the speed by 2.5x (track slip). A point's
// fused position is then off by (v_odo - v) * t_beam and its projection into a frame at t_k by
// (v_odo - v) (t_beam - t_k): the nearest frame's sample is wrong by the gradient times that, the
// time blend is exact (closed form: the error is linear in time and the field linear in x).
#include <rc/fusion/thermal_time_blend.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::fusion;
using Eigen::Vector3d;
using rc::geometry::CameraModel;

namespace {

constexpr double kV = 0.05, kVOdo = 0.125;  // m/s: true sideways speed, what the odometry says
constexpr double kZ = 2.0;                  // the wall
constexpr double kGrad = 200.0;             // degC per m along x
double field(double x) { return 10.0 + kGrad * x; }

Isometry3d at(double t_s, double v) {
  Isometry3d T = Isometry3d::Identity();
  T.translation() = Vector3d(v * t_s, 0, 0);
  return T;
}

// A frame exposed at t (s), rendered from the true pose: each pixel centre's ray hits the wall.
ThermalImage frame(double t_s, int64_t id, const std::function<double(double)>& f = field) {
  ThermalImage im;
  im.stamp_us = int64_t(std::llround(t_s * 1e6));
  im.frame_id = id;
  im.model = CameraModel::thermal();
  im.temperature_c.resize(size_t(im.model.width) * im.model.height);
  for (int v = 0; v < im.model.height; ++v)
    for (int u = 0; u < im.model.width; ++u) {
      const double x = kV * t_s + (u - im.model.cx) / im.model.fx * kZ;
      im.temperature_c[size_t(v) * im.model.width + u] = float(f(x));
    }
  return im;  // T_robot_camera = identity: the optical frame is the robot frame
}

PoseBuffer odometry(double t0, double t1) {
  PoseBuffer pb(100.0);
  for (double t = t0; t <= t1 + 1e-9; t += 0.02) pb.add(int64_t(std::llround(t * 1e6)), at(t, kVOdo));
  return pb;
}

// Points truly at (x, y, kZ) measured at t_b: in the odometry frame off by (v_odo - v) t_b.
FusedCloud cloudOf(const std::vector<std::pair<Vector3d, double>>& pts) {
  FusedCloud c;
  c.resize(pts.size());
  c.hot_threshold_c = 20.0f;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto& [P, tb] = pts[i];
    const Vector3d p = P + Vector3d((kVOdo - kV) * tb, 0, 0);
    for (int k = 0; k < 3; ++k) c.xyz_world[3 * i + k] = float(p[k]);
    c.stamps_us[i] = int64_t(std::llround(tb * 1e6));
    c.flags[i] = FlagTemperature;
    c.temperature_c[i] = 0.0f;  // replaced
    c.thermal_frame_ids[i] = 0;
  }
  return c;
}

// The bilinear sample the nearest frame gives (what the fuser's single best view would give).
double nearestSample(const ThermalImage& im, const PoseBuffer& pb, const Vector3d& p_world) {
  const auto uv = im.model.project((*pb.at(im.stamp_us) * im.T_robot_camera).inverse() * p_world);
  const double u = uv->x(), fu = u - std::floor(u);
  const int u0 = int(std::floor(u)), v0 = int(std::floor(uv->y()));
  const float* T = im.temperature_c.data() + size_t(v0) * im.model.width;
  return (1 - fu) * T[u0] + fu * T[u0 + 1];  // the field is constant along v
}

TEST(TimeBlend, CancelsAVelocityErrorOfTheOdometry) {
  const std::vector<ThermalImage> frames = {frame(0.0, 0), frame(0.125, 1), frame(0.25, 2), frame(0.375, 3)};
  std::vector<const ThermalImage*> fp;
  for (const auto& f : frames) fp.push_back(&f);
  const PoseBuffer pb = odometry(-0.1, 0.5);
  std::vector<std::pair<Vector3d, double>> pts;
  for (double tb : {0.01, 0.05, 0.0625, 0.1, 0.14, 0.2, 0.3, 0.37})
    for (double x : {-0.4, -0.05, 0.0, 0.23, 0.5}) pts.push_back({Vector3d(x, 0.1 * x, kZ), tb});
  FusedCloud c = cloudOf(pts);
  TimeBlendConfig cfg;
  cfg.mixed_test = false;
  const TimeBlendStats st = blendThermalInTime(c, pb, fp, cfg);
  EXPECT_EQ(st.blended, pts.size());
  EXPECT_EQ(st.no_pair, 0u);
  double worst_nearest = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double truth = field(pts[i].first.x());
    ASSERT_TRUE(c.flags[i] & FlagTemperature);
    // Exact up to float storage of the pixels and the point (1e-5 m * 200 degC/m) and bilinear rounding.
    EXPECT_NEAR(c.temperature_c[i], truth, 5e-3) << i;
    EXPECT_EQ(bool(c.flags[i] & FlagHot), c.temperature_c[i] >= 20.0f) << i;
    // The nearest frame alone is off by kGrad (v_odo - v) |t_b - t_k| (up to 0.94 degC here).
    const double tb = pts[i].second;
    const size_t k = size_t(std::lround(tb / 0.125));
    const Vector3d pw(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
    const double near = nearestSample(frames[k], pb, pw);
    EXPECT_NEAR(near - truth, kGrad * (kVOdo - kV) * (tb - 0.125 * double(k)), 5e-3) << i;
    worst_nearest = std::max(worst_nearest, std::abs(near - truth));
    // The frame id recorded is the nearer of the two.
    EXPECT_EQ(c.thermal_frame_ids[i], int32_t(k)) << i;
  }
  EXPECT_GT(worst_nearest, 0.8);  // the test can fail: without the blend the error is large
}

TEST(TimeBlend, LeavesPointsWithoutTwoFramesAroundThemAlone) {
  const std::vector<ThermalImage> frames = {frame(0.0, 0), frame(0.125, 1), frame(0.5, 2)};
  std::vector<const ThermalImage*> fp{&frames[2], &frames[0], &frames[1]};  // any order
  const PoseBuffer pb = odometry(-0.2, 0.7);
  // Before the first frame, in the 0.375 s gap (> max_gap_s 0.2), after the last frame, and one
  // that projects outside the image (x = 5 m at 2 m: beyond the 50 deg field of view).
  FusedCloud c = cloudOf({{Vector3d(0.1, 0, kZ), -0.05},
                          {Vector3d(0.1, 0, kZ), 0.3},
                          {Vector3d(0.1, 0, kZ), 0.6},
                          {Vector3d(5.0, 0, kZ), 0.06},
                          {Vector3d(0.1, 0, kZ), 0.06}});
  c.flags[4] = FlagTemperature | FlagMixedEdge;  // mixed laser returns are not touched
  const FusedCloud before = c;
  const TimeBlendStats st = blendThermalInTime(c, pb, fp, TimeBlendConfig{});
  EXPECT_EQ(st.blended, 0u);
  EXPECT_EQ(st.no_pair, 4u);
  for (size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c.flags[i], before.flags[i]) << i;
    EXPECT_EQ(c.temperature_c[i], before.temperature_c[i]) << i;
  }
}

TEST(TimeBlend, MixedPixelTestOnTheBlend) {
  // A hot/cold step at x = 0 (30 / 0 degC): a point on the step blends to mid-span and becomes
  // a mixed thermal pixel; a point 0.2 m from it keeps a temperature; a point the fuser had
  // rejected as mixed (FlagThermalEdge) but lying clear of the step gets its temperature back.
  auto step = [](double x) { return x > 0 ? 30.0 : 0.0; };
  const std::vector<ThermalImage> frames = {frame(0.0, 0, step), frame(0.125, 1, step)};
  std::vector<const ThermalImage*> fp{&frames[0], &frames[1]};
  const PoseBuffer pb = odometry(-0.1, 0.3);
  // A point on the step, beam half-way between the frames: the odometry's error puts its samples
  // 4.7 mm (0.8 px) past the step on either side, in frame 0 on the hot side (30), in frame 1 on
  // the cold side (0): the blend is 15, mid-span of its 3 x 3 neighbourhoods, a mixed pixel.
  const double tb = 0.0625;
  FusedCloud c = cloudOf({{Vector3d(0.0, 0, kZ), tb}, {Vector3d(0.2, 0, kZ), tb}, {Vector3d(-0.2, 0, kZ), tb}});
  c.flags[2] = FlagThermalEdge | FlagGlancing;
  c.temperature_c[2] = NAN;
  TimeBlendConfig cfg;
  cfg.mixed_band = 0.25;
  const TimeBlendStats st = blendThermalInTime(c, pb, fp, cfg);
  EXPECT_TRUE(c.flags[0] & FlagThermalEdge);
  EXPECT_FALSE(c.flags[0] & FlagTemperature);
  EXPECT_TRUE(std::isnan(c.temperature_c[0]));
  EXPECT_EQ(c.thermal_frame_ids[0], -1);
  EXPECT_TRUE(c.flags[1] & FlagTemperature);
  EXPECT_NEAR(c.temperature_c[1], 30.0, 1e-4);
  EXPECT_TRUE(c.flags[1] & FlagHot);
  EXPECT_TRUE(c.flags[2] & FlagTemperature);
  EXPECT_FALSE(c.flags[2] & (FlagThermalEdge | FlagGlancing | FlagHot));
  EXPECT_NEAR(c.temperature_c[2], 0.0, 1e-4);
  EXPECT_EQ(st.became_edge, 1u);
  EXPECT_EQ(st.edge_cleared, 1u);
  EXPECT_EQ(st.blended, 2u);
}

TEST(TimeBlend, BadInputIsRefused) {
  FusedCloud c = cloudOf({{Vector3d(0, 0, kZ), 0.05}});
  const PoseBuffer pb = odometry(0, 0.2);
  TimeBlendConfig cfg;
  cfg.max_gap_s = 0;
  EXPECT_THROW(blendThermalInTime(c, pb, {}, cfg), InvalidInput);
  cfg = TimeBlendConfig{};
  cfg.mixed_band = 0.5;
  EXPECT_THROW(blendThermalInTime(c, pb, {}, cfg), InvalidInput);
  EXPECT_THROW(blendThermalInTime(c, pb, {nullptr}, TimeBlendConfig{}), InvalidInput);
  ThermalImage bad = frame(0, 0);
  bad.temperature_c.pop_back();
  EXPECT_THROW(blendThermalInTime(c, pb, {&bad}, TimeBlendConfig{}), InvalidInput);
  c.flags.pop_back();  // inconsistent cloud
  EXPECT_THROW(blendThermalInTime(c, pb, {}, TimeBlendConfig{}), InvalidInput);
}

}  // namespace
