// Victims' body estimate (VictimBodyConfig): the laser points grown from the hot cluster above the
// fitted floor, completion towards a hidden end, merging of one body's clusters, the evidence
// cloud and the frame change. Synthetic sweeps whose truth is the box the points were drawn on.
#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>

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
  // Floor z = 0 over [x0, x1] x [y0, y1], skipping where skip() holds (under bodies, shadows).
  template <class Skip>
  void floor(double x0, double x1, double y0, double y1, Skip skip) {
    for (double x = x0; x <= x1; x += 0.03)
      for (double y = y0; y <= y1; y += 0.03)
        if (!skip(x, y)) add({x, y, 0.0}, 19.5f);
  }
  // A box body lo..hi (top and the four sides) whose points with x < hot_x_max are hot (33 degC)
  // and the others without temperature; points with x >= hidden_x are not drawn at all.
  void body(const Vector3d& lo, const Vector3d& hi, double hot_x_max, double hidden_x = 1e9) {
    auto put = [&](const Vector3d& p) {
      if (p.x() >= hidden_x) return;
      add(p, p.x() < hot_x_max ? 33.0f : NAN);
    };
    const double s = 0.025;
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
  // The far 0.5 m of the body (x >= 3.2) is hidden: neither it nor the floor beyond it was seen;
  // the near end is bounded by observed floor.
  Builder b;
  b.floor(0, 6, -1, 3.5, [](double x, double y) { return under(x, y, kLo, kHi) || (x >= 3.2 && x <= 4.5 && y > 0.7 && y < 1.8); });
  b.body(kLo, kHi, 2.6, 3.2);
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  const Vector3d truth = 0.5 * (kLo + kHi);
  EXPECT_NEAR(v[0].completed_m, 0.5, 0.05);
  EXPECT_NEAR(v[0].centre_world.x(), truth.x(), 0.05);
  EXPECT_NEAR(v[0].centre_world.y(), truth.y(), 0.03);
  // Without completion the centre sits 0.25 m short (the test can tell).
  VictimConfig nc;
  nc.body.body_length_m = 1.0;
  const auto w = detectVictims(b.c, nc);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].completed_m, 0.0);
  EXPECT_NEAR(w[0].centre_world.x(), truth.x() - 0.25, 0.04);
  // Floor seen beyond both ends: a short body stays as seen.
  Builder s;
  const Vector3d lo(2.0, 1.0, 0.0), hi(3.2, 1.5, 0.22);
  s.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, hi); });
  s.body(lo, hi, 2.6);
  const auto u = detectVictims(s.c);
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
  const auto v = detectVictims(b.c);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NEAR(v[0].completed_m, 0.10, 0.03);
  EXPECT_NEAR(v[0].centre_world.y(), 0.5 * (lo.y() + hi.y()), 0.02);
  EXPECT_NEAR(v[0].centre_world.x(), 0.5 * (lo.x() + hi.x()), 0.03);
  // Floor seen on both sides: no completion, the centre of what was seen.
  Builder s;
  s.floor(0, 6, -1, 3.5, [&](double x, double y) { return under(x, y, lo, seen_hi); });
  s.body(lo, seen_hi, 2.6);
  const auto w = detectVictims(s.c);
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
  // No hot points: no victims, an evidence cloud without points.
  EXPECT_TRUE(detectVictims(b.c).empty());
  EXPECT_EQ(victimEvidence(b.c).size(), 0u);
}
