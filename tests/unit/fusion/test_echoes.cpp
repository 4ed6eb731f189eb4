// Mixed returns from a multi-echo laser's echoes (EchoMixedRule): a second echo flags the beam,
// the neighbour rule stays for beams without echo information, and sweeps without echoes fuse
// exactly as before.
#include <gtest/gtest.h>

#include <rc/fusion/pipeline.hpp>

#include "kernels.hpp"
#include "synth.hpp"

using namespace rc::fusion;

namespace {

// Three lines of 100 beams: 2 m for b < 50, a blended in-between return (2.5 m, one echo) at
// b = 50, 3 m beyond. Echo counts: 1 everywhere but `two` (two echoes) and `none` (no echo
// counted), unless with_echoes is false.
SweepData edgeSweep(bool with_echoes, int two = 20, int none = -1) {
  SweepData s;
  for (int l = 0; l < 3; ++l) {
    LaserLineData line;
    line.stamp_us = 1'000'000 + l * 25'000;
    line.beam_time_s = 1e-5;
    line.angle_min_rad = -0.2;
    line.angle_step_rad = 0.004;
    for (int b = 0; b < 100; ++b) {
      line.ranges_m.push_back(b < 50 ? 2.0f : (b == 50 ? 2.5f : 3.0f));
      line.joint_rad.push_back(0.001f * l);
      if (with_echoes) line.echo_counts.push_back(b == two ? 2 : b == none ? 0 : 1);
    }
    s.append(line);
  }
  return s;
}

PoseBuffer still() {
  PoseBuffer pb;
  pb.add(0, Isometry3d::Identity());
  pb.add(2'000'000, Isometry3d::Identity());
  return pb;
}

std::vector<int> mixedBeams(const FusedCloud& c) {
  std::vector<int> out;
  for (size_t p = 0; p < c.size(); ++p)
    if (c.flags[p] & FlagMixedEdge) out.push_back(c.grid_index[p] % 100);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

TEST(EchoMixed, SecondEchoFlagsTheBeamBesidesTheNeighbourRule) {
  const PoseBuffer pb = still();
  FusionConfig cfg;  // Isolated neighbour rule, EchoMixedRule::Add (the defaults)
  ASSERT_EQ(cfg.echo_mixed_rule, EchoMixedRule::Add);
  Fuser fuser(synth::noddingRig(), cfg, fusion_test::kernels());
  // Beam 20 lies on a flat stretch: no neighbour rule could see it; its second echo does.
  FusedCloud c = fuser.geometry(edgeSweep(true), pb);
  EXPECT_EQ(mixedBeams(c), (std::vector<int>{20, 50}));
  EXPECT_EQ(fuser.lastStats().mixed, 6u);
  EXPECT_EQ(fuser.lastStats().mixed_by_echo, 3u);
  // A second echo beside a range jump (beam 49, the foreground side of the edge): flagged, where
  // the Isolated rule alone leaves it.
  c = fuser.geometry(edgeSweep(true, 49), pb);
  EXPECT_EQ(mixedBeams(c), (std::vector<int>{49, 50}));
  // Mixed points are rejected for colour and temperature like the neighbour rule's.
  for (size_t p = 0; p < c.size(); ++p)
    if (c.grid_index[p] % 100 == 49) EXPECT_TRUE(c.flags[p] & FlagMixedEdge);
}

TEST(EchoMixed, ReplaceTrustsTheEchoesAndKeepsNeighboursWhereNoEchoWasCounted) {
  const PoseBuffer pb = still();
  FusionConfig cfg;
  cfg.echo_mixed_rule = EchoMixedRule::Replace;
  Fuser fuser(synth::noddingRig(), cfg, fusion_test::kernels());
  // Beam 50 has one echo: the echoes say one surface, so only beam 20 is mixed.
  EXPECT_EQ(mixedBeams(fuser.geometry(edgeSweep(true), pb)), (std::vector<int>{20}));
  // Beam 50 without an echo counted: the neighbour rule decides it.
  EXPECT_EQ(mixedBeams(fuser.geometry(edgeSweep(true, 20, 50), pb)), (std::vector<int>{20, 50}));
  // With the neighbour rule off, Add is the echoes alone too.
  cfg.echo_mixed_rule = EchoMixedRule::Add;
  cfg.mixed_edge_rule = MixedEdgeRule::Off;
  fuser.setConfig(cfg);
  EXPECT_EQ(mixedBeams(fuser.geometry(edgeSweep(true), pb)), (std::vector<int>{20}));
}

TEST(EchoMixed, WithoutEchoesOrWithTheRuleOffTheCloudIsUnchanged) {
  const PoseBuffer pb = still();
  FusionConfig cfg;
  Fuser fuser(synth::noddingRig(), cfg, fusion_test::kernels());
  const FusedCloud plain = fuser.geometry(edgeSweep(false), pb);
  EXPECT_EQ(mixedBeams(plain), (std::vector<int>{50}));
  EXPECT_EQ(fuser.lastStats().mixed_by_echo, 0u);
  cfg.echo_mixed_rule = EchoMixedRule::Off;
  fuser.setConfig(cfg);
  const FusedCloud off = fuser.geometry(edgeSweep(true), pb);
  EXPECT_EQ(off.flags, plain.flags);
  EXPECT_EQ(off.xyz_world, plain.xyz_world);
  EXPECT_EQ(off.grid_index, plain.grid_index);
  EXPECT_EQ(fuser.lastStats().mixed_by_echo, 0u);
}

TEST(EchoMixed, ChunkedFusionCarriesTheEchoes) {
  const PoseBuffer pb = still();
  Fuser fuser(synth::noddingRig(), FusionConfig{}, fusion_test::kernels());
  const SweepData s = edgeSweep(true);
  const FusedCloud whole = fuser.geometry(s, pb);
  ChunkConfig chunk;
  chunk.chunk_s = 0.02;  // one line per chunk (lines 25 ms apart)
  chunk.context_s = 0.03;
  FusionStats st;
  const FusedCloud parts = fuseChunked(fuser, s, pb, {}, {}, chunk, NAN, {}, &st);
  EXPECT_EQ(mixedBeams(parts), (std::vector<int>{20, 50}));
  EXPECT_EQ(st.mixed, 6u);
  EXPECT_EQ(st.mixed_by_echo, 3u);
  EXPECT_EQ(parts.size(), whole.size());
}

TEST(EchoMixed, EchoCountsAreWholeOrEmpty) {
  // A line without echoes drops the sweep's column; wrong lengths are typed errors.
  SweepData s = edgeSweep(true);
  ASSERT_EQ(s.echo_counts.size(), 300u);
  LaserLineData line;
  line.stamp_us = 2'000'000;
  line.beam_time_s = s.beam_time_s;
  line.angle_min_rad = s.angle_min_rad;
  line.angle_step_rad = s.angle_step_rad;
  line.ranges_m.assign(100, 2.0f);
  line.joint_rad.assign(100, 0.0f);
  s.append(line);
  EXPECT_TRUE(s.echo_counts.empty());
  line.stamp_us += 25'000;
  line.echo_counts.assign(100, 1);
  s.append(line);
  EXPECT_TRUE(s.echo_counts.empty()) << "echoes come back only with a new sweep";
  line.echo_counts.assign(99, 1);
  EXPECT_THROW(s.append(line), InvalidInput);
  SweepData bad = edgeSweep(true);
  bad.echo_counts.pop_back();
  EXPECT_THROW(bad.validate(), InvalidInput);
}
