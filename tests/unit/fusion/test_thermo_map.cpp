#include <gtest/gtest.h>
#include <rc/fusion/fusion.hpp>

#include <random>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

// Appends points on the surface of an axis-aligned box (its top and sides) at temperature t.
void addBoxPoints(FusedCloud& c, const Vector3d& lo, const Vector3d& hi, double step, std::function<float(const Vector3d&)> t,
                  std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.1f);
  std::vector<Vector3d> pts;
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += step)
    for (double y = lo.y(); y <= hi.y() + 1e-9; y += step) pts.emplace_back(x, y, hi.z());
  for (double x = lo.x(); x <= hi.x() + 1e-9; x += step)
    for (double z = lo.z(); z <= hi.z() + 1e-9; z += step) {
      pts.emplace_back(x, lo.y(), z);
      pts.emplace_back(x, hi.y(), z);
    }
  const size_t n0 = c.size();
  c.resize(n0 + pts.size());
  for (size_t k = 0; k < pts.size(); ++k) {
    const size_t p = n0 + k;
    for (int a = 0; a < 3; ++a) c.xyz_world[3 * p + a] = float(pts[k][a]);
    c.temperature_c[p] = t(pts[k]) + noise(rng);
    c.flags[p] = FlagTemperature;
    c.stamps_us[p] = c.start_us;
  }
}

}  // namespace

TEST(ThermoMap, AutomaticThresholdSeparatesBodiesFromRooms) {
  std::mt19937 rng(3);
  std::normal_distribution<float> room(20.0f, 0.8f), body(33.0f, 1.0f);
  std::vector<float> t;
  for (int k = 0; k < 20000; ++k) t.push_back(room(rng));
  for (int k = 0; k < 800; ++k) t.push_back(body(rng));
  for (int k = 0; k < 300; ++k) t.push_back(55.0f);  // a machine
  t.push_back(NAN);
  const float thr = autoHotThreshold(t);
  // median 20 + 6 * 1.4826 * MAD(~0.54) ~ 24.8, clamped to 28.
  EXPECT_FLOAT_EQ(thr, 28.0f);
  HotThresholdConfig bg;
  bg.method = HotThresholdMethod::BackgroundRelative;
  bg.clamp_lo_c = 0;
  const float raw = autoHotThreshold(t, bg);
  EXPECT_NEAR(raw, 20.0 + 6 * 0.8 * 1.0, 0.6);  // k sigma above the background
}

TEST(ThermoMap, AutomaticThresholdSeparatesTapeFromColdAluminium) {
  // The board scene: ground and walls at 17..20, the board's tape at 22, its aluminium reflecting
  // a cold sky at about -15.
  std::mt19937 rng(4);
  std::vector<float> t;
  std::normal_distribution<float> ground(19.5f, 1.0f), tape(22.0f, 0.3f), alu(-15.0f, 1.5f);
  for (int k = 0; k < 30000; ++k) t.push_back(ground(rng));
  for (int k = 0; k < 900; ++k) t.push_back(tape(rng));
  for (int k = 0; k < 900; ++k) t.push_back(alu(rng));
  const float thr = autoHotThreshold(t);
  // The midpoint of the two classes' means: (-15 + 19.7) / 2.
  EXPECT_NEAR(thr, 2.35, 0.3);
  HotThresholdConfig otsu;
  otsu.method = HotThresholdMethod::Otsu;
  const float t_otsu = autoHotThreshold(t, otsu);
  EXPECT_GT(t_otsu, -15.0f + 3 * 1.5f);  // separates too, but hugs the small cold class
  EXPECT_LT(t_otsu, thr);
  EXPECT_THROW(autoHotThreshold(std::vector<float>(5, 20.0f)), InvalidInput);
  EXPECT_THROW(autoHotThreshold(std::vector<float>(50, NAN)), InvalidInput);
}

TEST(ThermoMap, AutomaticRuleTakesRoomsForBackgroundNotAColdMinority) {
  // Rooms: floor 19 (40 %), walls 20 (50 %), ceiling 21 degC (narrow classes): Otsu cuts between
  // floor and walls (between-class variance 0.4 * 0.6 * 1.17^2 = 0.33 there, 0.19 between walls and
  // ceiling), below the median (20). Auto must not take the floor for a cold minority (its split
  // would make every wall hot): the floor is 1 degC below the median, less than the 6 robust
  // sigmas a hot point needs above it.
  std::mt19937 rng(6);
  std::normal_distribution<float> floor_c(19.0f, 0.15f), wall(20.0f, 0.15f), ceiling(21.0f, 0.15f);
  std::vector<float> t;
  for (int k = 0; k < 12000; ++k) t.push_back(floor_c(rng));
  for (int k = 0; k < 15000; ++k) t.push_back(wall(rng));
  for (int k = 0; k < 3000; ++k) t.push_back(ceiling(rng));
  const HotThresholdDecision d = decideHotThreshold(t);
  EXPECT_LT(d.otsu_c, d.median_c);  // the case the rule must tell apart
  EXPECT_EQ(d.rule, HotThresholdDecision::Rule::Background);
  EXPECT_STREQ(d.ruleName(), "background");
  EXPECT_GE(d.threshold_c, 28.0f);  // the background rule: 20 + 6 * 1.4826 * MAD, at least 28
  EXPECT_LE(d.threshold_c, 34.0f);
  EXPECT_LT(d.cold_margin_c, d.background_spread_c);
  EXPECT_FLOAT_EQ(autoHotThreshold(t), d.threshold_c);
  // The board's histogram (the test above): a cold minority, 34 degC below the median.
  std::mt19937 rng2(4);
  std::vector<float> b;
  std::normal_distribution<float> ground(19.5f, 1.0f), tape(22.0f, 0.3f), alu(-15.0f, 1.5f);
  for (int k = 0; k < 30000; ++k) b.push_back(ground(rng2));
  for (int k = 0; k < 900; ++k) b.push_back(tape(rng2));
  for (int k = 0; k < 900; ++k) b.push_back(alu(rng2));
  const HotThresholdDecision db = decideHotThreshold(b);
  EXPECT_EQ(db.rule, HotThresholdDecision::Rule::ColdMinority);
  EXPECT_NEAR(db.cold_margin_c, 19.5 + 15, 0.5);
  EXPECT_GT(db.ashman_d, 2.0);  // logged: two cleanly separated classes
}

// A floor with three victims of known size, a hot cup (too small), a generator (too hot), a
// pump (warm but too hot on average) and cold boxes: 3 victims at the right places.
TEST(ThermoMap, BinarisationAndVictimClusters) {
  std::mt19937 rng(5);
  FusedCloud a, b;
  a.start_us = 1'000'000;
  b.start_us = 11'000'000;
  auto uniform = [](float v) { return [v](const Vector3d&) { return v; }; };
  // Floor 10 x 10 m at 20 degC, 5 cm grid.
  addBoxPoints(a, Vector3d(0, 0, -0.01), Vector3d(10, 10, 0.0), 0.05, uniform(20), rng);
  // Victims: lying (1.7 x 0.5 x 0.3), sitting (0.6 x 0.5 x 1.0), lying turned.
  const Vector3d v_lo[3] = {{2, 2, 0}, {6, 6, 0}, {7.5, 1.5, 0}};
  const Vector3d v_hi[3] = {{3.7, 2.5, 0.3}, {6.6, 6.5, 1.0}, {8.0, 3.2, 0.3}};
  addBoxPoints(a, v_lo[0], v_hi[0], 0.03, uniform(33), rng);
  addBoxPoints(b, v_lo[0], v_hi[0], 0.04, uniform(32), rng);  // seen again in the second sweep
  addBoxPoints(a, v_lo[1], v_hi[1], 0.03, uniform(31.5), rng);
  addBoxPoints(b, v_lo[2], v_hi[2], 0.03, uniform(33.5), rng);
  addBoxPoints(a, Vector3d(5, 1, 0.7), Vector3d(5.08, 1.08, 0.8), 0.02, uniform(60), rng);        // cup
  addBoxPoints(a, Vector3d(1, 8, 0), Vector3d(2, 9, 1.5), 0.04,                                     // generator
               [](const Vector3d& p) { return float(35 + 20 * p.z() / 1.5); }, rng);
  addBoxPoints(a, Vector3d(4, 8, 0), Vector3d(4.6, 8.4, 0.5), 0.03, uniform(39), rng);              // pump
  addBoxPoints(a, Vector3d(8, 8, 0), Vector3d(9, 9, 1), 0.04, uniform(19), rng);                    // cold box
  std::vector<float> all = a.temperature_c;
  all.insert(all.end(), b.temperature_c.begin(), b.temperature_c.end());
  const float thr = autoHotThreshold(all);
  EXPECT_FLOAT_EQ(thr, 28.0f);
  EXPECT_FLOAT_EQ(binarise(a, NAN), 28.0f);
  EXPECT_EQ(a.hot_threshold_c, 28.0f);
  binarise(b, thr);
  for (size_t p = 0; p < a.size(); ++p) EXPECT_EQ(bool(a.flags[p] & FlagHot), a.temperature_c[p] >= 28.0f);
  const auto victims = detectVictims({&a, &b});
  ASSERT_EQ(victims.size(), 3u);
  // Expected centroids: the mean of each victim's points (top and sides), computed from the
  // hot points inside each box.
  for (int k = 0; k < 3; ++k) {
    Vector3d sum = Vector3d::Zero();
    int cnt = 0;
    for (const FusedCloud* c : {&a, &b})
      for (size_t p = 0; p < c->size(); ++p) {
        const Vector3d q(c->xyz_world[3 * p], c->xyz_world[3 * p + 1], c->xyz_world[3 * p + 2]);
        if ((c->flags[p] & FlagHot) && (q.array() >= v_lo[k].array() - 1e-3).all() && (q.array() <= v_hi[k].array() + 1e-3).all()) {
          sum += q;
          ++cnt;
        }
      }
    const Vector3d want = sum / cnt;
    Vector3d lo = Vector3d::Constant(1e9), hi = -lo;
    for (const FusedCloud* c : {&a, &b})
      for (size_t p = 0; p < c->size(); ++p) {
        const Vector3d q(c->xyz_world[3 * p], c->xyz_world[3 * p + 1], c->xyz_world[3 * p + 2]);
        if ((c->flags[p] & FlagHot) && (q.array() >= v_lo[k].array() - 1e-3).all() && (q.array() <= v_hi[k].array() + 1e-3).all()) {
          lo = lo.cwiseMin(q);
          hi = hi.cwiseMax(q);
        }
      }
    int found = -1;
    for (size_t j = 0; j < victims.size(); ++j)
      if ((victims[j].centroid_world - want).norm() < 1e-4) found = int(j);
    ASSERT_GE(found, 0) << "victim " << k << " at " << want.transpose();
    const Victim& v = victims[found];
    EXPECT_EQ(v.points, cnt);
    EXPECT_LT((v.extent - (hi - lo)).norm(), 1e-5);
    EXPECT_LT((v.extent - (v_hi[k] - v_lo[k])).norm(), 0.05);  // the 3-4 cm point grid
    EXPECT_NEAR(v.mean_c, k == 0 ? 32.6 : (k == 1 ? 31.5 : 33.5), 0.5);
    EXPECT_GT(v.peak_c, v.mean_c);
    const std::vector<int64_t> seen =
        k == 0 ? std::vector<int64_t>{1'000'000, 11'000'000} : std::vector<int64_t>{k == 1 ? 1'000'000 : 11'000'000};
    EXPECT_EQ(v.seen_stamps_us, seen);
  }
  for (size_t j = 0; j < victims.size(); ++j) EXPECT_EQ(victims[j].id, int(j));
  EXPECT_GE(victims[0].points, victims[1].points);
  // One sweep only: the third victim is not in it.
  EXPECT_EQ(detectVictims(a).size(), 2u);
  VictimConfig bad;
  bad.cluster_radius_m = 0;
  EXPECT_THROW(detectVictims(a, bad), InvalidInput);
}

TEST(ThermoMap, ClustersFollowTheRadius) {
  // Two hot blobs 0.2 m apart: one cluster with radius 0.25, two with 0.12.
  FusedCloud c;
  std::mt19937 rng(6);
  auto uniform = [](float v) { return [v](const Vector3d&) { return v; }; };
  addBoxPoints(c, Vector3d(0, 0, 0), Vector3d(0.5, 0.5, 0.3), 0.03, uniform(33), rng);
  addBoxPoints(c, Vector3d(0.7, 0, 0), Vector3d(1.2, 0.5, 0.3), 0.03, uniform(33), rng);
  binarise(c, 28.0f);
  VictimConfig v;
  v.cluster_radius_m = 0.12;
  EXPECT_EQ(detectVictims(c, v).size(), 2u);
  v.cluster_radius_m = 0.25;
  const auto one = detectVictims(c, v);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_NEAR(one[0].extent.x(), 1.18, 1e-4);  // 0.7 + 16 * 0.03
}
