// VictimTracker: victims across sweeps. The detections are given (VictimTracker::Step), so the
// known answers are those of the merging rules themselves: point-weighted centroids, union boxes,
// ids kept within merge_m, parts of one human-sized body joined by their gap. The tracking rules'
// tests look at every tracked victim (tracked()); which of them are reported (victims(): seen in
// min_sightings sweeps) is ACandidateIsReportedOnceSeenInEnoughSweepsAndStaysReported's.
#include <gtest/gtest.h>
#include <rc/fusion/victim_tracker.hpp>

#include <cmath>
#include <functional>

using namespace rc::fusion;
using Eigen::Vector3d;

namespace {

Victim detection(const Vector3d& centre, const Vector3d& half, int points, float peak, float mean) {
  Victim v;
  v.centre_world = v.centroid_world = centre;
  v.body_min = centre - half;
  v.body_max = centre + half;
  v.points = points;
  v.peak_c = peak;
  v.mean_c = mean;
  return v;
}

FusedCloud sweepAt(int64_t start_us) {
  FusedCloud c;
  c.start_us = start_us;
  c.end_us = start_us + 10'000'000;
  return c;
}

// The evidence a sweep added: one hot point at (x, 0, 0), or none (x NaN).
std::shared_ptr<const FusedCloud> hotEvidence(int64_t start, double x) {
  auto c = std::make_shared<FusedCloud>(sweepAt(start));
  if (std::isfinite(x)) {
    c->resize(1);
    c->xyz_world[0] = float(x);
    c->xyz_world[1] = c->xyz_world[2] = 0.f;
    c->temperature_c[0] = 33.f;
    c->flags[0] = FlagTemperature | FlagHot;
  }
  return c;
}

// An evidence-mode tracker fed one sweep at a time, its window the last evidence_sweeps sweeps.
struct Fed {
  explicit Fed(const VictimTrackerConfig& c) : cfg(c), t(c) {}
  void step(int64_t start, double hot_x, std::vector<Victim> found) {
    win.push_back(hotEvidence(start, hot_x));
    if (win.size() > cfg.evidence_sweeps) win.erase(win.begin());
    t.apply({std::move(found), win}, sweepAt(start));
  }
  VictimTrackerConfig cfg;
  VictimTracker t;
  std::vector<std::shared_ptr<const FusedCloud>> win;
};

VictimTrackerConfig perSweep() {
  VictimTrackerConfig c;
  c.evidence_sweeps = 0;  // per-sweep detections merged by distance and gap
  return c;
}

}  // namespace

TEST(VictimTracker, PerSweepDetectionsMergeByDistanceWithPointWeights) {
  VictimTracker t(perSweep());
  ASSERT_FALSE(t.accumulatesEvidence());
  const Vector3d half(0.2, 0.2, 0.1);
  t.apply({{detection({1, 0, 0}, half, 30, 34.f, 32.f)}, {}}, sweepAt(0));
  t.apply({{detection({1.3, 0, 0}, half, 90, 36.f, 33.f), detection({6, 0, 0}, half, 40, 35.f, 31.f)}, {}},
          sweepAt(10'000'000));
  const auto& v = t.tracked();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].id, 0);
  // (30 * 1.0 + 90 * 1.3) / 120 = 1.225; means weighted the same way: (30*32 + 90*33) / 120 = 32.75.
  EXPECT_NEAR(v[0].centroid.x(), 1.225, 1e-12);
  EXPECT_NEAR(v[0].mean_c, 32.75f, 1e-5);
  EXPECT_EQ(v[0].peak_c, 36.f);
  EXPECT_EQ(v[0].points, 120);
  EXPECT_NEAR(v[0].min.x(), 0.8, 1e-12);
  EXPECT_NEAR(v[0].max.x(), 1.5, 1e-12);
  EXPECT_EQ(v[0].seen_stamps_us, (std::vector<int64_t>{0, 10'000'000}));
  EXPECT_EQ(v[1].id, 1);
  EXPECT_EQ(v[1].seen_stamps_us, (std::vector<int64_t>{10'000'000}));
}

TEST(VictimTracker, PartsOfOneBodyJoinByGapOnlyWhileHumanSized) {
  VictimTrackerConfig cfg = perSweep();
  cfg.merge_m = 0.3;
  cfg.gap_m = 0.2;
  VictimTracker t(cfg);
  const double max_extent = cfg.detection.max_extent_m;
  // Torso and legs: centres 0.8 m apart (beyond merge_m), boxes 0.1 m apart (within gap_m), together
  // 0.4 + 0.1 + 0.5 = 1.0 m long, within max_extent_m: one body.
  ASSERT_LT(1.0, max_extent);
  t.apply({{detection({0.2, 0, 0.1}, {0.2, 0.15, 0.1}, 50, 35.f, 33.f)}, {}}, sweepAt(0));
  t.apply({{detection({0.85, 0, 0.1}, {0.25, 0.15, 0.1}, 50, 34.f, 32.f)}, {}}, sweepAt(1));
  ASSERT_EQ(t.tracked().size(), 1u);
  EXPECT_NEAR(t.tracked()[0].min.x(), 0.0, 1e-12);
  EXPECT_NEAR(t.tracked()[0].max.x(), 1.1, 1e-12);
  // A part that would make the body longer than max_extent_m stays a victim of its own.
  const double far_lo = 1.1 + 0.1, far_hi = max_extent + 0.2;
  t.apply({{detection({(far_lo + far_hi) / 2, 0, 0.1}, {(far_hi - far_lo) / 2, 0.15, 0.1}, 50, 34.f, 32.f)}, {}}, sweepAt(2));
  EXPECT_EQ(t.tracked().size(), 2u);
}

TEST(VictimTracker, AGrownVictimFoldsInTheOneItNowTouches) {
  VictimTrackerConfig cfg = perSweep();  // merge_m 0.5
  cfg.gap_m = 0;                         // distance only
  VictimTracker t(cfg);
  const Vector3d half(0.1, 0.1, 0.1);
  // A at 0 and B at 0.9: 0.9 apart, two victims.
  t.apply({{detection({0, 0, 0}, half, 10, 35.f, 33.f), detection({0.9, 0, 0}, half, 10, 36.f, 33.f)}, {}}, sweepAt(0));
  ASSERT_EQ(t.tracked().size(), 2u);
  // A heavy detection at 0.42 (0.42 from A, 0.48 from B) joins the nearer, A, whose centroid moves
  // to 1000 * 0.42 / 1010 = 0.41584: now 0.48416 from B, so B is folded into A (id 0 kept):
  // centroid (420 + 10 * 0.9) / 1020, 1020 points, the union box.
  t.apply({{detection({0.42, 0, 0}, half, 1000, 37.f, 34.f)}, {}}, sweepAt(1));
  ASSERT_EQ(t.tracked().size(), 1u);
  const TrackedVictim v = t.tracked()[0];
  EXPECT_EQ(v.id, 0);
  EXPECT_EQ(v.points, 1020);
  EXPECT_NEAR(v.centroid.x(), (420.0 + 9.0) / 1020.0, 1e-12);
  EXPECT_NEAR(v.min.x(), -0.1, 1e-12);
  EXPECT_NEAR(v.max.x(), 1.0, 1e-12);
  EXPECT_EQ(v.peak_c, 37.f);
  EXPECT_EQ(v.seen_stamps_us, (std::vector<int64_t>{0, 1}));
  // Ids are not reused: the next new victim is 2.
  t.apply({{detection({5, 0, 0}, half, 10, 35.f, 33.f)}, {}}, sweepAt(2));
  ASSERT_EQ(t.tracked().size(), 2u);
  EXPECT_EQ(t.tracked()[1].id, 2);
}

TEST(VictimTracker, EvidenceModeKeepsIdsWithinMergeDistanceAndOldVictims) {
  VictimTrackerConfig cfg;
  cfg.evidence_sweeps = 4;
  VictimTracker t(cfg);
  ASSERT_TRUE(t.accumulatesEvidence());
  const Vector3d half(0.3, 0.2, 0.1);
  auto ev = [](int64_t start) { return std::make_shared<const FusedCloud>(sweepAt(start)); };
  auto seen = [&](Victim v, std::vector<int64_t> s) {
    v.seen_stamps_us = std::move(s);
    return v;
  };
  // Window of sweeps starting at 0: victims A (at x 0) and B (at x 3).
  t.apply({{seen(detection({0, 0, 0}, half, 40, 35.f, 33.f), {0}), seen(detection({3, 0, 0}, half, 40, 35.f, 33.f), {0})},
           {ev(0)}},
          sweepAt(0));
  ASSERT_EQ(t.tracked().size(), 2u);
  // The window moves to start at 20 s; A is re-estimated 0.3 m away (keeps id 0, its sighting at 0
  // is kept); B is not detected but was seen only before the window: kept as it was; C is new.
  t.apply({{seen(detection({0.3, 0, 0}, half, 60, 36.f, 33.f), {20'000'000}), seen(detection({9, 0, 0}, half, 40, 35.f, 33.f), {20'000'000})},
           {ev(20'000'000)}},
          sweepAt(20'000'000));
  const auto& v = t.tracked();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].id, 0);
  EXPECT_NEAR(v[0].centroid.x(), 0.3, 1e-12);
  EXPECT_EQ(v[0].seen_stamps_us, (std::vector<int64_t>{0, 20'000'000}));
  EXPECT_EQ(v[1].id, 1);
  EXPECT_NEAR(v[1].centroid.x(), 3.0, 1e-12);
  EXPECT_EQ(v[2].id, 2);
  ASSERT_EQ(t.evidence().size(), 1u);
  EXPECT_EQ(t.evidence().front()->start_us, 20'000'000);
}

TEST(VictimTracker, AnEstimateFromMoreSightingsIsNotReplacedByOneFromFewer) {
  // Evidence mode, window of 4 sweeps. The detections are given; what the tracker decides is
  // whether the newest sweep brought hot points to a victim (its stamp among the detection's
  // seen_stamps_us).
  VictimTrackerConfig cfg;
  cfg.evidence_sweeps = 4;
  Fed fed(cfg);
  const VictimTracker& t = fed.t;
  const Vector3d half(0.8, 0.25, 0.1);
  auto seen = [&](Victim v, std::vector<int64_t> s) {
    v.seen_stamps_us = std::move(s);
    return v;
  };
  auto step = [&](int64_t start, double hot_x, std::vector<Victim> found) { fed.step(start, hot_x, std::move(found)); };
  step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
  // Sweep 10 s saw it again: the detection over both sweeps replaces the estimate.
  step(10'000'000, 1.0, {seen(detection({1.05, 0, 0}, half, 80, 35.f, 33.f), {0, 10'000'000})});
  ASSERT_EQ(t.tracked().size(), 1u);
  EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.05, 1e-12);
  // Sweep 20 s holds a hot thing at x = 6 only; the window's detection of the victim lacks the
  // 20 s sighting (a part seen at 10 s alone, say, 0.35 m off): the estimate from 0 and 10 s stays.
  step(20'000'000, 6.0,
       {seen(detection({1.4, 0, 0}, half, 30, 35.f, 33.f), {10'000'000}), seen(detection({6, 0, 0}, half, 40, 35.f, 33.f), {20'000'000})});
  ASSERT_EQ(t.tracked().size(), 2u);
  EXPECT_EQ(t.tracked()[0].id, 0);
  EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.05, 1e-12);
  EXPECT_EQ(t.tracked()[0].points, 80);
  EXPECT_NEAR(t.tracked()[1].centroid.x(), 6.0, 1e-12);
  // Sweep 30 s (a hot point at x = 9): the victim's detection still lacks the newest sweep: it
  // stays as estimated from 0 and 10 s.
  step(30'000'000, 9.0,
       {seen(detection({1.4, 0, 0}, half, 30, 35.f, 33.f), {10'000'000}), seen(detection({6, 0, 0}, half, 40, 35.f, 33.f), {20'000'000})});
  ASSERT_EQ(t.tracked().size(), 2u);
  EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.05, 1e-12);
  // Sweep 40 s (a hot point at x = 9 only): not detected any more while its 10 s sighting is
  // still in the window. The newest sweep brought nothing near it (the window only lost its 0 s
  // sighting): it stays as estimated (keep_until_seen_again).
  step(40'000'000, 9.0, {seen(detection({6, 0, 0}, half, 40, 35.f, 33.f), {20'000'000})});
  ASSERT_EQ(t.tracked().size(), 2u);
  EXPECT_EQ(t.tracked()[0].id, 0);
  EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.05, 1e-12);
  EXPECT_EQ(t.tracked()[0].points, 80);
  {  // The same victim, and a sweep at 20 s that saw hot points by its box again (x = 1.9: within
     // merge_m of its end at 1.85) while the window gives no victim there: dropped (a flickering
     // warm thing is no victim). A 20 s sweep with its hot point far away keeps it; without
     // keep_until_seen_again that one drops it too.
    auto run = [&](bool keep, double hot_x) {
      VictimTrackerConfig c = cfg;
      c.keep_until_seen_again = keep;
      Fed k(c);
      k.step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
      k.step(10'000'000, 1.0, {seen(detection({1.05, 0, 0}, half, 80, 35.f, 33.f), {0, 10'000'000})});
      k.step(20'000'000, hot_x, {});
      return k.t.tracked().size();
    };
    EXPECT_EQ(run(true, 1.9), 0u);
    EXPECT_EQ(run(true, 9.0), 1u);
    EXPECT_EQ(run(false, 9.0), 0u);
  }
  // Without the rule the detection from fewer sightings replaces the estimate.
  VictimTrackerConfig off = cfg;
  off.hold_without_new_sighting = false;
  Fed o(off);
  o.step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
  o.step(10'000'000, 1.0, {seen(detection({1.05, 0, 0}, half, 80, 35.f, 33.f), {0, 10'000'000})});
  o.step(20'000'000, 6.0, {seen(detection({1.4, 0, 0}, half, 30, 35.f, 33.f), {10'000'000})});
  ASSERT_EQ(o.t.tracked().size(), 1u);
  EXPECT_NEAR(o.t.tracked()[0].centroid.x(), 1.4, 1e-12);
}

TEST(VictimTracker, TheSameSightingsEstimatedFartherThanMergeAreTheSameVictim) {
  // Evidence mode. A window with more points around the same hot points (a later sweep's evidence
  // near them) estimates their body 0.7 m away, more than merge_m (reported building 9: the same
  // 352 hot points and stamps estimated by two windows 0.63 m apart). The detection shares the tracked victim's
  // sighting and overlaps its box: it is that victim, not a second one beside it.
  VictimTrackerConfig cfg;
  cfg.evidence_sweeps = 4;
  const Vector3d half(0.8, 0.25, 0.1);
  auto seen = [&](Victim v, std::vector<int64_t> s) {
    v.seen_stamps_us = std::move(s);
    return v;
  };
  // Sweep 0 sees the victim at x = 1.0; sweep 10 s brings hot points at `hot_x`, and the window's
  // detections are `second`.
  auto run = [&](bool shared, double hot_x, std::vector<Victim> second) {
    VictimTrackerConfig c = cfg;
    c.match_shared_sightings = shared;
    Fed t(c);
    t.step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
    t.step(10'000'000, hot_x, std::move(second));
    return t.t.tracked();
  };
  // The newest sweep saw hot points elsewhere (x = 9); the same 0 s sighting is estimated at 1.7,
  // and a second body seen at 0 s too lies at 3.5 (its box does not overlap the victim's).
  const std::vector<Victim> moved{seen(detection({1.7, 0, 0}, half, 40, 35.f, 33.f), {0}),
                                  seen(detection({3.5, 0, 0}, half, 40, 35.f, 33.f), {0})};
  auto v = run(true, 9.0, moved);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].id, 0);
  EXPECT_NEAR(v[0].centroid.x(), 1.0, 1e-12);  // no newer sighting: the estimate stays (hold rule)
  EXPECT_EQ(v[1].id, 1);
  EXPECT_NEAR(v[1].centroid.x(), 3.5, 1e-12);
  // Without the rule: a new victim at 1.7 beside the kept one at 1.0 (keep_until_seen_again).
  v = run(false, 9.0, moved);
  ASSERT_EQ(v.size(), 3u);
  EXPECT_NEAR(v[0].centroid.x(), 1.0, 1e-12);
  EXPECT_NEAR(v[1].centroid.x(), 1.7, 1e-12);
  // The newest sweep saw it again (hot at 1.7, its detection holds both sightings): the estimate
  // moves to 1.7 and keeps id 0; without the rule it gets a new id.
  const std::vector<Victim> again{seen(detection({1.7, 0, 0}, half, 80, 35.f, 33.f), {0, 10'000'000})};
  v = run(true, 1.7, again);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].id, 0);
  EXPECT_NEAR(v[0].centroid.x(), 1.7, 1e-12);
  v = run(false, 1.7, again);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].id, 1);
}

TEST(VictimTracker, ACandidateIsReportedOnceSeenInEnoughSweepsAndStaysReported) {
  // Evidence mode, window of 4 sweeps, min_sightings 2: a victim seen in one sweep is a candidate
  // (tracked, not reported); the detection holding a second sighting confirms it.
  VictimTrackerConfig cfg;
  cfg.evidence_sweeps = 4;
  cfg.min_sightings = 2;
  cfg.hold_without_new_sighting = false;  // so that a detection from fewer sightings replaces the estimate
  const Vector3d half(0.8, 0.25, 0.1);
  auto seen = [&](Victim v, std::vector<int64_t> s) {
    v.seen_stamps_us = std::move(s);
    return v;
  };
  Fed fed(cfg);
  const VictimTracker& t = fed.t;
  fed.step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
  EXPECT_TRUE(t.victims().empty());
  ASSERT_EQ(t.tracked().size(), 1u);
  EXPECT_FALSE(t.tracked()[0].confirmed);
  fed.step(10'000'000, 1.0, {seen(detection({1.05, 0, 0}, half, 80, 35.f, 33.f), {0, 10'000'000})});
  ASSERT_EQ(t.victims().size(), 1u);
  EXPECT_EQ(t.victims()[0].id, 0);
  EXPECT_TRUE(t.victims()[0].confirmed);
  // Sweep 20 s: the victim's detection holds its 20 s sighting only (it replaces the estimate: one
  // sighting now); it stays reported. A second warm thing at x = 6, seen once, is a candidate.
  fed.step(20'000'000, 1.1,
           {seen(detection({1.1, 0, 0}, half, 30, 35.f, 33.f), {20'000'000}), seen(detection({6, 0, 0}, half, 40, 35.f, 33.f), {20'000'000})});
  ASSERT_EQ(t.victims().size(), 1u);
  EXPECT_EQ(t.victims()[0].seen_stamps_us, (std::vector<int64_t>{20'000'000}));
  EXPECT_NEAR(t.victims()[0].centroid.x(), 1.1, 1e-12);
  ASSERT_EQ(t.tracked().size(), 2u);
  EXPECT_FALSE(t.tracked()[1].confirmed);
  // Sweep 30 s brings nothing near either: both are kept (keep_until_seen_again); the candidate
  // is still not reported.
  fed.step(30'000'000, 9.0, {});
  EXPECT_EQ(t.tracked().size(), 2u);
  ASSERT_EQ(t.victims().size(), 1u);
  EXPECT_EQ(t.victims()[0].id, 0);
  // The shipped 1: reported at its first sighting.
  VictimTrackerConfig one = cfg;
  one.min_sightings = 1;
  Fed f1(one);
  f1.step(0, 1.0, {seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0})});
  EXPECT_EQ(f1.t.victims().size(), 1u);
  // min_confidence: a victim whose confidence is below it is a candidate; at exactly its
  // confidence it is reported (a body estimate of human size: the shape part is not 0).
  auto body = [&]() {
    Victim v = seen(detection({1.0, 0, 0}, half, 40, 35.f, 33.f), {0});
    v.body_estimated = true;
    v.length_m = 1.6;
    v.width_m = 0.5;
    v.height_m = 0.2;
    return v;
  };
  Fed fb(one);
  fb.step(0, 1.0, {body()});
  ASSERT_EQ(fb.t.victims().size(), 1u);
  const double c = fb.t.victims()[0].confidence.value;
  ASSERT_GT(c, 0.0);
  ASSERT_LT(c, 1.0);
  for (double m : {std::nextafter(c, 1.0), c}) {
    VictimTrackerConfig k = one;
    k.min_confidence = m;
    Fed f(k);
    f.step(0, 1.0, {body()});
    EXPECT_EQ(f.t.victims().size(), m == c ? 1u : 0u) << m;
    EXPECT_EQ(f.t.tracked().size(), 1u);
  }
  // Per-sweep mode: the same rule over the merged sightings.
  VictimTrackerConfig ps = perSweep();
  ps.min_sightings = 2;
  VictimTracker p(ps);
  p.apply({{detection({1, 0, 0}, half, 30, 34.f, 32.f)}, {}}, sweepAt(0));
  EXPECT_TRUE(p.victims().empty());
  p.apply({{detection({1.2, 0, 0}, half, 30, 34.f, 32.f)}, {}}, sweepAt(10'000'000));
  ASSERT_EQ(p.victims().size(), 1u);
  EXPECT_EQ(p.victims()[0].seen_stamps_us.size(), 2u);
}

TEST(VictimTracker, RefineTakesTheOneDetectionThatSharesAVictimsSightingsAndTrimsIt) {
  // Per-sweep mode tracks two victims: A at x = 1 (seen at 0 and 10 s), B at x = 6 (seen at 10 s).
  const Vector3d half(0.5, 0.25, 0.1);
  auto tracked = [&]() {
    VictimTracker t(perSweep());
    t.apply({{detection({1, 0, 0}, half, 30, 34.f, 32.f)}, {}}, sweepAt(0));
    t.apply({{detection({1, 0, 0}, half, 30, 34.f, 32.f), detection({6, 0, 0}, half, 30, 34.f, 32.f)}, {}}, sweepAt(10'000'000));
    return t;
  };
  auto seen = [&](Victim v, std::vector<int64_t> s) {
    v.seen_stamps_us = std::move(s);
    return v;
  };
  {  // A detection over all sightings: A's body 0.3 m off and smaller, seen at 0, 10 and 20 s; one far away.
    VictimTracker t = tracked();
    Victim a = seen(detection({1.3, 0.1, 0}, {0.4, 0.2, 0.1}, 70, 35.f, 33.f), {0, 10'000'000, 20'000'000});
    a.length_m = 0.8;
    a.width_m = 0.4;  // footprint 0.32 m2, A's 1.0 x 0.5 (its joined box)
    ASSERT_NEAR(t.tracked()[0].length_m * t.tracked()[0].width_m, 0.5, 1e-12);
    Victim grown = a;  // the same detection over a footprint larger than A's: not taken
    grown.length_m = 1.6;
    grown.width_m = 0.6;
    VictimTracker g = t;
    g.refine({grown});
    EXPECT_NEAR(g.tracked()[0].centroid.x(), 1.0, 1e-12);
    t.refine({a, seen(detection({12, 0, 0}, half, 30, 34.f, 32.f), {0})});
    ASSERT_EQ(t.tracked().size(), 2u);
    const TrackedVictim A = t.tracked()[0], B = t.tracked()[1];
    EXPECT_EQ(A.id, 0);
    EXPECT_NEAR(A.centroid.x(), 1.3, 1e-12);
    EXPECT_NEAR(A.min.x(), 0.9, 1e-12);
    EXPECT_NEAR(A.max.y(), 0.3, 1e-12);
    EXPECT_EQ(A.points, 70);
    EXPECT_EQ(A.length_m, 0.8);
    EXPECT_EQ(A.seen_stamps_us, (std::vector<int64_t>{0, 10'000'000, 20'000'000}));
    EXPECT_EQ(B.id, 1);
    EXPECT_NEAR(B.centroid.x(), 6.0, 1e-12);  // nothing matched it
  }
  {  // One detection that spans both (shares their 10 s sighting, overlaps both boxes): ambiguous,
     // neither changes.
    VictimTracker t = tracked();
    t.refine({seen(detection({3.5, 0, 0}, {3.0, 0.3, 0.1}, 90, 35.f, 33.f), {10'000'000})});
    ASSERT_EQ(t.tracked().size(), 2u);
    EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.0, 1e-12);
    EXPECT_NEAR(t.tracked()[1].centroid.x(), 6.0, 1e-12);
  }
  {  // Two detections that both match A: ambiguous too. One that overlaps A but shares no sighting: no match.
    VictimTracker t = tracked();
    t.refine({seen(detection({1.1, 0, 0}, half, 30, 35.f, 33.f), {0}), seen(detection({0.9, 0, 0}, half, 30, 35.f, 33.f), {10'000'000})});
    EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.0, 1e-12);
    t.refine({seen(detection({1.2, 0, 0}, half, 30, 35.f, 33.f), {30'000'000})});
    EXPECT_NEAR(t.tracked()[0].centroid.x(), 1.0, 1e-12);
  }
}

TEST(VictimTracker, OnePlaceHoldsOnePerson) {
  // A window detects a body (A, 1.6 x 0.6 m) and apart from it a small patch (B, 0.3 x 0.3 m)
  // whose box lies inside A's (reported building 18: a cluster the detector did not join to the
  // body, seen in three of the body's sweeps). One place, one person: B is folded into A, whose
  // estimate and id stay and which takes B's sightings. C, beside A (its box reaches 0.1 m past
  // A's, more than grow_radius_m), stays a victim of its own.
  VictimTrackerConfig cfg;
  cfg.evidence_sweeps = 4;
  cfg.min_sightings = 1;
  ASSERT_TRUE(cfg.fold_contained);
  auto seen = [](Victim v, std::vector<int64_t> s, std::vector<int32_t> frames) {
    v.seen_stamps_us = std::move(s);
    v.thermal_frame_ids = std::move(frames);
    return v;
  };
  const Victim a = seen(detection({0, 0, 0.1}, {0.8, 0.3, 0.1}, 400, 35.f, 33.f), {0}, {1, 2});
  const Victim b = seen(detection({0.3, 0.1, 0.1}, {0.15, 0.15, 0.05}, 60, 33.f, 31.f), {0, 10'000'000}, {2, 7});
  const Victim c = seen(detection({1.0, 0, 0.1}, {0.3, 0.3, 0.1}, 200, 34.f, 32.f), {0}, {3});
  Fed f(cfg);
  f.step(10'000'000, 0.3, {a, b, c});
  const auto v = f.t.victims();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].id, 0);
  EXPECT_NEAR(v[0].centroid.x(), 0.0, 1e-12);
  EXPECT_EQ(v[0].points, 400);
  EXPECT_EQ(v[0].seen_stamps_us, (std::vector<int64_t>{0, 10'000'000}));
  EXPECT_EQ(v[0].thermal_frame_ids, (std::vector<int32_t>{1, 2, 7}));
  EXPECT_EQ(v[1].id, 2);
  EXPECT_NEAR(v[1].centroid.x(), 1.0, 1e-12);
  // Off: three victims.
  cfg.fold_contained = false;
  Fed g(cfg);
  g.step(10'000'000, 0.3, {a, b, c});
  EXPECT_EQ(g.t.victims().size(), 3u);
}

TEST(VictimTracker, BadConfigNamesTheField) {
  VictimTrackerConfig c;
  c.merge_m = 0;
  try {
    VictimTracker t(c);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("merge_m"), std::string::npos);
  }
  for (auto bad : {std::function<void(VictimTrackerConfig&)>([](VictimTrackerConfig& k) { k.min_sightings = 0; }),
                   std::function<void(VictimTrackerConfig&)>([](VictimTrackerConfig& k) { k.min_confidence = 1.5; })}) {
    VictimTrackerConfig k;
    bad(k);
    try {
      VictimTracker t(k);
      FAIL();
    } catch (const InvalidInput& e) {
      const std::string w = e.what();
      EXPECT_TRUE(w.find("min_sightings") != std::string::npos || w.find("min_confidence") != std::string::npos) << w;
    }
  }
}
