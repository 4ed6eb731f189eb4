#include <gtest/gtest.h>

#include <algorithm>
#include <rc/fusion/pipeline.hpp>
#include <rc/sensors/laser_types.hpp>

#include "kernels.hpp"
#include "synth.hpp"

using namespace rc::fusion;
using rc::geometry::fromXyzRpy;
using Eigen::Vector3d;

namespace {

// Robot moving at 0.5 m/s along x while turning at 0.3 rad/s and pitching slowly.
Isometry3d movingRobot(int64_t t_us) {
  const double t = double(t_us - 1'000'000) * 1e-6;
  return fromXyzRpy(0.5 * t, 0.1 * t, 0.02 * t, 0.0, 0.05 * std::sin(t), 0.3 * t);
}

}  // namespace

TEST(Geometry, MatchesTheKinematicChainAndThePoseAtEachBeam) {
  for (int variant = 0; variant < 2; ++variant) {
    LaserRig rig = synth::noddingRig();
    if (variant == 1) {
      rig.chain = rc::geometry::KinematicChain::rotating(60.0 * M_PI / 180, 0.05);
      rig.T_robot_head = fromXyzRpy(0.1, 0, 0.6, 0, 0, 0.2);
    }
    synth::Scene sc;
    sc.addPlane(Vector3d(0, 0, 0), Vector3d::UnitZ(), 20);
    sc.addPlane(Vector3d(6, 0, 0), -Vector3d::UnitX(), 20);
    sc.addPlane(Vector3d(0, 5, 0), -Vector3d::UnitY(), 20);
    sc.addPlane(Vector3d(0, -5, 0), Vector3d::UnitY(), 20);
    synth::SweepSpec sp;
    sp.beams = 361;
    sp.angle_min_rad = -45.0 * M_PI / 180;
    if (variant == 1) sp.q0 = 0, sp.q1 = 2.0;
    const SweepData s = synth::makeSweep(sc, rig, movingRobot, sp);
    const PoseBuffer pb = synth::poseBuffer(movingRobot, s.startUs(), s.endUs());
    Fuser fuser(rig, {}, fusion_test::kernels());
    const FusedCloud c = fuser.geometry(s, pb);
    ASSERT_GT(c.size(), 1000u);
    double worst_s = 0, worst_w = 0;
    for (size_t p = 0; p < c.size(); ++p) {
      const int k = c.grid_index[p], l = k / s.beams, b = k % s.beams;
      const double ang = s.angle_min_rad + b * s.angle_step_rad;
      const Vector3d pr = rig.T_robot_head * rig.chain.point(s.ranges_m[k], ang, s.joint_rad[k]);
      // The odometry buffer's pose (piecewise slerp between 20 ms samples), as the reference.
      const Vector3d pw = pb.require(c.stamps_us[p]) * pr;
      worst_s = std::max(worst_s, (Vector3d(c.xyz_sensor[3 * p], c.xyz_sensor[3 * p + 1], c.xyz_sensor[3 * p + 2]) - pr).norm());
      worst_w = std::max(worst_w, (Vector3d(c.xyz_world[3 * p], c.xyz_world[3 * p + 1], c.xyz_world[3 * p + 2]) - pw).norm());
      EXPECT_EQ(c.stamps_us[p], s.line_stamps_us[l] + int64_t(std::llround(b * s.beam_time_s * 1e6)));
    }
    // Float coordinates (~1e-6 relative at <= 10 m) and the 0.1 mm pose tolerance.
    EXPECT_LT(worst_s, 2e-5) << variant;
    EXPECT_LT(worst_w, 1.5e-4) << variant;
    EXPECT_EQ(c.start_us, s.startUs());
    EXPECT_EQ(c.end_us, s.endUs());
    EXPECT_LT((c.T_world_robot_start.matrix() - movingRobot(s.startUs()).matrix()).norm(), 1e-3);
  }
}

TEST(Geometry, MotionCompensationPutsPointsOnTheTrueSurface) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(6, 0, 0), -Vector3d::UnitX(), 20);  // wall x = 6
  synth::SweepSpec sp;
  sp.lines = 200;  // 5 s: the robot moves 2.5 m and turns 1.5 rad... keep the wall in view
  sp.beams = 121;
  sp.angle_min_rad = -105.0 * M_PI / 180;
  sp.noise_m = 0.01;
  auto robot = [](int64_t t_us) {
    const double t = double(t_us - 1'000'000) * 1e-6;
    return fromXyzRpy(0.5 * t, 0.0, 0.0, 0.0, 0.0, 0.1 * std::sin(2 * t));
  };
  const SweepData s = synth::makeSweep(sc, rig, robot, sp);
  const PoseBuffer pb = synth::poseBuffer(robot, s.startUs(), s.endUs());
  FusionConfig cfg;
  Fuser fuser(rig, cfg, fusion_test::kernels());
  const FusedCloud c = fuser.geometry(s, pb);
  ASSERT_GT(c.size(), 20000u);
  double sum2 = 0, worst = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    const double e = c.xyz_world[3 * p] - 6.0;
    sum2 += e * e;
    worst = std::max(worst, std::fabs(e));
  }
  const double rms = std::sqrt(sum2 / double(c.size()));
  // Range noise of 10 mm along beams within 25 deg of the wall normal: rms <= 10 mm; worst 5 sigma.
  EXPECT_LT(rms, 0.0105);
  EXPECT_GT(rms, 0.008);
  EXPECT_LT(worst, 0.06);
  // Odometry ignored: the robot moved 2.5 m during the sweep, the wall smears accordingly.
  cfg.motion_compensation = false;
  fuser.setConfig(cfg);
  const FusedCloud still = fuser.geometry(s, pb);
  double worst_still = 0;
  for (size_t p = 0; p < still.size(); ++p) worst_still = std::max(worst_still, std::fabs(still.xyz_world[3 * p] - 6.0));
  EXPECT_GT(worst_still, 2.0);
}

TEST(Geometry, MixedEdgesFromRangeJumps) {
  LaserRig rig = synth::noddingRig();
  SweepData s;
  s.angle_min_rad = -0.2;
  s.angle_step_rad = 0.004;
  s.beam_time_s = 1e-5;
  for (int l = 0; l < 3; ++l) {
    LaserLineData line;
    line.stamp_us = 1'000'000 + l * 25'000;
    line.beam_time_s = s.beam_time_s;
    line.angle_min_rad = s.angle_min_rad;
    line.angle_step_rad = s.angle_step_rad;
    for (int b = 0; b < 100; ++b) {
      line.ranges_m.push_back(b < 50 ? 2.0f : (b == 50 ? 2.5f : 3.0f));
      line.joint_rad.push_back(0.001f * l);
    }
    s.append(line);
  }
  PoseBuffer pb;
  pb.add(0, Isometry3d::Identity());
  pb.add(2'000'000, Isometry3d::Identity());
  FusionConfig cfg;
  cfg.mixed_edge_rule = MixedEdgeRule::AnyJump;
  Fuser fuser(rig, cfg, fusion_test::kernels());
  FusedCloud c = fuser.geometry(s, pb);
  ASSERT_EQ(c.size(), 300u);
  for (size_t p = 0; p < c.size(); ++p) {
    const int b = c.grid_index[p] % 100;
    EXPECT_EQ(bool(c.flags[p] & FlagMixedEdge), b >= 49 && b <= 51) << b;
  }
  cfg.mixed_edge_rule = MixedEdgeRule::Isolated;
  fuser.setConfig(cfg);
  c = fuser.geometry(s, pb);
  for (size_t p = 0; p < c.size(); ++p) {
    const int b = c.grid_index[p] % 100;
    EXPECT_EQ(bool(c.flags[p] & FlagMixedEdge), b == 50) << b;
  }
  EXPECT_EQ(fuser.lastStats().mixed, 3u);
}

TEST(Geometry, NormalsOfAPlane) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  const Vector3d n = Vector3d(-1, 0.3, 0.2).normalized();
  sc.addPlane(Vector3d(4, 0, 0), n, 20);
  synth::SweepSpec sp;
  const SweepData s = synth::makeSweep(sc, rig, [](int64_t) { return Isometry3d::Identity(); }, sp);
  const PoseBuffer pb = synth::poseBuffer([](int64_t) { return Isometry3d::Identity(); }, s.startUs(), s.endUs());
  Fuser fuser(rig, {}, fusion_test::kernels());
  const FusedCloud c = fuser.geometry(s, pb);
  const auto& nn = fuser.normals();
  ASSERT_EQ(nn.size(), 3 * c.size());
  size_t with = 0;
  for (size_t p = 0; p < c.size(); ++p) {
    if (std::isnan(nn[3 * p])) continue;
    ++with;
    const double cosang = std::fabs(nn[3 * p] * n.x() + nn[3 * p + 1] * n.y() + nn[3 * p + 2] * n.z());
    EXPECT_GT(cosang, std::cos(0.2 * M_PI / 180)) << p;
  }
  EXPECT_EQ(with, c.size());
}

namespace {

// The normals of a wall 1.5 m ahead turned 35 deg about z (rays meet it at 25-50 deg) and,
// optionally, the floor under the head (a concave floor-wall edge), with Gaussian range noise and
// the pipeline's range smoothing: per point the angle to the true plane's normal (deg) and, for
// the points truly seen at 35-45 deg from the laser head, whether the estimated normal puts them
// beyond 45 deg (the thermal glancing rule). Bands by distance from the edge: 0-3 cm, 3-10 cm,
// beyond.
struct NormalErrors {
  std::vector<double> err[3];
  size_t near45[3] = {0, 0, 0}, flipped[3] = {0, 0, 0};
  double quantile(int b, double q) const {
    auto v = err[b];
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[std::min(v.size() - 1, size_t(q * double(v.size())))];
  }
  double median(int b) const { return quantile(b, 0.5); }
  double flippedFraction(int b) const { return near45[b] ? double(flipped[b]) / double(near45[b]) : NAN; }
};

NormalErrors normalErrors(const FusionConfig& cfg, bool floor, double noise_m) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  const Vector3d nw = Vector3d(-std::cos(35 * M_PI / 180), std::sin(35 * M_PI / 180), 0);
  sc.addPlane(Vector3d(1.5, 0, 0), nw, 20);
  if (floor) sc.addPlane(Vector3d(0, 0, 0), Vector3d::UnitZ(), 20);
  synth::SweepSpec sp;
  sp.q0 = -0.3;
  sp.q1 = floor ? 0.6 : 0.3;
  sp.lines = floor ? 57 : 38;  // 0.9 deg apart, as the rotating rig's lines (40 lines/s at 36 deg/s)
  sp.noise_m = noise_m;
  std::vector<Vector3d> truth;
  std::vector<int> surf;
  const auto I = [](int64_t) { return Isometry3d::Identity(); };
  SweepData s = synth::makeSweep(sc, rig, I, sp, &truth, &surf);
  smoothRanges(s, SmoothConfig{});
  const PoseBuffer pb = synth::poseBuffer(I, s.startUs(), s.endUs());
  Fuser fuser(rig, cfg, fusion_test::kernels());
  const FusedCloud c = fuser.geometry(s, pb);
  const auto& nn = fuser.normals();
  NormalErrors out;
  for (size_t p = 0; p < c.size(); ++p) {
    const size_t k = size_t(c.grid_index[p]);
    const Vector3d n_true = surf[k] == 0 ? nw : Vector3d::UnitZ();
    const Vector3d t = truth[k];
    const double d_edge = !floor ? 1.0 : surf[k] == 0 ? t.z() : std::fabs((t - Vector3d(1.5, 0, 0)).dot(nw));
    const int b = d_edge < 0.03 ? 0 : d_edge < 0.10 ? 1 : 2;
    if (std::isnan(nn[3 * p])) continue;
    const Vector3d n(nn[3 * p], nn[3 * p + 1], nn[3 * p + 2]);
    out.err[b].push_back(std::acos(std::min(1.0, std::fabs(n.dot(n_true)))) * 180 / M_PI);
    const Vector3d x(c.xyz_world[3 * p], c.xyz_world[3 * p + 1], c.xyz_world[3 * p + 2]);
    const Vector3d ray = (x - Vector3d(0, 0, 0.5)).normalized();  // from the laser head
    const double g_true = std::acos(std::min(1.0, std::fabs(ray.dot(n_true)))) * 180 / M_PI;
    if (g_true > 35 && g_true <= 45) {
      ++out.near45[b];
      out.flipped[b] += std::acos(std::min(1.0, std::fabs(ray.dot(n)))) * 180 / M_PI > 45;
    }
  }
  return out;
}

FusionConfig directNeighbours() {
  FusionConfig c;
  c.normal_half_beams = 1;
  c.normal_half_lines = 1;
  return c;
}

FusionConfig wideNormals() {
  FusionConfig c;
  c.normal_half_beams = 8;
  c.normal_half_lines = 2;
  return c;
}

}  // namespace

// The defaults are the direct neighbours (the SIMD grid kernel's normals).
TEST(Geometry, DefaultNormalsAreTheDirectNeighbours) {
  const FusionConfig c;
  EXPECT_EQ(c.normal_half_beams, 1);
  EXPECT_EQ(c.normal_half_lines, 1);
}

// The wider baseline (the option: 8 beams, 2 lines) against the direct neighbours on
// a plane with the simulator's 1 cm range noise, after the shipped smoothing. Measured (the same
// sweep, out/experiments/cover4's normal_noise): median error 1.7 deg against 3.6, 3.5 % of the
// points truly at 35-45 deg beyond 45 against 11.8 %. The bounds leave the wide normals a margin
// of about a third and fail for the direct neighbours.
TEST(Geometry, WideNormalsOnANoisyPlane) {
  NormalErrors wide = normalErrors(wideNormals(), false, 0.01);
  NormalErrors direct = normalErrors(directNeighbours(), false, 0.01);
  ASSERT_GT(wide.near45[2], 1000u);
  EXPECT_EQ(wide.err[2].size(), direct.err[2].size());  // the same points have a normal
  EXPECT_LT(wide.median(2), 2.5);
  EXPECT_GT(direct.median(2), 2.5);
  EXPECT_LT(wide.flippedFraction(2), 0.06);
  EXPECT_GT(direct.flippedFraction(2), 0.06);
}

// Without noise, at the concave floor-wall edge: beyond 10 cm from it (outside the 8-beam, 2-line
// baseline and the smoothing window) the normals are those of the planes (measured p90 0.15 deg);
// within 3 cm the crease rule keeps most tangents from straddling the two planes (measured median
// error 23 deg and 38 % of the points truly at 35-45 deg flipped past 45, against 40 deg and 62 %
// without the rule).
TEST(Geometry, WideNormalsAtAConcaveEdge) {
  NormalErrors e = normalErrors(wideNormals(), true, 0.0);
  ASSERT_GT(e.err[2].size(), 1000u);
  ASSERT_GT(e.near45[0], 30u);
  EXPECT_LT(e.quantile(2, 0.9), 0.5);
  FusionConfig no_rule = wideNormals();
  no_rule.normal_crease_rad = M_PI / 2;
  NormalErrors r = normalErrors(no_rule, true, 0.0);
  EXPECT_LT(e.median(0), 0.8 * r.median(0));
  EXPECT_LT(e.flippedFraction(0), r.flippedFraction(0) - 0.1);
  // The new fields are validated.
  FusionConfig bad;
  bad.normal_crease_rad = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
  bad = FusionConfig{};
  bad.normal_half_beams = 0;
  EXPECT_THROW(bad.validate(), InvalidInput);
}

TEST(Geometry, BadInputIsATypedError) {
  const LaserRig rig = synth::noddingRig();
  Fuser fuser(rig, {}, fusion_test::kernels());
  PoseBuffer pb;
  pb.add(0, Isometry3d::Identity());
  pb.add(10'000'000, Isometry3d::Identity());
  SweepData s;
  s.lines = 2;
  s.beams = 3;
  s.angle_step_rad = 0.01;
  s.line_stamps_us = {1'000'000, 1'025'000};
  s.ranges_m = {1, 1, 1, 1, 1};  // one short
  s.joint_rad.assign(6, 0.0f);
  EXPECT_THROW(fuser.geometry(s, pb), InvalidInput);
  s.ranges_m.push_back(1);
  EXPECT_NO_THROW(fuser.geometry(s, pb));
  s.intensities = {1, 2};
  EXPECT_THROW(fuser.geometry(s, pb), InvalidInput);
  s.intensities.clear();
  s.joint_rad[2] = std::nanf("");
  EXPECT_THROW(fuser.geometry(s, pb), InvalidInput);
  s.joint_rad[2] = 0;
  s.line_stamps_us = {1'025'000, 1'000'000};
  EXPECT_THROW(fuser.geometry(s, pb), InvalidInput);
  s.line_stamps_us = {1'000'000, 1'025'000};
  // NaN, negative and infinite ranges are "no return", not points.
  s.ranges_m = {std::nanf(""), -1.0f, INFINITY, 1.0f, 0.0f, 2.0f};
  const FusedCloud c = fuser.geometry(s, pb);
  EXPECT_EQ(c.size(), 2u);
  // Poses that do not cover the sweep.
  PoseBuffer late;
  late.add(1'010'000, Isometry3d::Identity());
  late.add(2'000'000, Isometry3d::Identity());
  EXPECT_THROW(fuser.geometry(s, late), OutOfRange);
  // Empty sweep: empty cloud.
  EXPECT_EQ(fuser.geometry(SweepData{}, pb).size(), 0u);
  EXPECT_EQ(fuser.fuse(SweepData{}, pb, std::vector<RgbImage>{}, std::vector<ThermalImage>{}).size(), 0u);
  // Lines that do not match.
  SweepData a;
  LaserLineData l1;
  l1.stamp_us = 5;
  l1.ranges_m = {1, 2};
  l1.joint_rad = {0, 0};
  a.append(l1);
  LaserLineData l2 = l1;
  l2.stamp_us = 6;
  l2.ranges_m = {1, 2, 3};
  l2.joint_rad = {0, 0, 0};
  EXPECT_THROW(a.append(l2), InvalidInput);
  LaserLineData l3 = l1;
  l3.joint_rad = {0};
  l3.stamp_us = 7;
  EXPECT_THROW(a.append(l3), InvalidInput);
  LaserLineData l4 = l1;  // same stamp as the first
  EXPECT_THROW(a.append(l4), InvalidInput);
  // Invalid rig / config.
  LaserRig bad = rig;
  bad.chain.axis = Vector3d(1, 1, 0);
  EXPECT_THROW(Fuser{bad}, InvalidInput);
  FusionConfig cfg;
  cfg.max_glancing_rad = -1;
  EXPECT_THROW(Fuser(rig, cfg), InvalidInput);
}

TEST(Geometry, FromSensorsSweep) {
  rc::sensors::Sweep s;
  s.sweep_id = 3;
  s.lines = 1;
  s.beams = 2;
  s.line_stamps_us = {10};
  s.line_seqs = {0};
  s.ranges_m = {1, 2};
  s.intensities = {5, 6};
  s.joint_rad = {0, 0};
  rc::sensors::LaserSpec spec;
  const SweepData d = SweepData::fromSensors(s, spec);
  EXPECT_EQ(d.sweep_id, 3);
  EXPECT_EQ(d.beams, 2);
  EXPECT_DOUBLE_EQ(d.angle_step_rad, spec.angle_step_rad);
  EXPECT_EQ(d.endUs(), 10 + int64_t(std::llround(spec.beam_time_s * 1e6)));
}
