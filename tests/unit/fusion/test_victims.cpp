// Victims' body estimate (VictimBodyConfig): the laser points grown from the hot cluster above the
// fitted floor, completion towards a hidden end, merging of one body's clusters, the evidence
// cloud and the frame change. Synthetic sweeps whose truth is the box the points were drawn on.
#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>

#include <map>
#include <random>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

struct Builder {
  FusedCloud c;
  std::mt19937 rng{11};
  std::normal_distribution<double> noise{0.0, 0.004};  // laser noise, m
  Builder() {
    c.start_us = 5'000'000;
    c.end_us = 15'000'000;
    c.hot_threshold_c = 28.0f;
  }
  // t NaN: no temperature (glancing); hot if t >= 28.
  void add(const Vector3d& p, float t) {
    const size_t i = c.size();
    c.resize(i + 1);
    for (int a = 0; a < 3; ++a) c.xyz_world[3 * i + a] = float(p[a] + noise(rng));
    c.stamps_us[i] = c.start_us;
    if (std::isfinite(t)) {
      c.temperature_c[i] = t;
      c.flags[i] = FlagTemperature | (t >= 28.0f ? FlagHot : 0);
    } else {
      c.flags[i] = FlagGlancing;
    }
  }
  // Floor z = 0 over [x0, x1] x [y0, y1], skipping where skip() holds (under bodies, shadows);
  // each point's temperature t() (NaN: none), 19.5 degC unless given.
  template <class Skip, class T>
  void floor(double x0, double x1, double y0, double y1, Skip skip, T t) {
    for (double x = x0; x <= x1; x += 0.03)
      for (double y = y0; y <= y1; y += 0.03)
        if (!skip(x, y)) add({x, y, 0.0}, t());
  }
  template <class Skip>
  void floor(double x0, double x1, double y0, double y1, Skip skip) {
    floor(x0, x1, y0, y1, skip, [] { return 19.5f; });
  }
  // A box body lo..hi (top and the four sides) whose points with x < hot_x_max are hot (33 degC)
  // and the others without temperature; points with x >= hidden_x are not drawn at all.
  void body(const Vector3d& lo, const Vector3d& hi, double hot_x_max, double hidden_x = 1e9) {
    surface(lo, hi, 0.025, [&](const Vector3d& p) {
      if (p.x() < hidden_x) add(p, p.x() < hot_x_max ? 33.0f : NAN);
    });
  }
  // put(p) for the points of the box lo..hi's top and four sides, every s.
  template <class Put>
  void surface(const Vector3d& lo, const Vector3d& hi, double s, Put put) {
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += s)
      for (double y = lo.y(); y <= hi.y() + 1e-9; y += s) put({x, y, hi.z()});
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += s)
      for (double z = 0.04; z <= hi.z() + 1e-9; z += s) {
        put({x, lo.y(), z});
        put({x, hi.y(), z});
      }
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += s)
      for (double z = 0.04; z <= hi.z() + 1e-9; z += s) {
        put({lo.x(), y, z});
        put({hi.x(), y, z});
      }
  }
};

const Vector3d kLo(2.0, 1.0, 0.0), kHi(3.7, 1.5, 0.22);  // a lying person, 1.7 x 0.5 x 0.22 m

bool under(double x, double y, const Vector3d& lo, const Vector3d& hi) {
  return x >= lo.x() - 0.01 && x <= hi.x() + 0.01 && y >= lo.y() - 0.01 && y <= hi.y() + 0.01;
}

}  // namespace

TEST(Victims, BodyFromTheLaserPointsNotJustTheHotOnes) {
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  b.body(kLo, kHi, 2.6);  // only the near 0.6 m is hot (the glancing rule took the rest)
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  const Vector3d truth = 0.5 * (kLo + kHi);
  // The hot mean is biased towards the hot end by ~0.55 m; the body estimate is not.
  EXPECT_GT((v[0].centroid_world - truth).head<2>().norm(), 0.4);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_NEAR(v[0].centre_world.x(), truth.x(), 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), truth.y(), 0.03);
  EXPECT_NEAR(v[0].centre_world.z(), truth.z(), 0.02);  // floor + half the top
  EXPECT_NEAR(v[0].floor_z, 0.0, 0.01);
  EXPECT_NEAR(v[0].body_max.x() - v[0].body_min.x(), 1.7, 0.04);
  EXPECT_NEAR(v[0].body_max.y() - v[0].body_min.y(), 0.5, 0.04);
  EXPECT_EQ(v[0].completed_m, 0.0);
  // Disabled: the hot cluster's values.
  VictimConfig off;
  off.body.enabled = false;
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_FALSE(w[0].body_estimated);
  EXPECT_LT((w[0].centre_world - w[0].centroid_world).norm(), 1e-12);
  EXPECT_LT((w[0].centroid_world - v[0].centroid_world).norm(), 1e-9);
}

TEST(Victims, CompletedTowardsTheHiddenEndOnly) {
  // A person of stature 1.7 m (0.56 m wide with the arms: BodyModel::width_per_stature 0.33)
  // whose far 0.5 m (x >= 3.2) is hidden: neither it nor the floor beyond it was seen; the near
  // end is bounded by observed floor. With completion on, the body grows to the stature its width
  // implies (0.56 / 0.33 = 1.70 m) towards the hidden end.
  const Vector3d blo(2.0, 1.0, 0.0), bhi(3.7, 1.56, 0.22);
  Builder b;
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, blo, bhi) || (x >= 3.2 && x <= 4.5 && y > 0.7 && y < 1.8); });
  b.body(blo, bhi, 2.6, 3.2);
  VictimConfig on;
  on.body.model.complete = true;
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  const Vector3d truth = 0.5 * (blo + bhi);
  // The stature comes from the measured width (points 2.5 cm apart, 4 mm noise: ~1-2 cm off),
  // and 1 cm of width is 3 cm of stature: 8 cm.
  EXPECT_NEAR(v[0].completed_m, 0.5, 0.08);
  EXPECT_NEAR(v[0].centre_world.x(), truth.x(), 0.05);
  EXPECT_NEAR(v[0].centre_world.y(), truth.y(), 0.03);
  EXPECT_NEAR(v[0].length_m, 1.7, 0.08);
  // A child's width (0.36 m: stature 1.09 m) completes a 0.8 m seen part to ~1.09 m, not 1.7.
  {
    const Vector3d clo(2.0, 1.0, 0.0), chi(2.8, 1.36, 0.15);
    Builder c;
    c.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, clo, chi) || (x >= 2.8 && x <= 4.0 && y > 0.7 && y < 1.7); });
    c.body(clo, chi, 2.5);
    const auto k = detectVictims(c.c, on);
    ASSERT_EQ(k.size(), 1u);
    EXPECT_NEAR(k[0].completed_m, 0.36 / 0.33 - 0.8, 0.08);
  }
  // Without completion (the default) the centre sits 0.25 m short (the test can tell).
  VictimConfig nc;
  EXPECT_FALSE(nc.body.model.complete);
  const auto w = detectVictims(b.c, nc);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].completed_m, 0.0);
  EXPECT_NEAR(w[0].centre_world.x(), truth.x() - 0.25, 0.04);
  // Floor seen beyond both ends: a short body stays as seen.
  Builder s;
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.2, 1.5, 0.22);
  s.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  s.body(lo, hi, 2.6);
  const auto u = detectVictims(s.c, on);
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0].completed_m, 0.0);
  EXPECT_NEAR(u[0].centre_world.x(), 2.6, 0.03);
}

TEST(Victims, CompletedTowardsAHiddenSide) {
  // A 1.7 x 0.55 m body whose +y 0.1 m strip (and the floor beside it) was never seen (the far
  // arm behind the torso); the -y side is bounded by observed floor.
  Builder b;
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.7, 1.55, 0.22), seen_hi(3.7, 1.45, 0.22);
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi) || (y > 1.44 && y < 1.9 && x > 1.9 && x < 3.8); });
  b.body(lo, seen_hi, 2.6);
  VictimConfig on;
  on.body.model.complete = true;
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  // The stature is the seen length (1.7 m): 0.33 * 1.7 = 0.56 m wide, 0.11 m more than seen.
  EXPECT_NEAR(v[0].completed_m, 0.11, 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), 0.5 * (lo.y() + hi.y()), 0.02);
  EXPECT_NEAR(v[0].centre_world.x(), 0.5 * (lo.x() + hi.x()), 0.03);
  // Floor seen on both sides: no completion, the centre of what was seen.
  Builder s;
  s.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, seen_hi); });
  s.body(lo, seen_hi, 2.6);
  const auto w = detectVictims(s.c, on);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].completed_m, 0.0);
  EXPECT_NEAR(w[0].centre_world.y(), 0.5 * (lo.y() + seen_hi.y()), 0.02);
}

TEST(Victims, WallsAndColdObjectsAreNotBody) {
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi) || y > 1.58; });
  b.body(kLo, kHi, 2.6);
  // A wall 0.1 m beside the body (y = 1.6), 2.5 m high, no temperature (seen glancing).
  for (double x = 0; x <= 6; x += 0.03)
    for (double z = 0.0; z <= 2.5; z += 0.03) b.add({x, 1.6, z}, NAN);
  // A cold crate 0.05 m beyond the feet end (x 3.75..4.15), 0.2 m high, seen frontally (18 degC).
  for (double y = 1.0; y <= 1.5; y += 0.025)
    for (double z = 0.04; z <= 0.2; z += 0.025) b.add({3.75, y, z}, 18.0f);
  for (double x = 3.75; x <= 4.15; x += 0.025)
    for (double y = 1.0; y <= 1.5; y += 0.025) b.add({x, y, 0.2}, 18.0f);
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_LT(v[0].body_max.y(), 1.56);
  EXPECT_LT(v[0].body_max.x(), 3.73);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.04);
  EXPECT_NEAR(v[0].centre_world.y(), 1.25, 0.04);
}

TEST(Victims, ClustersOfOneBodyMerge) {
  // Torso hot (x < 2.6) and legs hot (x > 3.0), the part between without temperature: two hot
  // clusters, one body.
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  auto put = [&](const Vector3d& p) { b.add(p, p.x() < 2.6 ? 33.0f : (p.x() > 3.0 ? 31.0f : NAN)); };
  for (double x = kLo.x(); x <= kHi.x() + 1e-9; x += 0.025)
    for (double y = kLo.y(); y <= kHi.y() + 1e-9; y += 0.025) put({x, y, kHi.z()});
  VictimConfig off;
  off.body.enabled = false;
  EXPECT_EQ(detectVictims(b.c, off).size(), 2u);
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].points, detectVictims(b.c, off)[0].points + detectVictims(b.c, off)[1].points);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.04);
  EXPECT_NEAR(v[0].peak_c, 33.0, 0.1);
}

TEST(Victims, EvidenceAndFrameChange) {
  Builder b;
  b.floor(0, 12, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  b.body(kLo, kHi, 2.6);
  const auto full = detectVictims(b.c);
  const FusedCloud ev = victimEvidence(b.c);
  EXPECT_LT(ev.size(), b.c.size() * 2 / 3);  // the far half of the floor is dropped
  EXPECT_EQ(ev.start_us, b.c.start_us);
  EXPECT_EQ(ev.hot_threshold_c, b.c.hot_threshold_c);
  for (size_t i = 0; i < ev.size(); ++i) EXPECT_LT(ev.xyz_world[3 * i], 3.7 + 1.2 + 0.3 + 0.3);
  const auto from_ev = detectVictims(ev);
  ASSERT_EQ(full.size(), 1u);
  ASSERT_EQ(from_ev.size(), 1u);
  EXPECT_LT((full[0].centre_world - from_ev[0].centre_world).norm(), 1e-9);
  // A corrected frame: the victim moves with it.
  const Isometry3d T = rc::geometry::fromXyzRpy(0.4, -0.3, 0.05, 0, 0, 0.2);
  FusedCloud moved = ev;
  transformWorld(moved, T);
  EXPECT_LT((moved.T_world_robot_start.matrix() - (T * ev.T_world_robot_start).matrix()).norm(), 1e-12);
  const auto m = detectVictims(moved);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_LT((m[0].centre_world - T * full[0].centre_world).norm(), 0.03);
}

TEST(Victims, PostureFromTheBodysExtent) {
  // The generator's postures (docs/scenes.md, extents for stature 1.7 m; all scale with stature):
  // length, width, height of the body as seen from above.
  for (double k : {1.0 / 1.7, 1.0, 1.95 / 1.7}) {
    EXPECT_EQ(classifyPosture(1.71 * k, 0.56 * k, 0.22 * k), Posture::Lying) << k;   // on the back
    EXPECT_EQ(classifyPosture(1.80 * k, 0.56 * k, 0.22 * k), Posture::Lying) << k;   // prone, arms up
    EXPECT_EQ(classifyPosture(1.71 * k, 0.56 * k, 0.36 * k), Posture::Side) << k;
    EXPECT_EQ(classifyPosture(1.19 * k, 0.59 * k, 0.36 * k), Posture::Curled) << k;
    EXPECT_EQ(classifyPosture(0.95 * k, 0.56 * k, 0.87 * k), Posture::Sitting) << k;
  }
  EXPECT_EQ(classifyPosture(0, 0.5, 0.2), Posture::Unknown);
  EXPECT_EQ(classifyPosture(NAN, 0.5, 0.2), Posture::Unknown);
  EXPECT_STREQ(postureName(Posture::Curled), "curled");
  EXPECT_STREQ(postureName(Posture::Unknown), "unknown");
  // A detected lying body (1.7 x 0.5 x 0.22 m) says so, with its oriented extent.
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  b.body(kLo, kHi, 2.6);
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].posture, Posture::Lying);
  EXPECT_NEAR(v[0].length_m, 1.7, 0.04);
  EXPECT_NEAR(v[0].width_m, 0.5, 0.04);
  EXPECT_NEAR(v[0].height_m, 0.22, 0.02);
}

TEST(Victims, NothingStandsHigherThanASittingPerson) {
  // A warm slab 1.6 m high (a sun-warmed window pane, a warm wall patch) with floor around: its
  // hot points pass the cluster rules (<= 2 m high), but no posture's top is above 1.1 m
  // (BodyModel: sitting, 0.51 x 1.95 m + 0.1 m).
  Builder b;
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.0, 1.15, 1.6);
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  b.body(lo, hi, 9.0);  // all of it hot
  EXPECT_TRUE(detectVictims(b.c).empty());
  VictimConfig off;
  off.body.enabled = false;  // the hot cluster alone would pass
  EXPECT_EQ(detectVictims(b.c, off).size(), 1u);
}

TEST(Victims, ConfidenceParts) {
  const VictimConfig cfg;  // mean 28..37, peak <= 45, min_points 30
  // A clear case: skin-warm, a human-sized body, seen in 6 sweeps with many points.
  const auto a = victimConfidence(32.0f, 35.0f, 1.6, 0.25, true, 400, 6, cfg);
  EXPECT_DOUBLE_EQ(a.temperature, 1.0);
  EXPECT_DOUBLE_EQ(a.shape, 1.0);
  EXPECT_NEAR(a.evidence, 1.0 - std::exp(-3.0), 1e-12);
  EXPECT_NEAR(a.value, std::cbrt(a.temperature * a.shape * a.evidence), 1e-12);
  // At the edge of the band (mean 28.0): a quarter; the peak near the limit lowers it too.
  EXPECT_NEAR(victimConfidence(28.0f, 35.0f, 1.6, 0.25, true, 400, 6, cfg).temperature, 0.25, 1e-6);
  EXPECT_NEAR(victimConfidence(32.0f, 44.0f, 1.6, 0.25, true, 400, 6, cfg).temperature, 0.5, 1e-6);
  // No body estimate halves the shape; a 2.8 m "body" is not human; one sweep with 30 points is thin.
  EXPECT_DOUBLE_EQ(victimConfidence(32.0f, 35.0f, 1.6, 0.25, false, 400, 6, cfg).shape, 0.5);
  EXPECT_DOUBLE_EQ(victimConfidence(32.0f, 35.0f, 2.8, 0.25, true, 400, 6, cfg).shape, 0.0);
  const auto thin = victimConfidence(32.0f, 35.0f, 1.6, 0.25, true, 30, 1, cfg);
  EXPECT_NEAR(thin.evidence, (1.0 - std::exp(-0.5)) / 3.0, 1e-12);
  EXPECT_LT(thin.value, a.value);
  for (double x : {a.value, thin.value}) {
    EXPECT_GE(x, 0.0);
    EXPECT_LE(x, 1.0);
  }
}

TEST(Victims, ThermalFramesBehindTheHotPoints) {
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  b.body(kLo, kHi, 2.6);
  for (size_t i = 0; i < b.c.size(); ++i)
    if (b.c.flags[i] & FlagHot) b.c.thermal_frame_ids[i] = b.c.xyz_world[3 * i] < 2.3f ? 17 : 4;
  const auto v = detectVictims(victimEvidence(b.c));  // the evidence keeps the frame ids
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].thermal_frame_ids, (std::vector<int32_t>{4, 17}));
}

TEST(Victims, BadConfigurationIsRefused) {
  Builder b;
  b.floor(0, 2, 0, 2, [](double, double) { return false; });
  VictimConfig c;
  c.body.grow_radius_m = 0;
  EXPECT_THROW(detectVictims(b.c, c), InvalidInput);
  c = {};
  c.body.min_elongation = 0.5;
  EXPECT_THROW(victimEvidence(b.c, c), InvalidInput);
  c = {};
  c.body.search_m = NAN;
  EXPECT_THROW(c.validate(), InvalidInput);
  c = {};
  c.body.model.max_stature_m = 0.9;  // below min_stature_m
  EXPECT_THROW(c.validate(), InvalidInput);
  c = {};
  c.body.model.width_per_stature = 1.5;
  EXPECT_THROW(c.validate(), InvalidInput);
  c = {};
  c.body.cover_wider_m = 0;
  EXPECT_THROW(c.validate(), InvalidInput);
  // No hot points: no victims, an evidence cloud without points.
  EXPECT_TRUE(detectVictims(b.c).empty());
  EXPECT_EQ(victimEvidence(b.c).size(), 0u);
}

TEST(Victims, AStripOnAWallIsNoBody) {
  // A warm strip 0.6 m long, 0.2 m high on a wall's face (a warm pipe, the halo of a body in front
  // registered onto the wall behind): the wall goes on up above it (wall_share 1), and it is one
  // laser surface thin (width ~0.01 m < min_width_m).
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double, double y) { return y > 1.98; });
  for (double x = 0; x <= 6; x += 0.025)
    for (double z = 0.0; z <= 2.5; z += 0.025) {
      const bool warm = x >= 2.0 && x <= 2.6 && z >= 0.1 && z <= 0.3;
      b.add({x, 2.0, z}, warm ? 33.0f : 20.0f);
    }
  VictimConfig cfg;
  EXPECT_TRUE(detectVictims(b.c, cfg).empty());
  // Each rule alone rejects it: with the wall rule off, the width rule; with the width rule off,
  // the wall rule; with both off it passes (the cluster rules alone: 0.6 m, 33 degC).
  VictimConfig no_wall = cfg;
  no_wall.body.max_wall_share = 1.0;
  EXPECT_TRUE(detectVictims(b.c, no_wall).empty());
  VictimConfig no_width = cfg;
  no_width.body.model.min_width_m = 0;
  EXPECT_TRUE(detectVictims(b.c, no_width).empty());
  VictimConfig neither = no_wall;
  neither.body.model.min_width_m = 0;
  const auto v = detectVictims(b.c, neither);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_LT(v[0].width_m, 0.03);
  EXPECT_GT(v[0].wall_share, 0.95);
}

TEST(Victims, ABodyAgainstAWallOrUnderATableStays) {
  // A lying body 0.05 m from a wall (its hot side faces the wall's foot): the wall rule looks at
  // the column just above the body's top, which holds the wall only where the body touches it.
  {
    Builder b;
    b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi) || y > 1.53; });
    b.body(kLo, kHi, 9.0);
    for (double x = 0; x <= 6; x += 0.025)
      for (double z = 0.0; z <= 2.5; z += 0.025) b.add({x, 1.55, z}, 20.0f);
    const auto v = detectVictims(b.c);
    ASSERT_EQ(v.size(), 1u);
    EXPECT_LT(v[0].wall_share, 0.2);
    EXPECT_NEAR(v[0].width_m, 0.5, 0.05);
  }
  // The same body under a table top 0.75 m high (legs at the corners): nothing just above the
  // body's top, so not on a wall.
  {
    Builder b;
    b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
    b.body(kLo, kHi, 9.0);
    for (double x = 1.9; x <= 3.8; x += 0.025)
      for (double y = 0.9; y <= 1.6; y += 0.025) b.add({x, y, 0.75}, 20.0f);
    const auto v = detectVictims(b.c);
    ASSERT_EQ(v.size(), 1u);
    EXPECT_EQ(v[0].wall_share, 0.0);
  }
}

TEST(Victims, AWarmFloorPatchIsNoBody) {
  // A sun-warmed patch of floor 0.8 x 0.5 m at 31 degC, 1 cm proud of the floor (a rug): its top
  // is below min_top_m (a lying child's top is 0.13 m), so no victim.
  Builder b;
  const Vector3d lo(2.0, 1.0, 0.0), hi(2.8, 1.5, 0.0);
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  for (double x = lo.x(); x <= hi.x(); x += 0.025)
    for (double y = lo.y(); y <= hi.y(); y += 0.025) b.add({x, y, 0.01}, 31.0f);
  // The patch's points lie in the floor band: no body estimate, but a fitted floor with every hot
  // point on it (height 0): rejected; without the rule (and without require_body, which rejects
  // every candidate without a body estimate) the hot cluster alone passes.
  VictimConfig cfg;
  EXPECT_TRUE(detectVictims(b.c, cfg).empty());
  VictimConfig none = cfg;
  none.body.model.min_top_m = 0;
  EXPECT_TRUE(detectVictims(b.c, none).empty());
  none.body.model.require_body = false;
  const auto v = detectVictims(b.c, none);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_FALSE(v[0].body_estimated);
  EXPECT_NEAR(v[0].floor_z, 0.0, 0.01);
  // A 6 cm high warm mat (seeds above the 3.5 cm floor band: a body estimate 0.06 m high) is
  // rejected by min_top_m, and passes without it.
  Builder m;
  m.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  for (double x = lo.x(); x <= hi.x(); x += 0.025)
    for (double y = lo.y(); y <= hi.y(); y += 0.025) m.add({x, y, 0.06}, 31.0f);
  EXPECT_TRUE(detectVictims(m.c, cfg).empty());
  VictimConfig off = cfg;
  off.body.model.min_top_m = 0;
  const auto w = detectVictims(m.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_TRUE(w[0].body_estimated);
  EXPECT_NEAR(w[0].height_m, 0.06, 0.015);
}

TEST(Victims, AWarmThingOnATableIsNoBody) {
  // A cabinet 0.6 x 0.4 m, 0.5 m high, with a warm appliance on it (0.35 x 0.25 x 0.3 m, its faces
  // at 33 degC): the lowest hot point stands 0.52 m above the floor, higher than
  // max_hot_bottom_m (0.45 m; every posture has a warm part lower): no victim. With the rule off
  // it passes.
  Builder b;
  const Vector3d clo(2.0, 1.0, 0.0), chi(2.6, 1.4, 0.5);
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, clo, chi); });
  const double s = 0.025;
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += s)
    for (double y = clo.y(); y <= chi.y() + 1e-9; y += s) b.add({x, y, 0.5}, 20.0f);
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += s)
    for (double z = 0.04; z < 0.5; z += s) b.add({x, clo.y(), z}, 20.0f);
  const Vector3d alo(2.1, 1.05, 0.5), ahi(2.45, 1.3, 0.8);
  for (double x = alo.x(); x <= ahi.x() + 1e-9; x += s) {
    for (double z = 0.52; z <= ahi.z() + 1e-9; z += s) {
      b.add({x, alo.y(), z}, 33.0f);
      b.add({x, ahi.y(), z}, 33.0f);
    }
    for (double y = alo.y(); y <= ahi.y() + 1e-9; y += s) b.add({x, y, ahi.z()}, 33.0f);
  }
  VictimConfig cfg;
  EXPECT_TRUE(detectVictims(b.c, cfg).empty());
  VictimConfig off = cfg;
  off.body.model.max_hot_bottom_m = 10;
  const auto v = detectVictims(b.c, off);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_NEAR(v[0].hot_bottom_m, 0.52, 0.02);
  // A lying body's lowest hot point is at the floor band.
  Builder p;
  p.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  p.body(kLo, kHi, 9.0);
  const auto w = detectVictims(p.c, cfg);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_LT(w[0].hot_bottom_m, 0.06);
}

TEST(Victims, WarmerThanSkinIsNoBody) {
  // A pet-sized warm body (38 degC fur, read 36.8 degC mean) is warmer than any person's skin
  // (30-35 degC): max_mean_c 36 rejects it; a body at 33 degC passes.
  for (float t : {36.8f, 33.0f}) {
    Builder b;
    const Vector3d lo(2.0, 1.0, 0.0), hi(2.7, 1.4, 0.22);
    b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
    b.body(lo, hi, 9.0);
    for (size_t i = 0; i < b.c.size(); ++i)
      if (b.c.flags[i] & FlagHot) b.c.temperature_c[i] = t;
    EXPECT_EQ(detectVictims(b.c).size(), t > 36 ? 0u : 1u) << t;
  }
}

// The lying body kLo..kHi with its feet end (x >= 3.2) under a box 3.2..3.74 x 0.96..1.54, 0.25 m
// high (0.03 above the body): its top untempered (seen at a glancing angle), its end face and its
// side facing the camera (y = 0.96; the far side y = 1.54 too when both_sides) read side_c.
Builder coveredFeet(float side_c, bool both_sides) {
  Builder b;
  const Vector3d clo(3.2, 0.96, 0.0), chi(3.74, 1.54, 0.25);
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, kLo, kHi) || under(x, y, clo, chi); });
  b.body(kLo, kHi, 2.6, 3.2);
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += 0.025)
    for (double y = clo.y(); y <= chi.y() + 1e-9; y += 0.025) b.add({x, y, chi.z()}, NAN);
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += 0.025)
    for (double z = 0.04; z <= chi.z() - 0.02; z += 0.025) {
      b.add({x, clo.y(), z}, side_c);
      if (both_sides) b.add({x, chi.y(), z}, side_c);
    }
  for (double y = clo.y(); y <= chi.y() + 1e-9; y += 0.025)
    for (double z = 0.04; z <= chi.z() - 0.02; z += 0.025) b.add({chi.x(), y, z}, side_c);
  return b;
}

TEST(Victims, AColdCoverIsNotGrownIntoTheBody) {
  // A lying body (kLo..kHi) whose feet end (x >= 3.2) lies under a cover of debris at room
  // temperature: a box 3.2..3.74 x 0.96..1.54, 0.25 m high (0.03 above the body). Its top is seen
  // at a glancing angle (no temperature, like the body's far part), its sides facing the camera
  // read 19.5 degC. The visible body is x 2.0..3.2 (its centre x 2.6); grown through the cover's
  // untempered top the box would reach 3.74 (centre 2.87).
  const Builder b = coveredFeet(19.5f, false);
  // With the cold front (the default) the cover's top goes mostly to the cold side.
  VictimConfig on;
  EXPECT_TRUE(on.body.cold_front);
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_LT(std::abs(v[0].centre_world.x() - 2.6), 0.15) << v[0].body_min.x() << " .. " << v[0].body_max.x();
  EXPECT_LT(v[0].body_max.x(), 3.45);
  EXPECT_NEAR(v[0].body_min.x(), 2.0, 0.03);
  // Without it (and without the cover rule, AWarmBlanketOverTheFeetIsCutOffTheBody) the body
  // takes the cover.
  VictimConfig off;
  off.body.cold_front = false;
  off.body.cover_trim = false;
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_GT(w[0].body_max.x(), 3.65);
  EXPECT_GT(std::abs(w[0].centre_world.x() - 2.6), 0.2);
}

TEST(Victims, AWarmBlanketOverTheFeetIsCutOffTheBody) {
  // AColdCoverIsNotGrownIntoTheBody's scene with a blanket (docs/scenes.md: 24-29 degC, warmed
  // from below; its box spans the body's width + 8 cm, 4 cm past the feet, 3 cm above what it
  // covers): its sides read 26.5 degC, warmer than the room, so no cold front stops the growth;
  // its top, seen at a glancing angle, has no temperature. The visible body is x 2.0..3.2 (centre
  // x 2.6, y 1.25); the blanket's top (0.25 m, flat) stands 3 cm above the body's (0.22 m) at the
  // body's end: the cover rule cuts it off (VictimBodyConfig::cover_trim).
  const Builder b = coveredFeet(26.5f, true);
  VictimConfig on;
  ASSERT_TRUE(on.body.cover_trim);
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  // The cut lies in the 4 cm slice at the step; the box's ends carry the 4 mm laser noise.
  EXPECT_NEAR(v[0].body_max.x(), 3.2, 0.05);
  EXPECT_NEAR(v[0].body_min.x(), 2.0, 0.03);
  EXPECT_NEAR(v[0].centre_world.x(), 2.6, 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), 1.25, 0.03);
  // Without the rule the blanket is body: the box reaches its far end (centre 0.27 m off).
  VictimConfig off;
  off.body.cover_trim = false;
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_GT(w[0].body_max.x(), 3.65);
  EXPECT_GT(w[0].centre_world.x() - 2.6, 0.2);
  // A body without a cover is not cut: its feet end (the box's top, flat, no higher than the
  // rest) stays.
  Builder n;
  n.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, kLo, kHi); });
  n.body(kLo, kHi, 2.6);
  const auto u = detectVictims(n.c, on);
  ASSERT_EQ(u.size(), 1u);
  EXPECT_NEAR(u[0].body_max.x(), 3.7, 0.03);
  EXPECT_NEAR(u[0].body_min.x(), 2.0, 0.03);
}

TEST(Victims, ASittingPersonsTorsoInCoolClothesIsBody) {
  // Sitting against a wall (its face at x = -0.02, 19.5 degC, 2.5 m high): the torso x 0..0.25,
  // y 1.0..1.45, 0.85 m high in clothes of 24.5 degC (below the sweep's threshold 28 - cold_margin_c
  // 3, but 5 degC above the room), its top seen at a glancing angle (no temperature); the legs
  // stretched along +x (x 0.25..1.1, y 1.05..1.4, 0.15 m high) at 31 degC, the hot cluster. The
  // visible body's box is x 0..1.1, y 1.0..1.45, top 0.85: centre (0.55, 1.225, 0.425).
  Builder b;
  b.floor(-0.01, 4, -1, 3.5, [](double x, double y) { return x <= 1.11 && y >= 0.99 && y <= 1.46; });
  for (double y = -1; y <= 3.5; y += 0.03)
    for (double z = 0.04; z <= 2.5; z += 0.03) b.add({-0.02, y, z}, 19.5f);
  const double s = 0.025;
  for (double x = 0; x <= 0.25 + 1e-9; x += s)
    for (double z = 0.04; z <= 0.85 + 1e-9; z += s) {
      b.add({x, 1.0, z}, 24.5f);
      b.add({x, 1.45, z}, 24.5f);
    }
  for (double y = 1.0; y <= 1.45 + 1e-9; y += s)
    for (double z = 0.04; z <= 0.85 + 1e-9; z += s) b.add({0.25, y, z}, 24.5f);
  for (double x = 0; x <= 0.25 + 1e-9; x += s)
    for (double y = 1.0; y <= 1.45 + 1e-9; y += s) b.add({x, y, 0.85}, NAN);
  b.body({0.25, 1.05, 0.0}, {1.1, 1.4, 0.15}, 2.0);  // every leg point hot (31 degC would do: 33)
  const Vector3d truth(0.55, 1.225, 0.425);
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].centre_world.x(), truth.x(), 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), truth.y(), 0.03);
  EXPECT_NEAR(v[0].centre_world.z(), truth.z(), 0.03);
  EXPECT_NEAR(v[0].height_m, 0.85, 0.03);
  EXPECT_EQ(v[0].posture, Posture::Sitting);
  // Without the warm columns the torso's cells are structure (taller than the legs' top): the
  // legs alone, 0.39 m off (0.35 m in z).
  VictimConfig nocol;
  nocol.body.warm_columns = false;
  const auto w = detectVictims(b.c, nocol);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_LT(w[0].height_m, 0.3);
  EXPECT_GT((w[0].centre_world - truth).norm(), 0.3);
  // Without warm_is_body the clothes below 25 degC are "confidently cold": the legs alone too.
  VictimConfig nowarm;
  nowarm.body.warm_is_body = false;
  const auto k = detectVictims(b.c, nowarm);
  ASSERT_EQ(k.size(), 1u);
  EXPECT_LT(k[0].height_m, 0.3);
}

TEST(Victims, TheColdFrontStaysInsideItsThingsFootprint) {
  // A cold crate 5 cm beyond a body's untempered feet end (WallsAndColdObjectsAreNotBody's scene)
  // reaches the body's untempered part before the body's own front does (the body front starts
  // 1.1 m away, at the hot part). Without the footprint guard (cold_front_footprint) its cold
  // front cuts the body; with it the front stays inside the crate's box and the body is whole.
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
  b.body(kLo, kHi, 2.6);
  for (double y = 1.0; y <= 1.5; y += 0.025)
    for (double z = 0.04; z <= 0.2; z += 0.025) b.add({3.75, y, z}, 18.0f);
  for (double x = 3.75; x <= 4.15; x += 0.025)
    for (double y = 1.0; y <= 1.5; y += 0.025) b.add({x, y, 0.2}, 18.0f);
  const auto w = detectVictims(b.c);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NEAR(w[0].body_max.x(), 3.7, 0.04);
  VictimConfig on;
  on.body.cold_front = true;
  const auto g = detectVictims(b.c, on);
  ASSERT_EQ(g.size(), 1u);
  EXPECT_NEAR(g[0].body_max.x(), 3.7, 0.04);
  EXPECT_NEAR(g[0].centre_world.x(), 2.85, 0.03);
  VictimConfig unguarded = on;
  unguarded.body.cold_front_footprint = false;
  const auto v = detectVictims(b.c, unguarded);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_LT(v[0].body_max.x(), 3.5);
}

TEST(Victims, AThinWarmStripWithoutAFloorIsNoBody) {
  // A sun-warmed window pane 0.3 m wide and 1.05 m high, 1 m above the floor, 2 cm deep (building
  // 1005's false alarm, 31.6 degC): no floor within 0.6 m below it, so no body is estimated, and
  // its hot box is thinner than min_width_m across (every posture's visible part is thicker).
  Builder b;
  for (double x = 2.0; x <= 2.3 + 1e-9; x += 0.02)
    for (double z = 1.0; z <= 2.05 + 1e-9; z += 0.02)
      for (double y : {1.0, 1.02}) b.add({x, y, z}, 31.6f);
  const auto v = detectVictims(b.c);
  EXPECT_TRUE(v.empty());
  // Without the width rule it is reported.
  VictimConfig off;
  off.body.model.min_width_m = 0.0;
  EXPECT_EQ(detectVictims(b.c, off).size(), 1u);
}

TEST(Victims, RejectedClustersNameTheirRule) {
  // The diagnostic list (detectVictims with a rejection vector): a warm thing on a table, a warm
  // floor patch, a cluster of 12 hot points and a 38 degC pet are each dropped by one rule, the
  // lying body beside them is reported and not listed; without the list the result is the same.
  Builder b;
  const Vector3d plo(0.5, -0.8, 0.0), phi(1.3, -0.3, 0.0);        // floor patch
  const Vector3d tlo(4.5, 2.3, 0.0), thi(5.1, 2.7, 0.5);          // cabinet
  const Vector3d alo(0.5, 2.3, 0.0), ahi(1.2, 2.7, 0.22);         // pet
  b.floor(0, 6, -1, 3.5, [&](double x, double y) {
    return under(x, y, kLo, kHi) || under(x, y, plo, phi) || under(x, y, tlo, thi) || under(x, y, alo, ahi);
  });
  b.body(kLo, kHi, 9.0);
  for (double x = plo.x(); x <= phi.x(); x += 0.025)
    for (double y = plo.y(); y <= phi.y(); y += 0.025) b.add({x, y, 0.01}, 31.0f);
  for (double x = tlo.x(); x <= thi.x() + 1e-9; x += 0.025)
    for (double y = tlo.y(); y <= thi.y() + 1e-9; y += 0.025) b.add({x, y, 0.5}, 20.0f);
  for (double x = 4.6; x <= 4.95 + 1e-9; x += 0.025)
    for (double y = 2.35; y <= 2.6 + 1e-9; y += 0.025) b.add({x, y, 0.8}, 33.0f);
  for (double x = 4.6; x <= 4.95 + 1e-9; x += 0.025)
    for (double z = 0.52; z <= 0.8; z += 0.025) b.add({x, 2.35, z}, 33.0f);
  const size_t before_pet = b.c.size();
  b.body(alo, ahi, 9.0);
  for (size_t i = before_pet; i < b.c.size(); ++i)
    if (b.c.flags[i] & FlagHot) b.c.temperature_c[i] = 36.8f;
  for (int k = 0; k < 12; ++k) b.add({5.5 + 0.01 * k, -0.5, 0.1}, 33.0f);  // a hot cup's few points
  std::vector<VictimRejection> rej;
  const auto v = detectVictims({&b.c}, VictimConfig{}, &rej);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.05);
  EXPECT_EQ(detectVictims(b.c).size(), 1u);
  std::map<std::string, int> rules;
  for (const auto& r : rej) {
    ++rules[r.rule];
    EXPECT_FALSE(r.hot_min.x() <= kHi.x() && r.hot_max.x() >= kLo.x() && r.hot_min.y() <= kHi.y() && r.hot_max.y() >= kLo.y())
        << r.rule << ": the reported body is not listed";
  }
  EXPECT_EQ(rules["flat_on_floor"], 1);
  EXPECT_EQ(rules["hot_bottom_high"], 1);
  EXPECT_EQ(rules["max_mean"], 1);
  EXPECT_EQ(rules["min_points"], 1);
  EXPECT_EQ(rej.size(), 4u);
  // min_rejected_points: the small cluster is left out below it.
  rej.clear();
  detectVictims({&b.c}, VictimConfig{}, &rej, 13);
  EXPECT_EQ(rej.size(), 3u);
}

TEST(Victims, ASmallHotPartOfABodyIsJudgedByTheBody) {
  // A child 1.0 m long on its side (0.2 m across, 0.22 m high) whose only hot part is its near
  // end, 0.18 m (clothes near the threshold; building 1002's v2: a hot patch 0.21 m high): the hot
  // box is smaller than min_extent_m (0.25 m), but the laser sees the whole body, 1.0 m long, so
  // it is a victim. A hot cup (0.08 m) on the floor, whose body is the cup itself, is not.
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.0, 1.2, 0.22);
  Builder b;
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  b.body(lo, hi, 2.18);
  std::vector<VictimRejection> rej;
  const auto v = detectVictims({&b.c}, VictimConfig{}, &rej);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_LT(v[0].extent.maxCoeff(), 0.25);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_NEAR(v[0].length_m, 1.0, 0.05);
  EXPECT_NEAR(v[0].centre_world.x(), 2.5, 0.05);
  EXPECT_TRUE(rej.empty());
  // Without a body estimate the size rule is the hot box's.
  VictimConfig nobody;
  nobody.body.enabled = false;
  EXPECT_TRUE(detectVictims(b.c, nobody).empty());
  // The cup: 0.08 x 0.08 x 0.1 m, hot (33 degC), on the floor.
  Builder c;
  const Vector3d clo(2.0, 1.0, 0.0), chi(2.08, 1.08, 0.1);
  c.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, clo, chi); });
  for (int k = 0; k < 3; ++k) c.body(clo, chi, 9.0);  // three sightings' points
  rej.clear();
  EXPECT_TRUE(detectVictims({&c.c}, VictimConfig{}, &rej).empty());
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "min_extent");
  EXPECT_GE(rej[0].v.points, 30);
}

TEST(Victims, ClothesThatHoldMostOfTheTemperaturesAreNotTheRoom) {
  // A person 1.4 m long on its side (0.22 m across, 0.3 m high) whose only hot part is the upper
  // half of its face end (0.18 x 0.22 x 0.12 m at 31 degC); its clothes read 24.5 degC, more than
  // cold_margin_c below the hot threshold (28) but warmer than the room (19.5; tuning building
  // 1009's v3). The floor was seen at glancing angles: one point in 12 has a temperature, so the
  // clothes hold most of the neighbourhood's temperatures and their median (24.5) makes the
  // clothes the room, cold enough to stop the body: it stops at the face, smaller than
  // min_extent_m. With background_floor the floor band's median (19.5) is the room's: the body is
  // the whole person.
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.4, 1.22, 0.3);
  Builder b;
  int k = 0;
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); }, [&] { return k++ % 12 == 0 ? 19.5f : NAN; });
  b.surface(lo, hi, 0.02, [&](const Vector3d& p) { b.add(p, p.x() < 2.18 && p.z() >= 0.18 ? 31.0f : 24.5f); });
  VictimConfig cfg;
  cfg.body.background_floor = true;
  std::vector<VictimRejection> rej;
  const auto v = detectVictims({&b.c}, cfg, &rej);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_NEAR(v[0].length_m, 1.4, 0.08);
  EXPECT_NEAR(v[0].centre_world.x(), 2.7, 0.06);
  // Without the floor's median (the default): the face alone, rejected by its size.
  cfg.body.background_floor = false;
  rej.clear();
  EXPECT_TRUE(detectVictims({&b.c}, cfg, &rej).empty());
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "min_extent");
}

TEST(Victims, ASweepWhoseThresholdFellBelowTheRoomIsNotARoomOfHotPoints) {
  // Two sweeps of one lying body (1.7 x 0.5 x 0.22 m, hot 33 degC) in a room at 19.5 degC with a
  // wall at 20 degC. The second sweep's threshold is a cold-minority split (an open window in
  // view: 14 degC, HotThresholdMethod::Auto): every floor and wall point of it is FlagHot. With
  // the victims' hot floor (VictimConfig::min_hot_c, 28) only the body's points are hot in
  // either sweep: one victim at the body's centre. Without it (-inf) the room is one hot cluster
  // larger than any body (max_extent) holding the body's hot points: no victim.
  Builder a, b;
  b.c.start_us = a.c.start_us + 5'000'000;
  for (Builder* s : {&a, &b}) {
    s->floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi); });
    s->body(kLo, kHi, 2.6);
    for (double x = 0; x <= 6; x += 0.03)
      for (double z = 0.0; z <= 2.5; z += 0.03) s->add({x, 3.5, z}, 20.0f);
  }
  binarise(b.c, 14.0f);
  size_t room_hot = 0;
  for (size_t i = 0; i < b.c.size(); ++i) room_hot += (b.c.flags[i] & FlagHot) && b.c.temperature_c[i] < 28.0f;
  ASSERT_GT(room_hot, 20000u);  // the floor and the wall
  std::vector<VictimRejection> rej;
  const auto v = detectVictims({&a.c, &b.c}, VictimConfig{}, &rej);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), 1.25, 0.03);
  EXPECT_NEAR(v[0].mean_c, 33.0, 1e-3);  // only the body's hot points
  EXPECT_EQ(v[0].seen_stamps_us.size(), 2u);
  EXPECT_TRUE(rej.empty());
  // The evidence of the second sweep is what the first sweep's is (the points near the body).
  EXPECT_EQ(victimEvidence(b.c).size(), victimEvidence(a.c).size());
  VictimConfig nofloor;
  nofloor.min_hot_c = -INFINITY;
  rej.clear();
  EXPECT_TRUE(detectVictims({&a.c, &b.c}, nofloor, &rej).empty());
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "max_extent");
  VictimConfig bad;
  bad.min_hot_c = NAN;
  EXPECT_THROW(bad.validate(), InvalidInput);
}


TEST(Victims, ALeakIntoUntemperedFurnitureIsGrownAgainOverTheWarmPoints) {
  // A lying body kLo..kHi (1.7 x 0.5 x 0.22 m): its near 0.6 m hot (33 degC), the rest clothes at
  // 26 degC (warmer than the room, 19.5). Beside it, 5 cm off its side, a low bench 3.5 m long
  // (x 0.6..4.1, y 1.55..1.95, top 0.2 m: below the body's top + top_margin_m, so no structure)
  // seen only at glancing angles: no temperature anywhere. The first growth runs along the bench
  // (3.5 m > max_extent_m 2.2: a leak); the hot points alone would put the centre at x 2.3, 0.55 m
  // off. Grown again over the warm points (warm_regrow), the bench's points next to the body join
  // (one link, 7 cm: its edge, y <= 1.62) and grow no further: the body's box, its centre within
  // 5 cm of the body's (2.85, 1.25) (the bench's edge widens it by up to 7 cm in y).
  const Vector3d blo(0.6, 1.55, 0.0), bhi(4.1, 1.95, 0.2);
  Builder b;
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, kLo, kHi) || under(x, y, blo, bhi); });
  const double s = 0.025;
  auto put = [&](const Vector3d& p) { b.add(p, p.x() < 2.6 ? 33.0f : 26.0f); };
  for (double x = kLo.x(); x <= kHi.x() + 1e-9; x += s)
    for (double y = kLo.y(); y <= kHi.y() + 1e-9; y += s) put({x, y, kHi.z()});
  for (double x = kLo.x(); x <= kHi.x() + 1e-9; x += s)
    for (double z = 0.04; z <= kHi.z() + 1e-9; z += s) {
      put({x, kLo.y(), z});
      put({x, kHi.y(), z});
    }
  for (double y = kLo.y(); y <= kHi.y() + 1e-9; y += s)
    for (double z = 0.04; z <= kHi.z() + 1e-9; z += s) {
      put({kLo.x(), y, z});
      put({kHi.x(), y, z});
    }
  for (double x = blo.x(); x <= bhi.x() + 1e-9; x += s)
    for (double y = blo.y(); y <= bhi.y() + 1e-9; y += s) b.add({x, y, bhi.z()}, NAN);
  for (double x = blo.x(); x <= bhi.x() + 1e-9; x += s)
    for (double z = 0.04; z <= bhi.z() + 1e-9; z += s) {
      b.add({x, blo.y(), z}, NAN);
      b.add({x, bhi.y(), z}, NAN);
    }
  VictimConfig on;
  ASSERT_TRUE(on.body.warm_regrow);
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_TRUE(v[0].body_estimated);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.05);
  EXPECT_NEAR(v[0].centre_world.y(), 1.25, 0.05);
  EXPECT_NEAR(v[0].body_min.x(), 2.0, 0.08);
  EXPECT_NEAR(v[0].body_max.x(), 3.7, 0.08);
  EXPECT_LT(v[0].body_max.y(), 1.63);
  EXPECT_GT(v[0].body_points, 1000);  // the whole body, not the hot points
  // Without the regrow: the hot points alone (x 2.0..2.6).
  VictimConfig off;
  off.body.warm_regrow = false;
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_LT(w[0].body_max.x(), 2.65);
  EXPECT_GT(std::abs(w[0].centre_world.x() - 2.85), 0.4);
}

TEST(Victims, AWarmThingWithoutAFloorAroundItIsNoBody) {
  // A sun-warmed window pane (30.9 degC) 1.2 m wide, 0.9-2.0 m up, seen twice with 0.1 m of
  // drift between the sightings (tuning building 1012's false alarm: hot box 1.18 x 0.32 x 1.07 m,
  // no body estimate), sparsely sampled (columns 0.1 m apart, rows 0.06 m: 26 points in its
  // lowest 5 cm, fewer than min_floor_points, so not even its own bottom edge fits as a floor):
  // its hot box is thicker than min_width_m, but no floor lies within reach (0.6 m below it), so
  // no body is estimated: every posture rests on a floor the laser sees around it
  // (BodyModel::require_body). Without the rule it is reported, at the pane.
  Builder b;
  for (double x = 2.0; x <= 3.2 + 1e-9; x += 0.1)
    for (double z = 0.9; z <= 2.0 + 1e-9; z += 0.06)
      for (double y : {1.0, 1.1}) b.add({x, y, z}, 30.9f);
  std::vector<VictimRejection> rej;
  EXPECT_TRUE(detectVictims({&b.c}, VictimConfig{}, &rej).empty());
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "no_body");
  EXPECT_FALSE(rej[0].v.body_estimated);
  VictimConfig off;
  off.body.model.require_body = false;
  const auto v = detectVictims(b.c, off);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_FALSE(v[0].body_estimated);
  EXPECT_NEAR(v[0].centre_world.z(), 1.44, 0.01);  // the hot mean: rows 0.90..1.98
  // A body on the floor is estimated and stays (BodyFromTheLaserPointsNotJustTheHotOnes), and
  // with the body estimate off nothing requires one.
  VictimConfig nobody;
  nobody.body.enabled = false;
  EXPECT_EQ(detectVictims(b.c, nobody).size(), 1u);
}

// A wall's face at x = -0.02 (19.5 degC, 2.5 m high) and a sitting person's torso against it
// (x 0..0.3, y 1.0..1.45, 0.8 m high) with the head on it (x 0.05..0.25, y 1.12..1.33, top 1.0 m):
// faces 31 degC, tops without temperature; the torso's front face from front_z up (the legs
// below it are drawn by the caller).
void sittingAtAWall(Builder& b, double front_z) {
  for (double y = -1; y <= 3.5; y += 0.03)
    for (double z = 0.04; z <= 2.5; z += 0.03) b.add({-0.02, y, z}, 19.5f);
  auto box = [&](const Vector3d& lo, const Vector3d& hi, double z_front) {
    const double s = 0.025;
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += s)
      for (double z = lo.z(); z <= hi.z() + 1e-9; z += s) {
        b.add({x, lo.y(), z}, 31.0f);
        b.add({x, hi.y(), z}, 31.0f);
      }
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += s)
      for (double z = z_front; z <= hi.z() + 1e-9; z += s) b.add({hi.x(), y, z}, 31.0f);
    for (double x = lo.x(); x <= hi.x() + 1e-9; x += s)
      for (double y = lo.y(); y <= hi.y() + 1e-9; y += s) b.add({x, y, hi.z()}, NAN);
  };
  box({0, 1.0, 0.04}, {0.3, 1.45, 0.8}, front_z);
  box({0.05, 1.12, 0.82}, {0.25, 1.33, 1.0}, 0.82);
}

TEST(Victims, ABlanketWiderThanTheBodyIsCutOffASittingPerson) {
  // Sitting against a wall (its face at x = -0.02, 19.5 degC, 2.5 m high): the torso x 0..0.3,
  // y 1.0..1.45 (the body's width, arms included), 0.8 m high, the head on it (x 0.05..0.25,
  // y 1.12..1.33, up to 1.0 m), their faces 31 degC (the hot cluster), their tops seen at a
  // glancing angle (no temperature). The legs (x 0.3..1.15) lie
  // under a blanket over x 0.34..1.19, y 0.96..1.49 (docs/scenes.md: the body's width + 8 cm
  // across, 3 cm above the legs' 0.15 m top), its sides 26.5 degC (warmer than the room, so
  // body to the growth), its top untempered. The visible body is x 0..0.34: centre x 0.17,
  // y 1.225, top 1.0. Next to the blanket stands the torso, higher, so the rise rule does not take it;
  // the blanket is 8 cm wider than the torso (VictimBodyConfig::cover_wide): a cover.
  Builder b;
  const Vector3d clo(0.34, 0.96, 0.0), chi(1.19, 1.49, 0.18);
  b.floor(-0.01, 4, -1, 3.5, [&](double x, double y) { return (x <= 0.31 && y >= 0.99 && y <= 1.46) || under(x, y, clo, chi); });
  const double s = 0.025;
  sittingAtAWall(b, 0.19);
  // The 4 cm of thigh between the torso and the blanket, the thigh's top 0.15 m (31 degC).
  for (double y = 1.05; y <= 1.4 + 1e-9; y += s) b.add({0.32, y, 0.15}, 31.0f);
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += s)
    for (double y = clo.y(); y <= chi.y() + 1e-9; y += s) b.add({x, y, chi.z()}, NAN);
  for (double x = clo.x(); x <= chi.x() + 1e-9; x += s)
    for (double z = 0.04; z <= chi.z() - 0.02; z += s) {
      b.add({x, clo.y(), z}, 26.5f);
      b.add({x, chi.y(), z}, 26.5f);
    }
  for (double y = clo.y(); y <= chi.y() + 1e-9; y += s)
    for (double z = 0.04; z <= chi.z() - 0.02; z += s) b.add({chi.x(), y, z}, 26.5f);
  VictimConfig on;
  ASSERT_TRUE(on.body.cover_wide);
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  // The cut lies in the 4 cm slice at the blanket's edge.
  EXPECT_NEAR(v[0].body_max.x(), 0.34, 0.05);
  EXPECT_NEAR(v[0].centre_world.x(), 0.17, 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), 1.225, 0.03);
  EXPECT_NEAR(v[0].height_m, 1.0, 0.03);
  // Without the width rule the blanket stays body (the rise rule sees the torso beside it): the
  // box reaches the blanket's far end, the centre 0.4 m off.
  VictimConfig off;
  off.body.cover_wide = false;
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_GT(w[0].body_max.x(), 1.15);
  EXPECT_GT(w[0].centre_world.x() - 0.17, 0.35);
  // A sitting person whose legs are seen (narrower than the torso: not a cover) keeps them
  // (ASittingPersonsTorsoInCoolClothesIsBody's scene with warm clothes).
  Builder n;
  n.floor(-0.01, 4, -1, 3.5, [](double x, double y) { return x <= 1.16 && y >= 0.99 && y <= 1.46; });
  sittingAtAWall(n, 0.19);
  n.body({0.3, 1.05, 0.0}, {1.15, 1.4, 0.15}, 2.0);
  const auto u = detectVictims(n.c, on);
  ASSERT_EQ(u.size(), 1u);
  EXPECT_NEAR(u[0].body_max.x(), 1.15, 0.03);
  EXPECT_NEAR(u[0].centre_world.x(), 0.575, 0.03);
}

TEST(Victims, HotPointsThatLieOnTheFloorAreNoBody) {
  // A sun-warmed floor patch 0.8 x 0.5 m at 31 degC whose points lie 1 cm up, with a 15 x 20 cm
  // corner (7 % of it) smeared 10 cm up (one sweep's drift): the seeds above the floor band give a
  // body estimate 0.1 m high, above min_top_m, so only the hot heights tell it is floor. Its hot
  // points' 90th-percentile height is the patch's (0.01 m); the lying body's is its top (0.22 m).
  Builder b;
  const Vector3d lo(0.5, -0.8, 0.0), hi(1.3, -0.3, 0.0);
  b.floor(0, 6, -1.2, 3.5, [&](double x, double y) { return under(x, y, lo, hi) || under(x, y, kLo, kHi); });
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += 0.025)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += 0.025) b.add({x, y, y > -0.5 && x < 0.65 ? 0.10 : 0.01}, 31.0f);
  b.body(kLo, kHi, 9.0);
  VictimConfig off;
  off.body.model.min_hot_p90_m = 0;
  const auto all = detectVictims(b.c, off);
  ASSERT_EQ(all.size(), 2u);
  const Victim& patch = all[0].centre_world.x() < 1.5 ? all[0] : all[1];
  const Victim& body = all[0].centre_world.x() < 1.5 ? all[1] : all[0];
  EXPECT_TRUE(patch.body_estimated);
  EXPECT_GE(patch.height_m, off.body.model.min_top_m);
  EXPECT_NEAR(patch.hot.height_p50_m, 0.01, 0.015);
  EXPECT_NEAR(patch.hot.height_p90_m, 0.01, 0.015);
  EXPECT_LT(patch.hot.raised_share, 0.1);
  EXPECT_NEAR(body.hot.height_p90_m, 0.22, 0.015);
  EXPECT_GT(body.hot.raised_share, 0.9);
  // The rule drops the patch, keeps the body, and names itself.
  VictimConfig on;
  on.body.model.min_hot_p90_m = 0.05;
  std::vector<VictimRejection> rej;
  const auto v = detectVictims({&b.c}, on, &rej);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].centre_world.x(), 2.85, 0.05);
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "hot_on_floor");
  // Higher than the body's own hot top, it drops the body too.
  on.body.model.min_hot_p90_m = 0.25;
  EXPECT_TRUE(detectVictims(b.c, on).empty());
  on.body.model.min_hot_p90_m = -0.1;
  EXPECT_THROW(detectVictims(b.c, on), InvalidInput);
}

TEST(Victims, ABodyReadsWarmWheneverItIsSeen) {
  // One sweep sees a lying body at 33 degC; a second sweep sees the same surface at 20 degC (a
  // warm patch the first view's registration put on a cold thing). Detected together, half of
  // the valid temperatures in the hot voxels are warm: consistency 0.5. A body seen warm in both
  // sweeps: 1.
  Builder a, cold, warm;
  cold.c.start_us = warm.c.start_us = 25'000'000;
  cold.c.end_us = warm.c.end_us = 35'000'000;
  for (Builder* s : {&a, &cold, &warm}) s->floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, kLo, kHi); });
  a.body(kLo, kHi, 9.0);
  warm.body(kLo, kHi, 9.0);
  cold.body(kLo, kHi, 9.0);
  for (size_t i = 0; i < cold.c.size(); ++i)
    if (cold.c.flags[i] & FlagHot) {
      cold.c.temperature_c[i] = 20.0f;
      cold.c.flags[i] &= uint8_t(~FlagHot);
    }
  VictimConfig off;
  off.min_hot_consistency = 0;
  const auto seen_twice = detectVictims({&a.c, &warm.c}, off);
  ASSERT_EQ(seen_twice.size(), 1u);
  EXPECT_GT(seen_twice[0].hot.consistency, 0.9);  // the floor's edge in the body's voxels is cold
  const auto once_warm = detectVictims({&a.c, &cold.c}, off);
  ASSERT_EQ(once_warm.size(), 1u);
  EXPECT_NEAR(once_warm[0].hot.consistency, 0.5, 0.05);
  // Each sweep put about as many points into the hot voxels (the body's surface, its edge's floor).
  EXPECT_GE(once_warm[0].hot.observations, 2 * once_warm[0].points * 9 / 10);
  // The rule: kept at 0.4, dropped (and named) at 0.6; the body seen warm twice stays.
  VictimConfig on;
  on.min_hot_consistency = 0.4;
  EXPECT_EQ(detectVictims({&a.c, &cold.c}, on).size(), 1u);
  on.min_hot_consistency = 0.6;
  std::vector<VictimRejection> rej;
  EXPECT_TRUE(detectVictims({&a.c, &cold.c}, on, &rej).empty());
  ASSERT_EQ(rej.size(), 1u);
  EXPECT_EQ(rej[0].rule, "inconsistent");
  EXPECT_EQ(detectVictims({&a.c, &warm.c}, on).size(), 1u);
  on.min_hot_consistency = 1.5;
  EXPECT_THROW(detectVictims(a.c, on), InvalidInput);
}

TEST(Victims, ShortRegrowTakesBackClothesAtTheRoomsTemperature) {
  // A prone person 1.8 m long (x 2.0..3.8, 0.5 m across, 0.25 m high) whose only hot part is
  // the head and shoulders (x < 2.6, 33 degC; the body is sought within search_m, 1.2 m, of
  // them). The clothes read the room's 19.5 degC (the generator's go down to 24 degC in rooms of
  // ~23; tuning 1021 v4 read 23.3 against a room of 23.4) on one point in ten, the rest seen at
  // glancing angles without a temperature. Those clothes points feed the cold front, which takes
  // the untempered rest of the body before the body's own front gets there: the body stops near
  // the hot part. Shorter than any person (min_stature_m), it is grown again without the cold
  // front (short_regrow, a study: off by default, see its comment): the whole body.
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.8, 1.5, 0.25);
  Builder b;
  b.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  int k = 0;
  b.surface(lo, hi, 0.025, [&](const Vector3d& p) { b.add(p, p.x() < 2.6 ? 33.0f : k++ % 10 == 0 ? 19.5f : NAN); });
  VictimConfig on;
  on.body.short_regrow = true;
  const auto v = detectVictims(b.c, on);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].length_m, 1.8, 0.06);
  EXPECT_NEAR(v[0].centre_world.x(), 2.9, 0.05);
  EXPECT_NEAR(v[0].centre_world.y(), 1.25, 0.03);
  // Without it (the default): the head and what the cold front left next to it.
  VictimConfig off;
  ASSERT_FALSE(off.body.short_regrow);
  const auto w = detectVictims(b.c, off);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_LT(w[0].length_m, 1.0);
  EXPECT_LT(w[0].centre_world.x(), 2.6);
}
