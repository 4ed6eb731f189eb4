// StreamFusionConfig::assemble_fallback_frames: a sweep whose only thermal frames were exposed
// 1-2 s after its end (the pan table turned there late) gets their temperatures through the
// thermal fallback (2.5 s) only when the assembler delivers frames that far past the sweep; as
// shipped (0.5 s) it gets none. Simulated time throughout.
#include "synth.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <vector>
#include <rc/fusion/stream_fusion.hpp>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

struct Result {
  int fused_before_late_data = 0;  // sweeps fused once the streams passed the sweep's end + 1.1 s
  std::vector<FusedCloud> clouds;
};

Result run(bool assemble_fallback_frames) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 12.0 * p.y(); };
  synth::SweepSpec sp;
  sp.lines = 40;  // 1 s
  const SweepData sw = synth::makeSweep(sc, rig, [](int64_t) { return Isometry3d::Identity(); }, sp);
  const Isometry3d T_robot_cam = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();

  StreamFusionConfig cfg;
  cfg.assemble_fallback_frames = assemble_fallback_frames;
  cfg.assembly.odometry_source = "wheel";
  cfg.assembly.thermal_mount.T_pan_camera = T_robot_cam;
  StreamFusion core(rig, cfg);
  const StreamFusion::Clock::time_point t0{};
  auto odometryUntil = [&](int64_t from, int64_t to) {
    for (int64_t t = from; t <= to; t += 20'000) core.addOdometry(t, Isometry3d::Identity(), "wheel");
  };
  const int64_t end = sw.endUs();
  odometryUntil(sw.startUs() - 600'000, end + 1'100'000);
  // Frames 1.0, 1.05, 1.1 s after the sweep's end, none nearer.
  for (int k = 0; k < 3; ++k) core.addThermal(synth::thermalImage(sc, m, T_robot_cam, end + 1'000'000 + k * 50'000, k), 0.0);
  for (int l = 0; l < sw.lines; ++l) {
    LaserLineData d;
    d.stamp_us = sw.line_stamps_us[l];
    d.seq = l;
    d.sweep_id = 5;
    d.beam_time_s = sw.beam_time_s;
    d.angle_min_rad = sw.angle_min_rad;
    d.angle_step_rad = sw.angle_step_rad;
    d.ranges_m.assign(sw.ranges_m.begin() + l * sw.beams, sw.ranges_m.begin() + (l + 1) * sw.beams);
    d.intensities.assign(sw.intensities.begin() + l * sw.beams, sw.intensities.begin() + (l + 1) * sw.beams);
    d.joint_rad.assign(sw.joint_rad.begin() + l * sw.beams, sw.joint_rad.begin() + (l + 1) * sw.beams);
    core.addLine(std::move(d), t0);
  }
  core.sweepReady(5, sw.lines, t0);
  Result r;
  auto keep = [&](const FusedCloud& c) { r.clouds.push_back(c); };
  r.fused_before_late_data = core.process(t0, keep);
  // The streams pass the sweep's end + 2.5 s.
  odometryUntil(end + 1'120'000, end + 2'700'000);
  core.addThermal(synth::thermalImage(sc, m, T_robot_cam, end + 2'600'000, 3), 0.0);
  core.process(t0, keep);
  return r;
}

}  // namespace

TEST(StreamFallbackFrames, ShippedAssemblyLeavesFramesPastTheMarginOut) {
  const Result r = run(false);
  EXPECT_EQ(r.fused_before_late_data, 1) << "the thermal stream passed the sweep's end + 0.5 s";
  ASSERT_EQ(r.clouds.size(), 1u);
  const FusedCloud& c = r.clouds[0];
  ASSERT_GT(c.size(), 1000u);
  size_t warm = 0;
  for (size_t i = 0; i < c.size(); ++i) warm += (c.flags[i] & FlagTemperature) != 0;
  EXPECT_EQ(warm, 0u) << "no frame within 0.5 s of the sweep";
}

TEST(StreamFallbackFrames, FallbackFramesReachPastTheSweepsEnd) {
  const Result r = run(true);
  EXPECT_EQ(r.fused_before_late_data, 0) << "waits for the streams to pass the sweep's end + 2.5 s";
  ASSERT_EQ(r.clouds.size(), 1u);
  const FusedCloud& c = r.clouds[0];
  ASSERT_GT(c.size(), 1000u);
  size_t warm = 0, in_view = 0;
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  const Isometry3d T_cam_world = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5)).inverse();
  for (size_t i = 0; i < c.size(); ++i) {
    const Vector3d p(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
    const Vector3d q = T_cam_world * p;
    const auto px = m.project(q);
    // Points well inside the frame (5 px from its border) and off the mixed edges.
    if (!px || px->x() < 5 || px->y() < 5 || px->x() > m.width - 5 || px->y() > m.height - 5) continue;
    if (c.flags[i] & FlagMixedEdge) continue;
    ++in_view;
    if (!(c.flags[i] & FlagTemperature)) continue;
    ++warm;
    // The plane's field, 12 degC/m across: 0.3 degC is 2.5 cm at 3 m, about two thermal pixels.
    EXPECT_NEAR(c.temperature_c[i], 20.0 + 12.0 * p.y(), 0.3) << i;
  }
  ASSERT_GT(in_view, 500u);
  EXPECT_EQ(warm, in_view) << "every point inside the late frames takes their temperature";
}
