// The shipped etc/scenes/*.path files on their scenes: they parse, finish, reach their waypoints,
// hold still while scanning, keep the body clear of obstacles, have the scans and turns they
// promise; and the board run against the thermography paper's figures.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/odometry.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <string>
#include <vector>

namespace {

using rc::sim::Path;
using rc::sim::PathCommandKind;
using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::Scene;
using rc::sim::Terrain;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
const std::string kScenes = RC_SCENES_DIR;

RobotConfig robotNamed(const std::string& name) {
  if (name == "kenaf") return RobotConfig::kenaf();
  if (name == "robex") return RobotConfig::robex();
  throw std::runtime_error("unknown robot preset '" + name + "'");
}

struct PathRun {
  Path path;
  std::shared_ptr<const Scene> scene;
  std::unique_ptr<RobotSim> robot;
  std::int64_t end_us = 0;
};

PathRun runPath(const std::string& file) {
  PathRun r;
  r.path = Path::load(kScenes + "/" + file);
  r.scene = std::make_shared<const Scene>(Scene::load(kScenes + "/" + r.path.scene + ".scene"));
  RobotConfig c = robotNamed(r.path.robot);
  c.history_s = 3600;
  r.robot =
      std::make_unique<RobotSim>(RobotSim::fromPath(c, Terrain::fromScene(r.scene), r.path, 0));
  const auto done = r.robot->runPath(3'600'000'000);
  if (!done) throw std::runtime_error(file + " did not finish within an hour");
  r.end_us = *done;
  return r;
}

TEST(ScenePaths, EveryShippedPathNamesASceneAndARobot) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kScenes)) {
    if (e.path().extension() != ".path") continue;
    ++n;
    const Path p = Path::load(e.path().string());
    EXPECT_TRUE(std::filesystem::exists(kScenes + "/" + p.scene + ".scene")) << e.path();
    EXPECT_NO_THROW(robotNamed(p.robot)) << e.path();
    EXPECT_GT(p.scanCount(), 0) << e.path();
  }
  EXPECT_GE(n, 7);
}

// Obstacle clearance of the body: a grid over the footprint (5 cm) at two heights above what the
// base can climb, in the robot's frame (so it tilts with it); nothing may come within 2 cm.
double worstClearance(const PathRun& r, std::string* where) {
  const RobotConfig& c = r.robot->config();
  const auto& o = c.outline;
  const double x0 = o.rear_m - o.rear_ramp_length_m * std::cos(o.rear_ramp_angle_rad);
  const double x1 = o.front_m + o.front_ramp_length_m * std::cos(o.front_ramp_angle_rad);
  const double half = 0.5 * c.axis_length_m + (c.kind == rc::sim::BaseKind::Tracked ? 0.05 : 0.03);
  std::vector<Eigen::Vector3d> body;
  for (double z : {c.probe_height_m + 0.03, 0.30})
    for (double x = x0; x <= x1 + 1e-9; x += (x1 - x0) / std::ceil((x1 - x0) / 0.05))
      for (double y = -half; y <= half + 1e-9; y += 2 * half / std::ceil(2 * half / 0.05))
        body.emplace_back(x, y, z);
  double worst = 1e9;
  for (std::int64_t t = 0; t <= r.end_us; t += 250'000) {
    const Eigen::Isometry3d T = r.robot->T_world_robot(t);
    for (const auto& b : body) {
      const Eigen::Vector3d p = T * b;
      const double d = r.scene->distanceToSurface(p);
      if (d < worst) {
        worst = d;
        if (where)
          *where = "t " + std::to_string(t * 1e-6) + " s at (" + std::to_string(p.x()) + ", " +
                   std::to_string(p.y()) + ", " + std::to_string(p.z()) + ")";
      }
    }
  }
  return worst;
}

struct Expect {
  const char* file;
  int scans;
};

class ShippedPath : public ::testing::TestWithParam<Expect> {};

TEST_P(ShippedPath, FinishesClearOfObstaclesReachingWaypointsAndHoldingStillToScan) {
  const Expect e = GetParam();
  const PathRun r = runPath(e.file);
  const auto& marks = r.robot->scanMarks();
  ASSERT_EQ(static_cast<int>(marks.size()), e.scans);
  std::string where;
  EXPECT_GE(worstClearance(r, &where), 0.02) << e.file << ": " << where;

  // Each scan that is followed by `wait`: the base stands still for the wait; each scan that
  // follows a waypoint: the base is on that waypoint.
  const auto& cmds = r.path.commands;
  int k = 0;
  for (std::size_t i = 0; i < cmds.size(); ++i) {
    if (cmds[i].kind != PathCommandKind::Scan) continue;
    const std::int64_t t = marks[k++].stamp_us;
    const Eigen::Isometry3d T = r.robot->T_world_robot(t);
    if (i + 1 < cmds.size() && cmds[i + 1].kind == PathCommandKind::Wait) {
      const std::int64_t t1 = t + static_cast<std::int64_t>(cmds[i + 1].duration_s * 1e6);
      const Eigen::Isometry3d U = r.robot->T_world_robot(t1);
      EXPECT_LT((U.translation() - T.translation()).norm(), 1e-3) << e.file << " " << cmds[i].label;
      EXPECT_LT(rc::geometry::rotationAngle(T, U), 1e-3) << e.file << " " << cmds[i].label;
      // (The step starting at t1 belongs to the next command.)
      EXPECT_LT(r.robot->stateAt(t1 - r.robot->config().step_us).v_world_m_s.norm(), 1e-6)
          << e.file << " " << cmds[i].label;
    }
    if (i > 0 && cmds[i - 1].kind == PathCommandKind::Waypoint) {
      const Eigen::Vector2d goal(cmds[i - 1].x_m, cmds[i - 1].y_m);
      EXPECT_LT((T.translation().head<2>() - goal).norm(), 2e-3) << e.file << " " << cmds[i].label;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, ShippedPath,
                         ::testing::Values(Expect{"board.path", 6}, Expect{"corridor.path", 12},
                                           Expect{"wide-area.path", 10},
                                           Expect{"lab-room-24.path", 24},
                                           Expect{"lab-room-31.path", 31},
                                           Expect{"novelty-empty.path", 3},
                                           Expect{"novelty-box.path", 3},
                                           Expect{"demo-wide-area.path", 1}),
                         [](const ::testing::TestParamInfo<Expect>& info) {
                           std::string n = info.param.file;
                           n = n.substr(0, n.find('.'));
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// Heading change between consecutive scans (unwrapped: what registration has to recover).
std::vector<double> turnsBetweenScans(const PathRun& r) {
  std::vector<double> out;
  const auto& m = r.robot->scanMarks();
  for (std::size_t i = 1; i < m.size(); ++i)
    out.push_back(std::abs(r.robot->stateAt(m[i].stamp_us).yaw_rad -
                           r.robot->stateAt(m[i - 1].stamp_us).yaw_rad));
  return out;
}

TEST(ScenePaths, LabRoomRunsHaveSmallAndLargeTurnsBetweenScans) {
  const PathRun a = runPath("lab-room-24.path");
  const auto ta = turnsBetweenScans(a);
  // The file turns by at most 0.189 rad between waypoints; steering on the way adds < 1e-3.
  EXPECT_LE(*std::max_element(ta.begin(), ta.end()), 0.2);
  EXPECT_GT(*std::max_element(ta.begin(), ta.end()), 0.15);  // small, but not trivially so
  const auto& ma = a.robot->scanMarks();
  // A to B: 3.6 m along x, 1.1 m across.
  const Eigen::Vector3d ab = a.robot->T_world_robot(ma.back().stamp_us).translation() -
                             a.robot->T_world_robot(ma.front().stamp_us).translation();
  EXPECT_NEAR(ab.x(), 3.6, 2e-3);
  EXPECT_NEAR(ab.y(), -1.1, 2e-3);
  const PathRun b = runPath("lab-room-31.path");
  const auto tb = turnsBetweenScans(b);
  EXPECT_GT(*std::max_element(tb.begin(), tb.end()), 1.0);
}

TEST(ScenePaths, NoveltyRunsStopAtTheSamePosesInBothScenes) {
  const PathRun a = runPath("novelty-empty.path"), b = runPath("novelty-box.path");
  ASSERT_EQ(a.robot->scanMarks().size(), b.robot->scanMarks().size());
  for (std::size_t i = 0; i < a.robot->scanMarks().size(); ++i) {
    const auto Ta = a.robot->T_world_robot(a.robot->scanMarks()[i].stamp_us);
    const auto Tb = b.robot->T_world_robot(b.robot->scanMarks()[i].stamp_us);
    EXPECT_LT((Ta.translation() - Tb.translation()).norm(), 1e-9);
    EXPECT_LT(rc::geometry::rotationAngle(Ta, Tb), 1e-9);
  }
}

// The thermography paper: during one 10 s scan at 4.3 cm/s, climbing the block, the robot moved
// about (+164 mm, +4 mm, +15 mm, -0.4 deg, +16.7 deg, +0.5 deg) (x y z roll pitch yaw; the
// paper's pitch is nose-up positive, ours nose-up negative). Our scan `climb1` is that scan.
TEST(ScenePaths, BoardClimbScanMovesAsInThePaper) {
  const PathRun r = runPath("board.path");
  const auto& m = r.robot->scanMarks();
  ASSERT_EQ(m[0].label, "climb1");
  const std::int64_t t0 = m[0].stamp_us, t1 = t0 + 10'000'000;
  const auto a = rc::geometry::toXyzRpy(r.robot->T_world_robot(t0));
  const auto b = rc::geometry::toXyzRpy(r.robot->T_world_robot(t1));
  const double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
  const double droll = b[3] - a[3], dpitch_up = -(b[4] - a[4]), dyaw = b[5] - a[5];
  RecordProperty("dx_mm", std::to_string(dx * 1e3));
  RecordProperty("dz_mm", std::to_string(dz * 1e3));
  RecordProperty("dpitch_up_deg", std::to_string(dpitch_up / kDeg));
  // Pitch: the front mounts the 0.15 m block over the scan, to asin(0.15 / 0.52) = 16.8 deg.
  EXPECT_NEAR(dpitch_up, 16.7 * kDeg, 1.0 * kDeg);
  // Forward motion: the tracks run 430 mm; slipping on the edge (edge_traction 0.4, fitted to
  // this figure), the base advances ~170 mm.
  EXPECT_NEAR(dx, 0.164, 0.03);
  // The paper's small lateral, roll and yaw changes are noise; the simulated block is square on.
  EXPECT_NEAR(dy, 0.0, 0.01);
  EXPECT_NEAR(droll, 0.0, 1.0 * kDeg);
  EXPECT_NEAR(dyaw, 0.0, 1.0 * kDeg);
  // Height: the origin (mid contact base) rises (L/2) sin(pitch) = 75 mm as the base pivots on
  // its rear contact; the paper's +15 mm is what odometry integrating along the heading gives,
  // checked below with the gyro-based 3D odometry (noise off) over the same scan.
  EXPECT_NEAR(dz, 0.26 * std::sin(16.7 * kDeg), 0.01);
  rc::sim::Gyro3DOdometryConfig cfg;
  cfg.tracks = rc::sim::WheelEncoderConfig::typicalFor(r.robot->config()).withoutNoise();
  cfg.gyro = rc::sim::GyroConfig{}.withoutNoise();
  rc::sim::Gyro3DOdometrySim odo(cfg, r.robot->stateAt(t0), r.robot->T_world_robot(t0));
  for (std::int64_t t = t0 + cfg.gyro.periodUs(); t <= t1; t += cfg.gyro.periodUs())
    odo.update(r.robot->stateAt(t));
  const auto o = rc::geometry::toXyzRpy(odo.last().T_odom_robot);
  RecordProperty("odometry_dx_mm", std::to_string((o[0] - a[0]) * 1e3));
  RecordProperty("odometry_dz_mm", std::to_string((o[2] - a[2]) * 1e3));
  EXPECT_NEAR(-(o[4] - a[4]), dpitch_up, 1e-6);  // the gyro gets the pitch exactly
  // Integrating the slipping tracks' 430 mm along the rising heading: z well under the truth's.
  EXPECT_LT(o[2] - a[2], dz);
  EXPECT_GT(o[0] - a[0], 0.4);  // and x overstated by the slip, the tracked robot's classic error
}

TEST(ScenePaths, BoardBlockIsClimbedAndLeftLevel) {
  const PathRun r = runPath("board.path");
  double max_up = 0, max_down = 0;
  for (std::int64_t t = 0; t <= r.end_us; t += 10'000) {
    const double pitch = rc::geometry::toXyzRpy(r.robot->T_world_robot(t))[4];
    max_up = std::max(max_up, -pitch);
    max_down = std::max(max_down, pitch);
  }
  // Up: the rear pivots until the centre of mass passes the near corner (~32 deg), then it tips
  // onto the block; down: it tips nose-first off the far corner.
  EXPECT_GT(max_up, 25 * kDeg);
  EXPECT_LT(max_up, 40 * kDeg);
  EXPECT_GT(max_down, 20 * kDeg);
  const auto end = rc::geometry::toXyzRpy(r.robot->T_world_robot(r.end_us));
  EXPECT_NEAR(end[0], 6.0, 2e-3);
  EXPECT_NEAR(end[2], 0.0, 1e-8);  // settled to the contact tolerance
  EXPECT_NEAR(end[4], 0.0, 1e-8);
}

}  // namespace
