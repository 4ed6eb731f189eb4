// Path files: the parser (every statement, defaults, errors with line numbers) and the executor
// (waypoints reached, turns, timed commands, scan markers).
#include <gtest/gtest.h>

#include <cmath>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/path.hpp>
#include <rc/simulation/robot.hpp>

namespace {

using rc::sim::Path;
using rc::sim::PathCommandKind;
using rc::sim::PathError;
using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::Terrain;

constexpr double kPi = 3.14159265358979323846;

void expectError(const std::string& text, int line, const std::string& fragment) {
  try {
    Path::parse(text, "bad.path");
    ADD_FAILURE() << "no PathError for:\n" << text;
  } catch (const PathError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.path:" + std::to_string(line) + ": "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
        << "'" << e.what() << "' lacks '" << fragment << "'";
  }
}

double yawOf(const Eigen::Isometry3d& T) { return rc::geometry::toXyzRpy(T)[5]; }

double wrap(double a) { return std::remainder(a, 2.0 * kPi); }

TEST(PathParse, ReadsEveryStatement) {
  const Path p = Path::parse(
      "# a comment\n"
      "version 1\n"
      "path demo\n"
      "scene lab-room   # trailing comment\n"
      "robot robex\n"
      "start 1.5 -2 90deg\n"
      "speed 0.3\n"
      "turnrate 20deg\n"
      "waypoint 2 0\n"
      "waypoint 3 1 0.1\n"
      "forward -0.5\n"
      "turn 45deg 0.2\n"
      "turnby -1.5\n"
      "velocity 0.1 -10deg 2.5\n"
      "\r\n"
      "wait 3\n"
      "stop\n"
      "scan\n"
      "scan corner\n"
      "scan\n",
      "inline");
  EXPECT_EQ(p.name, "demo");
  EXPECT_EQ(p.scene, "lab-room");
  EXPECT_EQ(p.robot, "robex");
  EXPECT_DOUBLE_EQ(p.start_x_m, 1.5);
  EXPECT_DOUBLE_EQ(p.start_y_m, -2.0);
  EXPECT_DOUBLE_EQ(p.start_yaw_rad, kPi / 2);
  ASSERT_EQ(p.commands.size(), 11u);
  const auto& c = p.commands;
  EXPECT_EQ(c[0].kind, PathCommandKind::Waypoint);
  EXPECT_DOUBLE_EQ(c[0].speed_m_s, 0.3);  // the `speed` default
  EXPECT_DOUBLE_EQ(c[0].rate_rad_s, 20.0 * kPi / 180.0);
  EXPECT_EQ(c[0].line, 9);
  EXPECT_DOUBLE_EQ(c[1].speed_m_s, 0.1);
  EXPECT_EQ(c[2].kind, PathCommandKind::Forward);
  EXPECT_DOUBLE_EQ(c[2].distance_m, -0.5);
  EXPECT_EQ(c[3].kind, PathCommandKind::Turn);
  EXPECT_DOUBLE_EQ(c[3].yaw_rad, kPi / 4);
  EXPECT_DOUBLE_EQ(c[3].rate_rad_s, 0.2);
  EXPECT_EQ(c[4].kind, PathCommandKind::TurnBy);
  EXPECT_DOUBLE_EQ(c[4].yaw_rad, -1.5);
  EXPECT_EQ(c[5].kind, PathCommandKind::Velocity);
  EXPECT_DOUBLE_EQ(c[5].speed_m_s, 0.1);
  EXPECT_DOUBLE_EQ(c[5].rate_rad_s, -10.0 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(c[5].duration_s, 2.5);
  EXPECT_EQ(c[6].kind, PathCommandKind::Wait);
  EXPECT_EQ(c[7].kind, PathCommandKind::Stop);
  EXPECT_EQ(c[8].label, "scan1");
  EXPECT_EQ(c[9].label, "corner");
  EXPECT_EQ(c[10].label, "scan3");
  EXPECT_EQ(p.scanCount(), 3);
}

TEST(PathParse, DefaultsWithoutHeaders) {
  const Path p = Path::parse("waypoint 1 0\n", "stem");
  EXPECT_EQ(p.name, "stem");
  EXPECT_EQ(p.scene, "");
  EXPECT_DOUBLE_EQ(p.start_x_m, 0.0);
  EXPECT_DOUBLE_EQ(p.commands[0].speed_m_s, 0.2);
  EXPECT_DOUBLE_EQ(p.commands[0].rate_rad_s, 0.5);
  EXPECT_TRUE(Path::parse("", "empty").commands.empty());
}

TEST(PathParse, RejectsBadInputWithTheLine) {
  expectError("fly 1 2\n", 1, "unknown statement 'fly'");
  expectError("\nwaypoint 1\n", 2, "takes 2 to 3 values, got 1");
  expectError("waypoint 1 2 3 4\n", 1, "got 4");
  expectError("waypoint 1 x\n", 1, "waypoint y: expected a number, got 'x'");
  expectError("waypoint 1 nan\n", 1, "expected a number");
  expectError("waypoint 1 2 -0.1\n", 1, "waypoint speed must be > 0");
  expectError("turn 90degs\n", 1, "expected an angle");
  expectError("wait -1\n", 1, "wait duration must be >= 0");
  expectError("speed 0\n", 1, "speed must be > 0");
  expectError("version 2\n", 1, "unsupported version '2'");
  expectError("start 0 0 0\nstart 1 1 0\n", 2, "'start' given twice");
  expectError("wait 1\nstart 1 1 0\n", 2, "must come before the first motion command");
  expectError("stop now\n", 1, "takes 0 values");
  expectError("scan \"open\n", 1, "quote");
  expectError("waypoint 1e9 0\n", 1, "out of range");
}

TEST(PathParse, LoadNamesTheFile) {
  EXPECT_THROW(Path::load("/nonexistent/x.path"), PathError);
  try {
    Path::load("/nonexistent/x.path");
  } catch (const PathError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.path"), std::string::npos);
  }
}

RobotConfig quick() {
  RobotConfig c = RobotConfig::robex();
  return c;
}

TEST(PathRun, ReachesItsWaypointsAndTurns) {
  const Path p = Path::parse(
      "start 0 0 0\n"
      "speed 0.3\n"
      "turnrate 0.8\n"
      "waypoint 1 0\n scan a\n"
      "waypoint 1 1\n scan b\n"
      "waypoint -0.5 0.4 0.2\n scan c\n"
      "turn 180deg\n scan d\n"
      "forward 0.5\n scan e\n"
      "forward -0.25\n scan f\n"
      "turnby -400deg\n scan g\n",
      "square");
  RobotSim r = RobotSim::fromPath(quick(), Terrain::flat(), p, 0);
  const auto done = r.runPath(120'000'000);
  ASSERT_TRUE(done.has_value());
  const auto& marks = r.scanMarks();
  ASSERT_EQ(marks.size(), 7u);
  struct Expect {
    double x, y, yaw;
  };
  const double c_yaw = std::atan2(0.4 - 1.0, -0.5 - 1.0);
  const Expect expect[] = {{1, 0, 0},
                           {1, 1, kPi / 2},
                           {-0.5, 0.4, c_yaw},
                           {-0.5, 0.4, kPi},
                           {-1.0, 0.4, kPi},
                           {-0.75, 0.4, kPi},
                           {-0.75, 0.4, kPi - 400.0 * kPi / 180.0}};
  for (std::size_t i = 0; i < marks.size(); ++i) {
    const auto s = r.stateAt(marks[i].stamp_us);
    const auto p3 = s.T_world_robot.translation();
    // Stopping from the braking profile leaves < 0.1 mm; heading control < 1e-3 rad.
    EXPECT_NEAR(p3.x(), expect[i].x, 1e-3) << marks[i].label;
    EXPECT_NEAR(p3.y(), expect[i].y, 1e-3) << marks[i].label;
    EXPECT_NEAR(wrap(yawOf(s.T_world_robot) - expect[i].yaw), 0.0, 1e-3) << marks[i].label;
  }
  // The relative turn is not wrapped: the heading really turned 400 deg.
  const double turned = r.stateAt(marks[6].stamp_us).yaw_rad - r.stateAt(marks[5].stamp_us).yaw_rad;
  EXPECT_NEAR(turned, -400.0 * kPi / 180.0, 1e-3);
  EXPECT_FALSE(r.followingPath());
  EXPECT_EQ(*r.pathFinishedUs(), *done);
}

TEST(PathRun, TimedCommandsLastTheirDuration) {
  const Path p = Path::parse("wait 2\nscan w\nvelocity 0.2 0 3\nscan v\nstop\nscan s\n", "timed");
  RobotSim r = RobotSim::fromPath(quick(), Terrain::flat(), p, 1'000'000);
  r.runPath(60'000'000);
  const auto& m = r.scanMarks();
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].stamp_us, 3'000'000);
  EXPECT_EQ(m[1].stamp_us, 6'000'000);
  EXPECT_EQ(m[0].line, 2);
  // Velocity: 0.2 m/s reached after 1/3 s at 0.6 m/s^2, then held: 0.2 * 3 - 0.2^2 / (2 * 0.6).
  // (The ramp ends inside a 1 ms step: 1e-6 m covers that.)
  EXPECT_NEAR(r.stateAt(m[1].stamp_us).T_world_robot.translation().x(), 0.6 - 0.04 / 1.2, 1e-6);
  // Stop: braking from 0.2 m/s takes 1/3 s.
  EXPECT_NEAR((m[2].stamp_us - m[1].stamp_us) * 1e-6, 0.2 / 0.6, 2e-3);
  EXPECT_NEAR(r.stateAt(m[2].stamp_us).advance_m_s, 0.0, 1e-12);
}

TEST(PathRun, VelocityCommandCancelsThePath) {
  const Path p = Path::parse("waypoint 5 0\n", "long");
  RobotSim r = RobotSim::fromPath(quick(), Terrain::flat(), p, 0);
  r.advanceTo(2'000'000);
  EXPECT_TRUE(r.followingPath());
  r.setSpeed(r.nowUs(), 0.0, 0.0);
  r.advanceTo(5'000'000);
  EXPECT_FALSE(r.followingPath());
  EXPECT_LT(r.stateAt(5'000'000).T_world_robot.translation().x(), 1.5);
  EXPECT_NEAR(r.stateAt(5'000'000).advance_m_s, 0.0, 1e-12);
}

}  // namespace
