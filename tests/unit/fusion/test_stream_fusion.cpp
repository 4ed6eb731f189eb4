// StreamFusion: a sweep streamed line by line with its thermal frames and odometry comes out as
// the steps of the pipeline give it when called by hand (the reference: smoothing, chunked fusion,
// partial footprints, the blend in time), once, when the sweep is complete; the hot threshold can
// be changed afterwards. Simulated time throughout.
#include "synth.hpp"

#include <gtest/gtest.h>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

struct Streamed {
  SweepData sweep;
  PoseBuffer poses{120.0};
  std::vector<ThermalImage> thermal;
};

Streamed scene() {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 12.0 * p.y(); };
  synth::SweepSpec sp;
  sp.lines = 40;
  sp.noise_m = 0.005;
  auto still = [](int64_t) { return Isometry3d::Identity(); };
  Streamed s;
  s.sweep = synth::makeSweep(sc, rig, still, sp);
  for (int64_t t = s.sweep.startUs() - 600'000; t <= s.sweep.endUs() + 600'000; t += 20'000) s.poses.add(t, Isometry3d::Identity());
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  // Twelve frames around the sweep (1 s long), and a thirteenth past its end plus the image
  // margin (0.5 s), which tells the assembler the thermal stream has passed the sweep.
  const Isometry3d T = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  for (int k = 0; k < 12; ++k) s.thermal.push_back(synth::thermalImage(sc, m, T, s.sweep.startUs() - 200'000 + k * 125'000, k));
  s.thermal.push_back(synth::thermalImage(sc, m, T, s.sweep.startUs() + 1'600'000, 12));
  return s;
}

}  // namespace

TEST(StreamFusion, AStreamedSweepIsFusedAsThePipelineFusesIt) {
  const Streamed in = scene();
  const LaserRig rig = synth::noddingRig();
  StreamFusionConfig cfg;
  const Isometry3d T_robot_cam = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  cfg.assembly.odometry_source = "wheel";
  cfg.assembly.thermal_mount.T_pan_camera = T_robot_cam;  // pan 0: the camera where it was rendered
  StreamFusion core(rig, cfg);
  using Clock = StreamFusion::Clock;
  const Clock::time_point t0{};
  // The stream: odometry, frames, then the lines of sweep 5 and the announcement.
  for (const auto& s : in.poses.samples()) core.addOdometry(s.stamp_us, s.T_world_robot, "wheel");
  for (auto im : in.thermal) core.addThermal(std::move(im), 0.0);
  const SweepData& sw = in.sweep;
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
  EXPECT_EQ(core.process(t0), 0) << "not announced yet, no later line: not complete";
  core.sweepReady(5, sw.lines, t0);
  std::vector<FusedCloud> got;
  EXPECT_EQ(core.process(t0, [&](const FusedCloud& c) { got.push_back(c); }), 1);
  EXPECT_EQ(core.process(t0 + std::chrono::hours(1)), 0) << "fused once";
  ASSERT_EQ(got.size(), 1u);
  const FusedCloud& c = got[0];

  // The reference: the same steps by hand, with the frames the assembler hands out (the twelve
  // within the image margin of the sweep) carrying the mount's pose.
  std::vector<ThermalImage> ims = in.thermal;
  for (auto& im : ims) im.T_robot_camera = cfg.assembly.thermal_mount.T_robot_camera(0.0);
  std::vector<const ThermalImage*> tp;
  for (const auto& im : ims)
    if (im.stamp_us >= sw.startUs() - 500'000 && im.stamp_us <= sw.endUs() + 500'000) tp.push_back(&im);
  ASSERT_EQ(tp.size(), 12u);
  SweepData smoothed = sw;
  smoothed.sweep_id = 5;
  smoothRanges(smoothed, cfg.smooth);
  Fuser fuser(rig, cfg.fusion);
  PoseBuffer poses(120.0);
  for (const auto& s : in.poses.samples())
    if (s.stamp_us >= sw.startUs() - 520'000 && s.stamp_us <= sw.endUs() + 520'000) poses.add(s.stamp_us, s.T_world_robot);
  FusedCloud ref = fuseChunked(fuser, smoothed, poses, {}, tp, cfg.chunk, NAN, cfg.hot);
  if (flagPartialFootprints(ref, sw, cfg.footprint) > 0) binarise(ref, NAN, cfg.hot);
  TimeBlendConfig tb;
  tb.max_gap_s = cfg.time_blend_max_gap_s;
  tb.mixed_test = false;  // ThermalEdgeMode::Blend
  tb.mixed_band = cfg.fusion.thermal_mixed_band;
  tb.edge_step_c = cfg.fusion.thermal_edge_step_c;
  blendThermalInTime(ref, poses, tp, tb);

  EXPECT_EQ(c.sweep_id, 5);
  ASSERT_EQ(c.size(), ref.size());
  EXPECT_EQ(c.xyz_world, ref.xyz_world);
  EXPECT_EQ(c.flags, ref.flags);
  size_t with_t = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    if (!(c.flags[i] & FlagTemperature)) continue;
    ++with_t;
    EXPECT_EQ(c.temperature_c[i], ref.temperature_c[i]) << i;
  }
  EXPECT_GT(with_t, c.size() / 4);
  const auto st = core.status();
  EXPECT_EQ(st.lines, sw.lines);
  EXPECT_EQ(st.thermal, 13);
  EXPECT_EQ(st.sweeps_fused, 1);
  EXPECT_EQ(st.last_sweep_id, 5);
  EXPECT_TRUE(st.last_error.empty()) << st.last_error;
  ASSERT_TRUE(core.sweep(5));
  EXPECT_FALSE(core.sweep(4));

  // A fixed threshold re-binarises the kept sweep: hot where the temperature is >= 26 degC.
  core.setHotThreshold(26.0f);
  const auto h = core.last();
  ASSERT_TRUE(h);
  for (size_t i = 0; i < h->size(); ++i) {
    if (h->flags[i] & FlagTemperature) {
      EXPECT_EQ(bool(h->flags[i] & FlagHot), h->temperature_c[i] >= 26.0f) << i;
    }
  }
  EXPECT_THROW(core.setHotThreshold(1000.0f), InvalidInput);
}
