// StreamFusion: a sweep streamed line by line with its thermal frames and odometry comes out as
// the steps of the pipeline give it when called by hand (the reference: smoothing, chunked fusion,
// partial footprints, the blend in time), once, when the sweep is complete; the hot threshold can
// be changed afterwards. Simulated time throughout.
#include "synth.hpp"

#include <gtest/gtest.h>
#include <cmath>
#include <map>
#include <vector>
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

// fuseSweep's thermal fallback after the partial footprints: where the footprints leave fewer
// than 10 temperatures (too few for the automatic threshold), the threshold is the automatic one
// of the temperatures before them, and the points they took keep no FlagHot. A 3 x 10 grid: beams
// 0-4 at 2 m, 5-9 at 4 m (a depth edge between beams 4 and 5); the beam-4 points at half the
// intensity of their neighbours on the same surface, so the footprint rule takes all three of
// them. A FuseFunction of the test gives 12 points a temperature: nine away from the edge (20-26,
// 36, 40 degC) and the three beam-4 points (50, 60, 70 degC). After the footprints 9 are left.
namespace {

struct EdgeSweep {
  SweepData sweep;
  std::map<int, float> temperature;  // grid index -> degC
};

EdgeSweep edgeSweep(const std::vector<float>& away_c, const std::vector<float>& edge_c) {
  EdgeSweep e;
  SweepData& s = e.sweep;
  s.sweep_id = 1;
  s.lines = 3;
  s.beams = 10;
  s.angle_min_rad = -0.05;
  s.angle_step_rad = 0.01;
  for (int l = 0; l < s.lines; ++l) {
    s.line_stamps_us.push_back(1'000'000 + 25'000 * l);
    for (int b = 0; b < s.beams; ++b) {
      s.ranges_m.push_back(b < 5 ? 2.0f : 4.0f);
      s.intensities.push_back(b == 4 ? 500.0f : 1000.0f);
      s.joint_rad.push_back(0.0f);
    }
  }
  const int away[] = {0, 1, 2, 10, 11, 12, 20, 21, 22};  // beams 0-2: no depth edge next to them
  for (size_t k = 0; k < away_c.size(); ++k) e.temperature[away[k]] = away_c[k];
  for (size_t k = 0; k < edge_c.size(); ++k) e.temperature[int(10 * k + 4)] = edge_c[k];
  return e;
}

// Every beam a point, the chosen ones with their temperature (no images involved).
FuseFunction fixedTemperatures(const std::map<int, float>& temperature) {
  return [temperature](const SweepData& s, const std::vector<const RgbImage*>&, const std::vector<const ThermalImage*>&,
                       FusedCloud& out, FusionStats&) {
    out = FusedCloud();
    out.sweep_id = s.sweep_id;
    out.lines = s.lines;
    out.beams = s.beams;
    out.resize(size_t(s.lines) * size_t(s.beams));
    for (int g = 0; g < s.lines * s.beams; ++g) {
      out.grid_index[size_t(g)] = g;
      out.stamps_us[size_t(g)] = s.line_stamps_us[size_t(g / s.beams)];
      out.xyz_world[3 * size_t(g)] = s.ranges_m[size_t(g)];
      out.intensity[size_t(g)] = s.intensities[size_t(g)];
      const auto it = temperature.find(g);
      if (it != temperature.end()) {
        out.temperature_c[size_t(g)] = it->second;
        out.flags[size_t(g)] = FlagTemperature;
      }
    }
  };
}

StreamFusionConfig edgeConfig() {
  StreamFusionConfig cfg;
  cfg.smooth.enabled = false;  // the footprint rule on these very ranges
  cfg.chunk.chunk_s = 0;       // the whole sweep in one call of the FuseFunction
  cfg.chunk.thermal_fallback_margin_s = 0;
  // An unclamped background rule (median + 1 robust sigma), so that the threshold depends on
  // which temperatures it was computed from.
  cfg.hot.k_mad = 1.0;
  cfg.hot.clamp_lo_c = -100;
  cfg.hot.clamp_hi_c = 500;
  return cfg;
}

}  // namespace

TEST(StreamFusion, TooFewTemperaturesAfterTheFootprintsTakeTheThresholdOfThoseBefore) {
  const std::vector<float> away = {20, 21, 22, 23, 24, 25, 26, 36, 40}, edge = {50, 60, 70};
  const EdgeSweep e = edgeSweep(away, edge);
  const StreamFusionConfig cfg = edgeConfig();
  const FusedCloud c = fuseSweep(fixedTemperatures(e.temperature), e.sweep, PoseBuffer(120.0), {}, {}, cfg, NAN);
  ASSERT_EQ(c.size(), 30u);
  // The footprints took exactly the three edge points' temperatures: 9 are left, too few.
  int left = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const bool edge_point = c.grid_index[i] % 10 == 4;
    EXPECT_EQ(bool(c.flags[i] & FlagMixedEdge), edge_point) << i;
    left += (c.flags[i] & FlagTemperature) != 0;
  }
  ASSERT_EQ(left, 9);
  std::vector<float> after;
  for (float t : away) after.push_back(t);
  EXPECT_THROW(autoHotThreshold(after, cfg.hot), InvalidInput);
  // The threshold: the automatic one of the 12 temperatures before the footprints.
  std::vector<float> before = after;
  before.insert(before.end(), edge.begin(), edge.end());
  const float expected = autoHotThreshold(before, cfg.hot);
  EXPECT_EQ(c.hot_threshold_c, expected);
  EXPECT_GT(expected, 26.0f);  // (about 34.9 here: 36 and 40 hot, 20-26 not)
  EXPECT_LT(expected, 36.0f);
  int hot = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const bool with_t = c.flags[i] & FlagTemperature;
    EXPECT_EQ(bool(c.flags[i] & FlagHot), with_t && c.temperature_c[i] >= expected) << i;
    hot += (c.flags[i] & FlagHot) != 0;
  }
  EXPECT_EQ(hot, 2);  // 36 and 40; the edge points' 50-70 degC were taken, none of them is hot

  // Too few before them as well (4 away + 3 edge = 7): no point is hot, no threshold.
  const EdgeSweep few = edgeSweep({20, 21, 36, 40}, edge);
  const FusedCloud f = fuseSweep(fixedTemperatures(few.temperature), few.sweep, PoseBuffer(120.0), {}, {}, cfg, NAN);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_FALSE(f.flags[i] & FlagHot) << i;
  EXPECT_TRUE(std::isnan(f.hot_threshold_c));

  // A fixed threshold needs no temperatures to decide: 30 degC on the 9 left.
  const FusedCloud x = fuseSweep(fixedTemperatures(e.temperature), e.sweep, PoseBuffer(120.0), {}, {}, cfg, 30.0f);
  EXPECT_EQ(x.hot_threshold_c, 30.0f);
  for (size_t i = 0; i < x.size(); ++i)
    EXPECT_EQ(bool(x.flags[i] & FlagHot), bool(x.flags[i] & FlagTemperature) && x.temperature_c[i] >= 30.0f) << i;

  // With enough temperatures after the footprints (3 more on beam 3, at its neighbours' intensity:
  // the footprint rule keeps them) the threshold is the automatic one of the 12 after, not of the
  // 15 before.
  EdgeSweep many = edgeSweep(away, edge);
  many.temperature[3] = 27;
  many.temperature[13] = 28;
  many.temperature[23] = 29;
  const FusedCloud m = fuseSweep(fixedTemperatures(many.temperature), many.sweep, PoseBuffer(120.0), {}, {}, cfg, NAN);
  std::vector<float> after_many = after;
  for (float t : {27.0f, 28.0f, 29.0f}) after_many.push_back(t);
  EXPECT_EQ(m.hot_threshold_c, autoHotThreshold(after_many, cfg.hot));
  std::vector<float> before_many = after_many;
  before_many.insert(before_many.end(), edge.begin(), edge.end());
  EXPECT_NE(m.hot_threshold_c, autoHotThreshold(before_many, cfg.hot));
}
