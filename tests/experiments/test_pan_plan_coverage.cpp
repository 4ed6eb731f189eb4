// The fast coverage estimate (tools/experiments/common/pan_plan_coverage.hpp) on the analytic box
// room (etc/scenes/test-box.scene: inner faces x -2 / 3, y -1.5 / 2, floor z -0.5, ceiling 2.5) with
// a robot standing at the origin for two sweeps: known answers of fusion's time rules.
#include "pan_plan_coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace {

const std::string kRoot = RC_SOURCE_DIR;
const std::string kScene = kRoot + "/etc/scenes/test-box.scene";
const std::string kRig = kRoot + "/etc/rigs/rotating.conf";
const std::string kStand = "version 1\nstart 0 0 0\nwait 12\n";
constexpr std::int64_t kT0 = 1'000'000;

// The reachable voxels seen: those within 12 deg of straight left of the pan axis (x 0.10 m on the
// robot: the fixed pan's view is 37.5 deg wide) and those on the right (y < -0.5 m).
struct Sides {
  long left = 0, left_seen = 0, right = 0, right_seen = 0;
};
Sides sides(const rc::experiments::CoverageEstimate& e) {
  Sides s;
  for (size_t i = 0; i < e.voxel_t.size(); ++i) {
    const int c = e.coverage.point_class[i];
    if (c == 0) continue;
    const float x = e.voxel_xyz[3 * i], y = e.voxel_xyz[3 * i + 1];
    const double az = std::atan2(y, x - 0.10);
    if (std::fabs(az - M_PI / 2) < 12 * M_PI / 180) {
      ++s.left;
      s.left_seen += c == 1;
    } else if (y < -0.5f) {
      ++s.right;
      s.right_seen += c == 1;
    }
  }
  return s;
}

// Standing still, a sweep is one chunk that sees every frame exposed while it stood; the tracking
// pan swings the whole front half during it, so every cell it could reach is seen.
TEST(PanPlanCoverage, AStandingRobotOnTheTrackingPanSeesAllItCanReach) {
  auto keys = rc::geometry::PropertiesFile::load(kRig);
  const auto table = rc::geometry::readRig(keys).actuator;
  const auto th = rc::geometry::readThermalMount(keys);
  const auto plan = rc::experiments::trackingPan(th, table.max_accel_rad_s2, 5.0);
  rc::experiments::CoverageEstimateConfig cfg;
  cfg.beam_step = 4;
  const auto e = rc::experiments::estimateCoverage(kScene, kStand, kRig, rc::experiments::trackingPanActuator(plan, th, kT0), kT0, cfg);
  EXPECT_EQ(e.sweeps, 3);  // 12 s standing + 10 s: cuts at 5, 10, 15, 20 s
  EXPECT_EQ(e.keyframes, 1);  // the second sweep starts where the first did: no keyframe
  ASSERT_GT(e.coverage.reachable_cells, 500u);
  // Cells the normals of the 3 x 3 x 3 blocks call reachable at the edges (floor, ceiling) are the
  // only ones left: a few percent.
  EXPECT_GT(e.coverage.reachable_fraction(), 0.95);
}

// A pan fixed at +90 deg looks only to the left: the right wall's reachable cells stay unseen, the
// left wall's are seen (standing: one chunk with every frame).
TEST(PanPlanCoverage, APanTurnedLeftSeesNothingOnTheRight) {
  const auto e = rc::experiments::estimateCoverage(
      kScene, kStand, kRig, [](std::int64_t) { return M_PI / 2; }, kT0, [] {
        rc::experiments::CoverageEstimateConfig c;
        c.beam_step = 4;
        return c;
      }());
  const Sides s = sides(e);
  ASSERT_GT(s.left, 100);
  ASSERT_GT(s.right, 100);
  EXPECT_EQ(s.right_seen, 0);
  EXPECT_GT(double(s.left_seen) / double(s.left), 0.9);
}

TEST(PanPlanCoverage, BadConfigNamesTheField) {
  rc::experiments::CoverageEstimateConfig c;
  c.beam_step = 0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("beam_step"), std::string::npos);
  }
}

}  // namespace
