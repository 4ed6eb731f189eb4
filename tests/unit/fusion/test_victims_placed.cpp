// Victims placed in the map frame (trackVictimsPlaced, mapCorrections): a synthetic lying person
// seen in eight sweeps whose odometry drifts by a known transform (the first four exact, the last
// four displaced as by a loop closure). Each sweep's own correction recovers the body's true
// centre; one shared correction (the former keyframe placement) cannot; identity corrections give
// the live tracker's victims exactly.
#include <gtest/gtest.h>
#include <rc/fusion/victim_tracker.hpp>

#include <random>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

const Vector3d kLo(2.0, 1.0, 0.0), kHi(3.7, 1.5, 0.22);  // a lying person, 1.7 x 0.5 x 0.22 m
const Vector3d kCentre(2.85, 1.25, 0.11);                // its centre: floor + half the top

// One sweep of the scene (floor and the body, its top and sides hot at 33 degC) as the odometry
// frame has it: every point moved by D (odometry <- true).
std::shared_ptr<const FusedCloud> sweep(int k, const Isometry3d& D) {
  auto c = std::make_shared<FusedCloud>();
  c->sweep_id = k;
  c->start_us = 5'000'000LL * k;
  c->end_us = c->start_us + 5'000'000;
  c->hot_threshold_c = 28.0f;
  c->T_world_robot_start = c->T_world_robot_end = D;
  std::mt19937 rng(100 + k);
  std::normal_distribution<double> noise(0.0, 0.004);
  auto add = [&](const Vector3d& p_true, float t) {
    const Vector3d p = D * p_true;
    const size_t i = c->size();
    c->resize(i + 1);
    for (int a = 0; a < 3; ++a) c->xyz_world[3 * i + a] = float(p[a] + noise(rng));
    c->stamps_us[i] = c->start_us;
    c->temperature_c[i] = t;
    c->flags[i] = FlagTemperature | (t >= 28.0f ? FlagHot : 0);
  };
  auto under = [](double x, double y) { return x >= kLo.x() - 0.01 && x <= kHi.x() + 0.01 && y >= kLo.y() - 0.01 && y <= kHi.y() + 0.01; };
  for (double x = 0.5; x <= 5.5; x += 0.03)
    for (double y = -0.5; y <= 3.0; y += 0.03)
      if (!under(x, y)) add({x, y, 0.0}, 19.5f);
  const double s = 0.025;
  for (double x = kLo.x(); x <= kHi.x() + 1e-9; x += s)
    for (double y = kLo.y(); y <= kHi.y() + 1e-9; y += s) add({x, y, kHi.z()}, 33.0f);
  for (double x = kLo.x(); x <= kHi.x() + 1e-9; x += s)
    for (double z = 0.04; z <= kHi.z() + 1e-9; z += s) {
      add({x, kLo.y(), z}, 33.0f);
      add({x, kHi.y(), z}, 33.0f);
    }
  for (double y = kLo.y(); y <= kHi.y() + 1e-9; y += s)
    for (double z = 0.04; z <= kHi.z() + 1e-9; z += s) {
      add({kLo.x(), y, z}, 33.0f);
      add({kHi.x(), y, z}, 33.0f);
    }
  return c;
}

// The drift: none for sweeps 0..3, then 0.35 m, -0.10 m and 0.03 rad of yaw (odometry <- true).
Isometry3d drift(int k) { return k < 4 ? Isometry3d::Identity() : rc::geometry::fromXyzRpy(0.35, -0.10, 0.0, 0.0, 0.0, 0.03); }

struct Drifted {
  std::vector<std::shared_ptr<const FusedCloud>> sweeps;
  std::vector<SweepPlacement> placements;  // the mapper's poses: odometry D_k, corrected identity
};
Drifted run() {
  Drifted r;
  for (int k = 0; k < 8; ++k) {
    r.sweeps.push_back(sweep(k, drift(k)));
    // The robot's odometry pose at the sweep, and the mapper's pose of it that undoes the drift.
    const Isometry3d T_true = rc::geometry::fromXyzRpy(0.2 * k, 0.0, 0.0, 0.0, 0.0, 0.1 * k);
    r.placements.push_back({r.sweeps.back()->start_us, drift(k) * T_true, T_true});
  }
  return r;
}

}  // namespace

TEST(VictimsPlaced, EverySweepsOwnCorrectionRecoversTheTrueCentre) {
  const Drifted r = run();
  size_t unmatched = 99;
  const auto C = mapCorrections(r.sweeps, r.placements, &unmatched);
  EXPECT_EQ(unmatched, 0u);
  ASSERT_EQ(C.size(), 8u);
  for (int k = 0; k < 8; ++k) EXPECT_LT((C[size_t(k)].matrix() - drift(k).inverse().matrix()).norm(), 1e-9) << k;
  const VictimTrackerConfig cfg;  // the shipped configuration
  const auto placed = trackVictimsPlaced(r.sweeps, C, cfg);
  ASSERT_EQ(placed.size(), 1u);
  const auto& v = placed[0];
  EXPECT_NEAR(v.centroid.x(), kCentre.x(), 0.03);
  EXPECT_NEAR(v.centroid.y(), kCentre.y(), 0.03);
  EXPECT_NEAR(v.centroid.z(), kCentre.z(), 0.02);
  EXPECT_NEAR(v.length_m, 1.7, 0.05);
  EXPECT_EQ(v.seen_stamps_us.size(), 8u);
  {  // Seen in 8 sweeps: confirmed with min_sightings 8; with 9 it is a candidate, written apart.
    VictimTrackerConfig k = cfg;
    std::vector<TrackedVictim> cand{TrackedVictim{}};
    k.min_sightings = 8;
    EXPECT_EQ(trackVictimsPlaced(r.sweeps, C, k, &cand).size(), 1u);
    EXPECT_TRUE(cand.empty());
    k.min_sightings = 9;
    EXPECT_TRUE(trackVictimsPlaced(r.sweeps, C, k, &cand).empty());
    ASSERT_EQ(cand.size(), 1u);
    EXPECT_FALSE(cand[0].confirmed);
    EXPECT_LT((cand[0].centroid - v.centroid).norm(), 1e-12);
  }
  {  // `v` is refined (shipped on). The window already holds all 8 sweeps, so the detection over
     // all of them is the pass's own and does not trim it: without the refinement the placed
     // victim is the same (the trimming case: RefineTakesTheOneDetectionThatShares... in
     // test_victim_tracker.cpp).
    ASSERT_TRUE(cfg.refine_from_all_sightings);
    VictimTrackerConfig k = cfg;
    k.refine_from_all_sightings = false;
    const auto pass = trackVictimsPlaced(r.sweeps, C, k);
    ASSERT_EQ(pass.size(), 1u);
    EXPECT_EQ(pass[0].id, v.id);
    EXPECT_EQ(pass[0].seen_stamps_us, v.seen_stamps_us);
    EXPECT_LT((pass[0].centroid - v.centroid).norm(), 1e-9);
    EXPECT_EQ(pass[0].length_m, v.length_m);
  }

  // The former placement: the live tracker in the odometry frame (two copies of the body 0.36 m
  // apart, smeared into one estimate), moved by the one correction of its median sweep (4).
  VictimTracker live(cfg);
  for (const auto& s : r.sweeps) {
    const auto step = live.prepare(*s, {live.evidence().begin(), live.evidence().end()});
    live.apply(step, *s);
  }
  ASSERT_FALSE(live.victims().empty());
  double best = 1e9;
  for (const auto& w : live.victims()) {
    const int64_t med = w.seen_stamps_us[w.seen_stamps_us.size() / 2];
    const Vector3d p = C[size_t(med / 5'000'000)] * w.centroid;
    best = std::min(best, (p - kCentre).norm());
  }
  EXPECT_GT(best, 0.10) << "one shared correction misplaces the evidence of the sweeps it does not fit";
}

TEST(VictimsPlaced, IdentityCorrectionsGiveTheLiveTrackersVictims) {
  const Drifted r = run();
  const VictimTrackerConfig cfg;
  VictimTracker live(cfg);
  for (const auto& s : r.sweeps) {
    const auto step = live.prepare(*s, {live.evidence().begin(), live.evidence().end()});
    live.apply(step, *s);
  }
  const auto same = trackVictimsPlaced(r.sweeps, std::vector<Isometry3d>(r.sweeps.size(), Isometry3d::Identity()), cfg);
  ASSERT_EQ(same.size(), live.victims().size());
  for (size_t i = 0; i < same.size(); ++i) {
    EXPECT_EQ(same[i].id, live.victims()[i].id);
    EXPECT_LT((same[i].centroid - live.victims()[i].centroid).norm(), 1e-12);
    EXPECT_EQ(same[i].seen_stamps_us, live.victims()[i].seen_stamps_us);
  }
}

TEST(VictimsPlaced, ASweepWithoutAPoseTakesTheNearestInTime) {
  const Drifted r = run();
  // The mapper has no pose for sweeps 3 and 4 (dropped): 3 takes 2's (5 s away, the tie to 5 goes
  // to the earlier), 4 takes 5's (nearer).
  std::vector<SweepPlacement> some;
  for (size_t k = 0; k < r.placements.size(); ++k)
    if (k != 3 && k != 4) some.push_back(r.placements[k]);
  size_t unmatched = 0;
  const auto C = mapCorrections(r.sweeps, some, &unmatched);
  EXPECT_EQ(unmatched, 2u);
  EXPECT_LT((C[3].matrix() - drift(2).inverse().matrix()).norm(), 1e-9);
  EXPECT_LT((C[4].matrix() - drift(5).inverse().matrix()).norm(), 1e-9);
  // A sweep after the last pose takes the last.
  auto late = std::make_shared<FusedCloud>();
  late->start_us = 1'000'000'000;
  EXPECT_LT((mapCorrections({late}, some)[0].matrix() - drift(7).inverse().matrix()).norm(), 1e-9);
}

TEST(VictimsPlaced, BadInputIsRefused) {
  const Drifted r = run();
  EXPECT_THROW(mapCorrections(r.sweeps, {}), InvalidInput);
  EXPECT_TRUE(mapCorrections({}, {}).empty());
  auto bad = r.placements;
  bad[2].T_world_robot.linear() *= 1.01;  // not a rotation
  EXPECT_THROW(mapCorrections(r.sweeps, bad), InvalidInput);
  bad = r.placements;
  bad[1].T_world_robot_odometry.translation().x() = NAN;
  EXPECT_THROW(mapCorrections(r.sweeps, bad), InvalidInput);
  EXPECT_THROW(mapCorrections({nullptr}, r.placements), InvalidInput);
  const VictimTrackerConfig cfg;
  EXPECT_THROW(trackVictimsPlaced(r.sweeps, {Isometry3d::Identity()}, cfg), InvalidInput);
  std::vector<Isometry3d> C(r.sweeps.size(), Isometry3d::Identity());
  C[0].linear() = Eigen::Vector3d(1, 1, -1).asDiagonal().toDenseMatrix();  // a reflection
  EXPECT_THROW(trackVictimsPlaced(r.sweeps, C, cfg), InvalidInput);
}
