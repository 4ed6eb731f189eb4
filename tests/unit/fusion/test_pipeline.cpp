// The steps around Fuser::fuse (rc/fusion/pipeline.hpp): range smoothing (closed forms of the
// symmetric-pair mean), partial footprints (a dim beam at a depth edge), and chunked fusion
// against the whole-sweep fusion it must reproduce on a static scene (the reference), and the
// standing robot's rule (one chunk while the odometry stands still; a moving robot chunked as before).
#include "synth.hpp"

#include <gtest/gtest.h>
#include <rc/fusion/pipeline.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

SweepData grid(int lines, int beams, const std::function<float(int, int)>& range) {
  SweepData s;
  s.lines = lines;
  s.beams = beams;
  s.angle_step_rad = 0.01;
  for (int l = 0; l < lines; ++l) s.line_stamps_us.push_back(1'000'000 + l * 25'000);
  for (int l = 0; l < lines; ++l)
    for (int b = 0; b < beams; ++b) s.ranges_m.push_back(range(l, b));
  s.intensities.assign(s.ranges_m.size(), 1000.0f);
  s.joint_rad.assign(s.ranges_m.size(), 0.0f);
  return s;
}

}  // namespace

TEST(Pipeline, SmoothingKeepsLinearRangesAndDepthEdges) {
  // Linear in line and beam on each side of a 1 m step at beam 10: every symmetric pair's mean is
  // the centre's range, and no pair crosses the step (a jump of 1 m): nothing moves (beyond the
  // float rounding of the sums, 1e-6 m).
  const SweepData s0 = grid(9, 21, [](int l, int b) { return float(2.0 + 0.001 * b + 0.002 * l + (b >= 10 ? 1.0 : 0.0)); });
  SweepData s = s0;
  smoothRanges(s, SmoothConfig{});
  for (size_t i = 0; i < s.ranges_m.size(); ++i) EXPECT_NEAR(s.ranges_m[i], s0.ranges_m[i], 1e-6) << i;
}

TEST(Pipeline, SmoothingSpreadsASpikeOverItsWindow) {
  // A constant 2 m with one range 2 cm long (under the 3 cm + 1% jump): with half widths 4 beams
  // and 1 line the window holds 13 symmetric pairs, 27 ranges. The spike becomes 2 + 0.02 / 27,
  // and so does every point whose window's pairs include it; the others keep 2 m.
  const int L = 9, B = 21, l0 = 4, b0 = 10;
  SweepData s = grid(L, B, [&](int l, int b) { return l == l0 && b == b0 ? 2.02f : 2.0f; });
  SmoothConfig cfg;
  ASSERT_EQ(cfg.half_beams, 4);
  ASSERT_EQ(cfg.half_lines, 1);
  smoothRanges(s, cfg);
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const bool in_window = std::abs(l - l0) <= 1 && std::abs(b - b0) <= 4 && !(l == l0 && b == b0);
      // A neighbour's pair (spike, mirror) needs the mirror inside the grid: all are here.
      const double want = (l == l0 && b == b0) || in_window ? 2.0 + (2.02f - 2.0f) / 27.0 : 2.0;
      EXPECT_NEAR(s.ranges_m[size_t(l) * B + b], want, 2e-7) << l << " " << b;
    }
  // Disabled: untouched.
  SweepData t = grid(L, B, [&](int l, int b) { return l == l0 && b == b0 ? 2.02f : 2.0f; });
  cfg.enabled = false;
  smoothRanges(t, cfg);
  EXPECT_EQ(t.ranges_m[size_t(l0) * B + b0], 2.02f);
}

// The per-beam definition of the smoothing, one beam at a time (the reference the line-wise,
// vectorised smoothRanges must reproduce bit for bit).
void smoothOneBeamAtATime(SweepData& s, const SmoothConfig& cfg) {
  const int L = s.lines, B = s.beams;
  const std::vector<float> r0 = s.ranges_m;
  auto ok = [](float r) { return std::isfinite(r) && r > 0; };
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const float r = r0[size_t(l) * B + b];
      if (!ok(r)) continue;
      const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
      double sum = r;
      int n = 1;
      for (int dl = 0; dl <= cfg.half_lines; ++dl)
        for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
          if (dl == 0 && db <= 0) continue;
          const int la = l + dl, ba = b + db, lb = l - dl, bb = b - db;
          if (la >= L || lb < 0 || ba < 0 || ba >= B || bb < 0 || bb >= B) continue;
          const float ra = r0[size_t(la) * B + ba], rb = r0[size_t(lb) * B + bb];
          if (!ok(ra) || !ok(rb) || std::fabs(ra - r) > jump || std::fabs(rb - r) > jump) continue;
          sum += double(ra) + rb;
          n += 2;
        }
      s.ranges_m[size_t(l) * B + b] = float(sum / n);
    }
}

TEST(Pipeline, SmoothingIsBitForBitThePerBeamDefinition) {
  // Noisy ranges over depth steps, with no-returns (0, negative, NaN, +-inf) and tiny positive
  // ranges scattered in, on grids narrower and wider than the window.
  uint32_t state = 12345;
  auto rnd = [&]() {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24);
  };
  const float specials[] = {0.0f, -1.0f, NAN, INFINITY, -INFINITY, 1e-30f, 0.02f};
  for (const auto& [lines, beams, hb, hl] : std::vector<std::array<int, 4>>{{7, 3, 4, 1}, {9, 40, 4, 1}, {12, 61, 2, 2},
                                                                            {5, 33, 0, 3}, {6, 17, 9, 0}}) {
    SweepData s = grid(lines, beams, [&](int l, int b) {
      const float u = rnd();
      if (u < 0.06f) return specials[int(rnd() * 7) % 7];
      return (b < beams / 2 ? 2.0f : 3.5f) + 0.01f * float(l) + 0.02f * (rnd() - 0.5f);
    });
    SmoothConfig cfg;
    cfg.half_beams = hb;
    cfg.half_lines = hl;
    SweepData ref = s;
    smoothOneBeamAtATime(ref, cfg);
    smoothRanges(s, cfg);
    ASSERT_EQ(s.ranges_m.size(), ref.ranges_m.size());
    for (size_t k = 0; k < s.ranges_m.size(); ++k) {
      uint32_t a, b;
      std::memcpy(&a, &s.ranges_m[k], 4);
      std::memcpy(&b, &ref.ranges_m[k], 4);
      EXPECT_EQ(a, b) << "grid " << lines << " x " << beams << " window " << hb << "/" << hl << " at " << k << ": "
                      << s.ranges_m[k] << " vs " << ref.ranges_m[k];
    }
  }
}

// The per-point definition of the partial-footprint rule (the median by nth_element), the
// reference flagPartialFootprints must reproduce: the flagged points, as a list of grid indices.
std::vector<int> footprintsOneAtATime(const FusedCloud& c, const SweepData& s, const FootprintConfig& cfg) {
  const int L = s.lines, B = s.beams;
  auto ok = [](float r) { return std::isfinite(r) && r > 0; };
  std::vector<int> flagged;
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i], l = g / B, b = g % B;
    const float r = s.ranges_m[size_t(g)], in = s.intensities[size_t(g)];
    if (!ok(r)) continue;
    const float jump = float(cfg.max_jump_m + cfg.max_jump_rel * r);
    bool edge = false;
    const int n4[4][2] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
    for (const auto& d : n4) {
      const int ll = l + d[0], bb = b + d[1];
      if (ll < 0 || ll >= L || bb < 0 || bb >= B) continue;
      const float rn = s.ranges_m[size_t(ll) * B + bb];
      if (!ok(rn) || std::fabs(rn - r) > jump) edge = true;
    }
    if (!edge) continue;
    std::vector<float> ref;
    for (int dl = -cfg.half_lines; dl <= cfg.half_lines; ++dl)
      for (int db = -cfg.half_beams; db <= cfg.half_beams; ++db) {
        const int ll = l + dl, bb = b + db;
        if ((dl == 0 && db == 0) || ll < 0 || ll >= L || bb < 0 || bb >= B) continue;
        const float rn = s.ranges_m[size_t(ll) * B + bb];
        if (ok(rn) && std::fabs(rn - r) <= jump) ref.push_back(s.intensities[size_t(ll) * B + bb]);
      }
    if (ref.size() < 3) continue;
    std::nth_element(ref.begin(), ref.begin() + long(ref.size() / 2), ref.end());
    if (in < float(cfg.ratio) * ref[ref.size() / 2]) flagged.push_back(g);
  }
  return flagged;
}

TEST(Pipeline, PartialFootprintsAreThePerPointDefinition) {
  // Random depth steps and no-returns, intensities spread around 1000 so that many edge beams
  // lie near the ratio, and ties (repeated intensities) for the median; a point per return.
  uint32_t state = 777;
  auto rnd = [&]() {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24);
  };
  for (const auto& [L, B] : std::vector<std::array<int, 2>>{{1, 9}, {2, 2}, {9, 57}, {24, 101}}) {
    SweepData s = grid(L, B, [&](int, int) {
      const float u = rnd();
      return u < 0.08f ? 0.0f : u < 0.5f ? 2.0f + 0.01f * rnd() : 3.0f + 0.01f * rnd();
    });
    for (auto& x : s.intensities) x = rnd() < 0.3f ? 1000.0f : 850.0f + 300.0f * rnd();
    FusedCloud c;
    for (int g = 0; g < L * B; ++g) {
      if (!(s.ranges_m[size_t(g)] > 0)) continue;
      const size_t i = c.size();
      c.resize(i + 1);
      c.grid_index[i] = g;
      c.flags[i] = FlagRgb | FlagTemperature;
      c.temperature_c[i] = 30.0f;
    }
    for (double ratio : {0.93, 0.99, 1.2}) {
      FootprintConfig cfg;
      cfg.ratio = ratio;
      const std::vector<int> want = footprintsOneAtATime(c, s, cfg);
      FusedCloud got = c;
      EXPECT_EQ(flagPartialFootprints(got, s, cfg), want.size());
      std::vector<int> flagged;
      for (size_t i = 0; i < got.size(); ++i)
        if (got.flags[i] & FlagMixedEdge) flagged.push_back(got.grid_index[i]);
      EXPECT_EQ(flagged, want) << L << " x " << B << " ratio " << ratio;
      if (L * B > 1000) EXPECT_GT(want.size(), 10u);  // the rule is exercised
    }
  }
}

TEST(Pipeline, PartialFootprintIsTheDimBeamAtTheEdge) {
  // 2 m up to beam 10, no return beyond: beam 10 of every line is next to the edge. On line 2 it
  // returned 800 where its same-surface neighbours returned 1000 (< 0.93 * 1000): a partial
  // footprint, flagged and stripped of colour and temperature. The others at the edge are full.
  const int L = 5, B = 21;
  SweepData s = grid(L, B, [](int, int b) { return b <= 10 ? 2.0f : 0.0f; });
  s.intensities[size_t(2) * B + 10] = 800.0f;
  FusedCloud c;
  for (int l = 0; l < L; ++l)
    for (int b = 0; b <= 10; ++b) {
      const size_t i = c.size();
      c.resize(i + 1);
      c.grid_index[i] = l * B + b;
      c.flags[i] = FlagRgb | FlagTemperature | FlagHot;
      c.temperature_c[i] = 35.0f;
      c.thermal_frame_ids[i] = 7;
      for (int k = 0; k < 3; ++k) c.rgb[3 * i + k] = 200;
    }
  EXPECT_EQ(flagPartialFootprints(c, s, FootprintConfig{}), 1u);
  for (size_t i = 0; i < c.size(); ++i) {
    const bool dim = c.grid_index[i] == 2 * B + 10;
    EXPECT_EQ(bool(c.flags[i] & FlagMixedEdge), dim) << c.grid_index[i];
    if (dim) {
      EXPECT_EQ(c.flags[i], FlagMixedEdge);
      EXPECT_TRUE(std::isnan(c.temperature_c[i]));
      EXPECT_EQ(c.thermal_frame_ids[i], -1);
      EXPECT_EQ(c.rgb[3 * i], 0);
    } else {
      EXPECT_EQ(c.flags[i], FlagRgb | FlagTemperature | FlagHot);
    }
  }
  // 0.8 is not below a ratio of 0.75: nothing.
  FootprintConfig lax;
  lax.ratio = 0.75;
  FusedCloud c2 = c;
  for (auto& f : c2.flags) f = FlagTemperature;
  EXPECT_EQ(flagPartialFootprints(c2, s, lax), 0u);
}

TEST(Pipeline, ChunkedFusionReproducesTheWholeSweepOnAStaticScene) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  synth::SweepSpec sp;
  sp.lines = 60;  // 1.5 s: three chunks of 0.5 s
  auto still = [](int64_t) { return Isometry3d::Identity(); };
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs() - 600'000, s.endUs() + 600'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  std::vector<ThermalImage> ims;
  for (int k = 0; k < 4; ++k) {
    const Isometry3d T = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0.2 * k - 0.3, 0.5));
    ims.push_back(synth::thermalImage(sc, m, T, s.startUs() + k * 450'000, k));
    ims.back().T_robot_camera = T;
  }
  std::vector<const ThermalImage*> tp;
  for (const auto& im : ims) tp.push_back(&im);
  Fuser fuser(rig);
  // chunk_s = 0: exactly Fuser::fuse followed by binarise (the reference implementation).
  ChunkConfig whole;
  whole.chunk_s = 0;
  const FusedCloud a = fuseChunked(fuser, s, pb, {}, tp, whole, 25.0f);
  FusedCloud ref = fuser.fuse(s, pb, {}, tp);
  binarise(ref, 25.0f);
  ASSERT_EQ(a.size(), ref.size());
  EXPECT_EQ(a.xyz_world, ref.xyz_world);
  EXPECT_EQ(a.flags, ref.flags);
  EXPECT_EQ(a.hot_threshold_c, 25.0f);
  // Chunks of 0.5 s: the same points from the same beams, the same flags, and the same
  // temperatures (each point sees the images of its chunk; here every image within 0.25 s of a
  // chunk covers the wall the same way, and the temperature field is exact).
  // (The standing robot's rule would fuse this sweep as one chunk: off here, tested below.)
  FusionStats st;
  ChunkConfig chunked;
  chunked.still_translation_m = 0;
  const FusedCloud b = fuseChunked(fuser, s, pb, {}, tp, chunked, 25.0f, {}, &st);
  ASSERT_EQ(b.size(), ref.size());
  EXPECT_EQ(b.grid_index, ref.grid_index);
  EXPECT_EQ(b.xyz_world, ref.xyz_world);
  size_t hot = 0, with_t = 0;
  for (size_t i = 0; i < b.size(); ++i) {
    hot += (b.flags[i] & FlagHot) != 0;
    with_t += (b.flags[i] & FlagTemperature) != 0;
    if ((b.flags[i] & FlagTemperature) && (ref.flags[i] & FlagTemperature)) {
      // Bilinear sampling of a field linear on the wall, seen from different frames: equal to
      // the field within the bilinear error of a projected plane (1e-3 degC at 3 m).
      EXPECT_NEAR(b.temperature_c[i], ref.temperature_c[i], 2e-2) << i;
    }
  }
  EXPECT_GT(with_t, b.size() / 4);
  EXPECT_EQ(st.points, b.size());
  EXPECT_EQ(st.with_temperature, with_t);
  EXPECT_EQ(st.beams, size_t(s.lines) * s.beams);
  EXPECT_GT(hot, 0u);
  EXPECT_EQ(b.start_us, s.startUs());
  EXPECT_EQ(b.end_us, s.endUs());
}

// The thermal fallback: one frame 1 s before the sweep's last chunk sees the whole wall. Without
// the fallback (margin 0.25 s) the later chunks' points get no temperature from it; with a fallback
// margin of 1.5 s they get exactly what the whole-sweep fusion (every frame for every point) gives them,
// and the chunks that had a frame of their own keep theirs.
TEST(Pipeline, ThermalFallbackTakesFartherFramesOnlyWhereNoneWasNear) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  synth::SweepSpec sp;
  sp.lines = 60;  // 1.5 s: chunks [0, 0.5), [0.5, 1.0), [1.0, 1.5) s
  auto still = [](int64_t) { return Isometry3d::Identity(); };
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs() - 600'000, s.endUs() + 600'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  const Isometry3d T = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  // At 0.1 s: within 0.25 s of the first chunk only (the second starts 0.4 s later, the third 0.9 s).
  std::vector<ThermalImage> ims{synth::thermalImage(sc, m, T, s.startUs() + 100'000, 0)};
  ims[0].T_robot_camera = T;
  const std::vector<const ThermalImage*> tp{&ims[0]};
  Fuser fuser(rig);
  ChunkConfig whole;
  whole.chunk_s = 0;
  const FusedCloud ref = fuseChunked(fuser, s, pb, {}, tp, whole, 25.0f);
  // (The robot stands still: the still rule would make the sweep one chunk; it is off here.)
  ChunkConfig near;
  near.thermal_fallback_margin_s = 0;
  near.still_translation_m = 0;
  const FusedCloud a = fuseChunked(fuser, s, pb, {}, tp, near, 25.0f);
  ChunkConfig fallback;
  fallback.thermal_fallback_margin_s = 1.5;
  fallback.still_translation_m = 0;
  const FusedCloud b = fuseChunked(fuser, s, pb, {}, tp, fallback, 25.0f);
  ASSERT_EQ(a.size(), ref.size());
  ASSERT_EQ(b.size(), ref.size());
  const int64_t chunk2_us = s.startUs() + 500'000;
  size_t late_ref = 0, late_a = 0, late_b = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const bool late = s.line_stamps_us[size_t(ref.grid_index[i] / s.beams)] >= chunk2_us;
    const bool r = ref.flags[i] & FlagTemperature, ta = a.flags[i] & FlagTemperature, tb = b.flags[i] & FlagTemperature;
    EXPECT_EQ(tb, r) << i;
    if (r && tb) EXPECT_NEAR(b.temperature_c[i], ref.temperature_c[i], 2e-2) << i;
    if (!late && ta) EXPECT_EQ(b.temperature_c[i], a.temperature_c[i]) << i;  // kept as it was
    late_ref += late && r;
    late_a += late && ta;
    late_b += late && tb;
  }
  EXPECT_GT(late_ref, ref.size() / 4);
  EXPECT_EQ(late_a, 0u);
  EXPECT_EQ(late_b, late_ref);
  fallback.thermal_fallback_margin_s = -1;
  EXPECT_THROW(fuseChunked(fuser, s, pb, {}, tp, fallback, 25.0f), InvalidInput);
}

// Fuser::fuseAppend (the Fuser's chunks written straight into the joined cloud) against the same
// chunks fused on their own and copied (the FuseFunction overload of fuseChunked, which copies
// each chunk's own lines): byte for byte, on a moving robot (every chunk sees other images), with
// returns missing (the points before a chunk's first line differ from its lines' count). Then
// fuseAppend alone: onto fewer points than the sweep has before first_line (the points moved down),
// and lines outside the sweep refused with `out` untouched.
TEST(Pipeline, FuseAppendIsTheChunkCopiedOut) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  synth::SweepSpec sp;
  sp.lines = 70;
  auto moving = [](int64_t t) { return rc::geometry::fromXyzRpy(0.2e-6 * double(t - 1'000'000), 0, 0, 0, 0, 0.05e-6 * double(t - 1'000'000)); };
  SweepData s = synth::makeSweep(sc, rig, moving, sp);
  for (size_t k = 0; k < s.ranges_m.size(); k += 7) s.ranges_m[k] = 0;  // no return
  const PoseBuffer pb = synth::poseBuffer(moving, s.startUs() - 600'000, s.endUs() + 600'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  std::vector<ThermalImage> ims;
  for (int k = 0; k < 7; ++k) {
    const Isometry3d T = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0.15 * k - 0.45, 0.5));
    ims.push_back(synth::thermalImage(sc, m, T, s.startUs() + k * 280'000, k));
    ims.back().T_robot_camera = T;
  }
  std::vector<const ThermalImage*> tp;
  for (const auto& im : ims) tp.push_back(&im);
  Fuser direct(rig), copied(rig);
  FusionConfig fc = copied.config();
  fc.hot_threshold_c = 1e30f;  // as the Fuser overload runs its chunks, with its image margin
  fc.image_time_margin_s = std::max(fc.image_time_margin_s, ChunkConfig{}.thermal_fallback_margin_s);
  copied.setConfig(fc);
  const FuseFunction copy = [&](const SweepData& sub, const std::vector<const RgbImage*>& r,
                                const std::vector<const ThermalImage*>& t, FusedCloud& part, FusionStats& st) {
    copied.fuse(sub, pb, r, t, part);
    st = copied.lastStats();
  };
  ChunkConfig cc;
  cc.chunk_s = 0.3;
  const FusedCloud a = fuseChunked(direct, s, pb, {}, tp, cc, 25.0f);
  const FusedCloud b = fuseChunked(copy, s, pb, {}, tp, cc, 25.0f);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), size_t(s.lines) * s.beams / 2);
  EXPECT_EQ(a.xyz_world, b.xyz_world);
  EXPECT_EQ(a.xyz_sensor, b.xyz_sensor);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_EQ(std::memcmp(a.temperature_c.data(), b.temperature_c.data(), 4 * a.size()), 0);
  EXPECT_EQ(std::memcmp(a.glancing_rad.data(), b.glancing_rad.data(), 4 * a.size()), 0);
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.stamps_us, b.stamps_us);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.thermal_frame_ids, b.thermal_frame_ids);
  EXPECT_EQ(a.grid_index, b.grid_index);
  EXPECT_EQ(a.T_world_robot_start.matrix(), b.T_world_robot_start.matrix());
  EXPECT_EQ(a.T_world_robot_end.matrix(), b.T_world_robot_end.matrix());
  EXPECT_EQ(a.lines, s.lines);
  size_t with_t = 0;
  for (uint8_t f : a.flags) with_t += (f & FlagTemperature) != 0;
  EXPECT_GT(with_t, a.size() / 4);

  // Lines [20, 45) onto an empty cloud: the whole sweep's fusion, its points of those lines.
  FusedCloud whole;
  copied.fuse(s, pb, {}, tp, whole);
  FusedCloud part;
  const size_t n = direct.fuseAppend(s, pb, {}, tp, 20, 45, 1000, part);
  std::vector<size_t> want;
  for (size_t i = 0; i < whole.size(); ++i)
    if (whole.grid_index[i] >= 20 * s.beams && whole.grid_index[i] < 45 * s.beams) want.push_back(i);
  ASSERT_EQ(n, want.size());
  ASSERT_EQ(part.size(), want.size());
  for (size_t k = 0; k < n; ++k) {
    const size_t i = want[k];
    ASSERT_EQ(part.grid_index[k], whole.grid_index[i] + 1000) << k;
    EXPECT_EQ(part.flags[k], whole.flags[i] & ~FlagHot) << k;
    EXPECT_EQ(part.xyz_world[3 * k + 2], whole.xyz_world[3 * i + 2]) << k;
    EXPECT_EQ(part.thermal_frame_ids[k], whole.thermal_frame_ids[i]) << k;
  }
  FusedCloud untouched = part;
  EXPECT_THROW(direct.fuseAppend(s, pb, {}, tp, 10, s.lines + 1, 0, part), InvalidInput);
  EXPECT_EQ(part.grid_index, untouched.grid_index);
  EXPECT_EQ(part.flags, untouched.flags);
}

namespace {

// NaN-aware equality of two columns.
bool sameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

size_t withTemperature(const FusedCloud& c) {
  size_t n = 0;
  for (auto f : c.flags) n += (f & FlagTemperature) != 0;
  return n;
}

}  // namespace

// The thermal fallback onto each chunk's geometry (Fuser::fuseThermalFallback, the Fuser
// overload of fuseChunked) against the fallback as a second full fusion of the chunk with the
// farther frames (the FuseFunction overload, a Fuser without the geometry reuse): byte for byte,
// on a moving robot with returns missing, a floor (occlusion and glancing views) and an RGB frame
// in the first pass, where the middle chunks have no thermal frame within 0.25 s. Then the call
// alone: its count, and typed errors where there is no fuseAppend's geometry to reuse.
TEST(Pipeline, ThermalFallbackOntoTheChunkGeometryIsTheSecondFullFusion) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  sc.addPlane(Vector3d(0, 0, -0.2), Vector3d::UnitZ(), 18);
  synth::SweepSpec sp;
  sp.lines = 80;  // 2 s: chunks of 0.3 s
  auto moving = [](int64_t t) { return rc::geometry::fromXyzRpy(0.2e-6 * double(t - 1'000'000), 0, 0, 0, 0, 0.05e-6 * double(t - 1'000'000)); };
  SweepData s = synth::makeSweep(sc, rig, moving, sp);
  for (size_t k = 0; k < s.ranges_m.size(); k += 7) s.ranges_m[k] = 0;  // no return
  const PoseBuffer pb = synth::poseBuffer(moving, s.startUs() - 3'000'000, s.endUs() + 3'000'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  // Thermal frames at 0.02 s and 1.9 s (near the first and last chunks only), one at 1.0 s looking away.
  std::vector<ThermalImage> ims;
  const int64_t at_us[3] = {20'000, 1'900'000, 1'000'000};
  for (int k = 0; k < 3; ++k) {
    const Isometry3d T = k < 2 ? synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0.2 * k - 0.1, 0.3))
                               : synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(-3, 0, 0.5));
    ims.push_back(synth::thermalImage(sc, m, moving(s.startUs() + at_us[k]) * T, s.startUs() + at_us[k], 10 + k));
    ims.back().T_robot_camera = T;
  }
  std::vector<const ThermalImage*> tp;
  for (const auto& im : ims) tp.push_back(&im);
  const rc::geometry::CameraModel rm = rc::geometry::CameraModel::fromFov(320, 240, 1.0, 0.8);
  RgbImage rgb;
  rgb.stamp_us = s.startUs() + 1'000'000;
  rgb.frame_id = 1;
  rgb.model = rm;
  rgb.T_robot_camera = synth::lookAt(Vector3d(0, 0, 0.5), Vector3d(3, 0, 0.3));
  rgb.bgr.assign(size_t(rm.width) * rm.height * 3, 128);
  const std::vector<const RgbImage*> rp{&rgb};
  Fuser reuse(rig), refuse(rig);
  FusionConfig fc = refuse.config();
  fc.hot_threshold_c = 1e30f;  // as the Fuser overload runs its chunks, with its image margin
  fc.image_time_margin_s = std::max(fc.image_time_margin_s, ChunkConfig{}.thermal_fallback_margin_s);
  refuse.setConfig(fc);
  const FuseFunction full = [&](const SweepData& sub, const std::vector<const RgbImage*>& r,
                                const std::vector<const ThermalImage*>& t, FusedCloud& part, FusionStats& st) {
    refuse.fuse(sub, pb, r, t, part);
    st = refuse.lastStats();
  };
  ChunkConfig cc;
  cc.chunk_s = 0.3;
  cc.still_translation_m = 0;
  FusionStats sa, sb;
  const FusedCloud a = fuseChunked(reuse, s, pb, rp, tp, cc, 25.0f, {}, &sa);
  const FusedCloud b = fuseChunked(full, s, pb, rp, tp, cc, 25.0f, {}, &sb);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.xyz_world, b.xyz_world);
  EXPECT_EQ(a.xyz_sensor, b.xyz_sensor);
  EXPECT_EQ(a.rgb, b.rgb);
  EXPECT_TRUE(sameFloats(a.temperature_c, b.temperature_c));
  EXPECT_TRUE(sameFloats(a.glancing_rad, b.glancing_rad));
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.stamps_us, b.stamps_us);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.thermal_frame_ids, b.thermal_frame_ids);
  EXPECT_EQ(a.grid_index, b.grid_index);
  EXPECT_EQ(a.hot_threshold_c, b.hot_threshold_c);
  EXPECT_EQ(sa.with_temperature, sb.with_temperature);
  EXPECT_EQ(sa.occluded, sb.occluded);
  EXPECT_EQ(sa.projections, sb.projections);
  EXPECT_EQ(sa.thermal_images, sb.thermal_images);
  // The fallback did something: the middle chunks' points (lines from 0.6 s to 1.5 s) have a
  // temperature with it and none without it, from the frames at 0.02 s and 1.9 s.
  ChunkConfig near = cc;
  near.thermal_fallback_margin_s = 0;
  const FusedCloud c = fuseChunked(reuse, s, pb, rp, tp, near, 25.0f);
  ASSERT_EQ(c.size(), a.size());
  size_t middle_a = 0, middle_c = 0, occluded = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const int64_t t = s.line_stamps_us[size_t(a.grid_index[i] / s.beams)] - s.startUs();
    const bool middle = t >= 600'000 && t < 1'500'000;
    const bool ta = a.flags[i] & FlagTemperature;
    middle_a += middle && ta;
    middle_c += middle && (c.flags[i] & FlagTemperature);
    if (ta && !(c.flags[i] & FlagTemperature)) EXPECT_TRUE(a.thermal_frame_ids[i] == 10 || a.thermal_frame_ids[i] == 11) << i;
    if (c.flags[i] & FlagTemperature) EXPECT_EQ(a.temperature_c[i], c.temperature_c[i]) << i;  // kept as it was
    occluded += (a.flags[i] & FlagOccluded) != 0;
  }
  EXPECT_EQ(middle_c, 0u);
  EXPECT_GT(middle_a, a.size() / 10);
  EXPECT_GT(occluded, 0u);

  // The call alone, after fuseAppend of lines [30, 45) (context 5 lines each side) with no thermal
  // frame: the points given a temperature are counted, the others untouched.
  SweepData sub = s;
  const int j0 = 25, j1 = 50;
  sub.lines = j1 - j0;
  sub.line_stamps_us.assign(s.line_stamps_us.begin() + j0, s.line_stamps_us.begin() + j1);
  auto cut = [&](const std::vector<float>& v) { return std::vector<float>(v.begin() + long(j0) * s.beams, v.begin() + long(j1) * s.beams); };
  sub.ranges_m = cut(s.ranges_m);
  sub.intensities = cut(s.intensities);
  sub.joint_rad = cut(s.joint_rad);
  Fuser f(rig, fc);
  FusedCloud out;
  const size_t kept = f.fuseAppend(sub, pb, rp, {}, 30 - j0, 45 - j0, j0 * s.beams, out);
  ASSERT_GT(kept, 0u);
  const FusedCloud before = out;
  const size_t filled = f.fuseThermalFallback(pb, tp, out);
  size_t changed = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    changed += out.flags[i] != before.flags[i];
    if (!(out.flags[i] & FlagTemperature)) EXPECT_EQ(out.flags[i], before.flags[i]) << i;
  }
  EXPECT_GT(filled, kept / 4);
  EXPECT_EQ(changed, filled);
  EXPECT_EQ(f.lastStats().seconds_geometry, 0.0);
  // No geometry to reuse: after fuse(), or onto a cloud the fuseAppend did not leave.
  out.resize(out.size() - 1);
  EXPECT_THROW(f.fuseThermalFallback(pb, tp, out), InvalidInput);
  FusedCloud whole;
  f.fuse(sub, pb, rp, tp, whole);
  EXPECT_THROW(f.fuseThermalFallback(pb, tp, whole), InvalidInput);
  const std::vector<const ThermalImage*> bad{nullptr};
  out = before;
  f.fuseAppend(sub, pb, rp, {}, 30 - j0, 45 - j0, j0 * s.beams, out);
  EXPECT_THROW(f.fuseThermalFallback(pb, bad, out), InvalidInput);
  f.setConfig(f.config());  // a new config: the geometry is no longer the fuser's to reuse
  EXPECT_THROW(f.fuseThermalFallback(pb, tp, out), InvalidInput);
}

// A stop-and-scan with one thermal frame exposed at the sweep's start (a panning camera looks at
// the wall only then): 0.5 s chunks give that frame to the first chunk's points only; standing
// still, the sweep is one chunk and the result is the whole-sweep fusion, bit for bit.
TEST(Pipeline, AStandingRobotIsFusedAsOneChunk) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  synth::SweepSpec sp;
  sp.lines = 60;  // 1.5 s
  auto still = [](int64_t) { return Isometry3d::Identity(); };
  const SweepData s = synth::makeSweep(sc, rig, still, sp);
  const PoseBuffer pb = synth::poseBuffer(still, s.startUs() - 600'000, s.endUs() + 600'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  const Isometry3d T = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  ThermalImage im = synth::thermalImage(sc, m, T, s.startUs(), 0);
  im.T_robot_camera = T;
  const std::vector<const ThermalImage*> tp{&im};
  Fuser fuser(rig);
  ChunkConfig whole;
  whole.chunk_s = 0;
  const FusedCloud ref = fuseChunked(fuser, s, pb, {}, tp, whole, 25.0f);
  const FusedCloud a = fuseChunked(fuser, s, pb, {}, tp, ChunkConfig{}, 25.0f);
  ASSERT_EQ(a.size(), ref.size());
  EXPECT_EQ(a.grid_index, ref.grid_index);
  EXPECT_EQ(a.flags, ref.flags);
  EXPECT_TRUE(sameFloats(a.temperature_c, ref.temperature_c));
  EXPECT_TRUE(sameFloats(a.xyz_world, ref.xyz_world));
  ChunkConfig off;  // (and no thermal fallback: these compare the chunks alone)
  off.still_translation_m = 0;
  off.thermal_fallback_margin_s = 0;
  const FusedCloud b = fuseChunked(fuser, s, pb, {}, tp, off, 25.0f);
  ASSERT_EQ(b.size(), ref.size());
  // The frame reaches the first chunk (0.5 s of 1.5 s, plus its context and margin) only.
  EXPECT_GT(withTemperature(ref), ref.size() / 2);
  EXPECT_LT(withTemperature(b), withTemperature(ref) / 2);
  // Beyond the bounds (a robot creeping 1 cm/s: 5 mm in 0.5 s) the chunks are the plain ones.
  auto creep = [&](int64_t t) {
    return Isometry3d(Eigen::Translation3d(0, 0.01 * (t - s.startUs()) * 1e-6, 0));
  };
  const SweepData sc2 = synth::makeSweep(sc, rig, creep, sp);
  const PoseBuffer pb2 = synth::poseBuffer(creep, s.startUs() - 600'000, s.endUs() + 600'000);
  ChunkConfig tight;
  tight.still_translation_m = 0.004;
  tight.thermal_fallback_margin_s = 0;
  const FusedCloud c1 = fuseChunked(fuser, sc2, pb2, {}, tp, tight, 25.0f), c2 = fuseChunked(fuser, sc2, pb2, {}, tp, off, 25.0f);
  EXPECT_EQ(c1.flags, c2.flags);
  EXPECT_TRUE(sameFloats(c1.temperature_c, c2.temperature_c));
  // ... and within them (10 mm) one chunk again.
  ChunkConfig loose;
  loose.still_translation_m = 0.02;
  loose.thermal_fallback_margin_s = 0;
  const FusedCloud c3 = fuseChunked(fuser, sc2, pb2, {}, tp, loose, 25.0f);
  EXPECT_GT(withTemperature(c3), 2 * withTemperature(c2));
  ChunkConfig bad;
  bad.still_rotation_rad = -1;
  EXPECT_THROW(fuseChunked(fuser, s, pb, {}, tp, bad, 25.0f), InvalidInput);
}

// A robot driving at 0.2 m/s moves 0.1 m within a chunk: the rule changes nothing.
TEST(Pipeline, AMovingRobotIsChunkedAsBefore) {
  const LaserRig rig = synth::noddingRig();
  synth::Scene sc;
  sc.addPlane(Vector3d(3, 0, 0), -Vector3d::UnitX(), 20);
  sc.surfaces[0].temperature = [](const Vector3d& p) { return 20.0 + 10.0 * p.y() + 5.0 * p.z(); };
  synth::SweepSpec sp;
  sp.lines = 60;
  const int64_t t_start = 1'000'000;
  auto drive = [&](int64_t t) { return Isometry3d(Eigen::Translation3d(0, 0.2 * (t - t_start) * 1e-6, 0)); };
  const SweepData s = synth::makeSweep(sc, rig, drive, sp);
  const PoseBuffer pb = synth::poseBuffer(drive, s.startUs() - 600'000, s.endUs() + 600'000);
  const rc::geometry::CameraModel m = rc::geometry::CameraModel::thermal();
  const Isometry3d T_robot_camera = synth::lookAt(Vector3d(0, 0, 0.6), Vector3d(3, 0, 0.5));
  std::vector<ThermalImage> ims;
  for (int k = 0; k < 4; ++k) {
    const int64_t stamp = s.startUs() + k * 450'000;
    ims.push_back(synth::thermalImage(sc, m, drive(stamp) * T_robot_camera, stamp, k));
    ims.back().T_robot_camera = T_robot_camera;
  }
  std::vector<const ThermalImage*> tp;
  for (const auto& im : ims) tp.push_back(&im);
  Fuser fuser(rig);
  ChunkConfig off;
  off.still_translation_m = 0;
  const FusedCloud a = fuseChunked(fuser, s, pb, {}, tp, ChunkConfig{}, 25.0f), b = fuseChunked(fuser, s, pb, {}, tp, off, 25.0f);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(withTemperature(a), 0u);
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_TRUE(sameFloats(a.temperature_c, b.temperature_c));
  EXPECT_TRUE(sameFloats(a.xyz_world, b.xyz_world));
}
