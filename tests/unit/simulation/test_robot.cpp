// The robot base on flat ground: differential kinematics against closed forms (straight line,
// circle of radius v / w, side speeds), limits, acceleration, time queries and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/robot.hpp>
#include <stdexcept>

namespace {

using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::RobotState;
using rc::sim::Terrain;

constexpr double kPi = 3.14159265358979323846;
// The integration is exact for constant and linearly ramping speeds along arcs; what is left is
// rounding over ~1e4 steps of ~1e-4 m: 1e-9 m and rad leave three orders of margin and still
// catch any error of the formulas (an Euler step instead of the arc is 1e-5 off here).
constexpr double kTol = 1e-9;

std::int64_t us(double s) { return static_cast<std::int64_t>(std::llround(s * 1e6)); }

RobotConfig simple() {
  RobotConfig c = RobotConfig::kenaf();
  c.max_accel_m_s2 = 0.5;
  c.max_rot_accel_rad_s2 = 2.0;
  c.max_side_speed_m_s = 2.0;  // out of the way unless a test sets it
  return c;
}

TEST(Kinematics, SideSpeedsAndBaseSpeedsAreInverse) {
  const auto s = rc::sim::sideSpeeds(0.3, 0.5, 0.4);
  EXPECT_DOUBLE_EQ(s.left_m_s, 0.2);
  EXPECT_DOUBLE_EQ(s.right_m_s, 0.4);
  const auto [v, w] = rc::sim::baseSpeeds(s, 0.4);
  EXPECT_DOUBLE_EQ(v, 0.3);
  EXPECT_DOUBLE_EQ(w, 0.5);
  // Turning in place: the sides run opposite at w B / 2.
  const auto t = rc::sim::sideSpeeds(0.0, 1.0, 0.33);
  EXPECT_DOUBLE_EQ(t.left_m_s, -0.165);
  EXPECT_DOUBLE_EQ(t.right_m_s, 0.165);
}

TEST(Kinematics, StraightLineMatchesClosedForm) {
  // From rest to 0.2 m/s at 0.5 m/s^2: 0.4 s and 0.04 m of ramp, then cruise.
  RobotSim r(simple(), Terrain::flat(), 1.0, 2.0, 0.3, 0);
  r.setSpeed(0, 0.2, 0.0);
  r.advanceTo(us(5.0));
  const RobotState s = r.stateAt(us(5.0));
  const double d = 0.04 + 0.2 * 4.6;
  const auto p = s.T_world_robot.translation();
  EXPECT_NEAR(p.x(), 1.0 + d * std::cos(0.3), kTol);
  EXPECT_NEAR(p.y(), 2.0 + d * std::sin(0.3), kTol);
  EXPECT_NEAR(p.z(), 0.0, kTol);
  EXPECT_NEAR(rc::geometry::toXyzRpy(s.T_world_robot)[5], 0.3, kTol);
  EXPECT_NEAR(s.v_robot_m_s.x(), 0.2, kTol);
  EXPECT_NEAR(s.v_robot_m_s.y(), 0.0, kTol);
  EXPECT_NEAR(s.w_robot_rad_s.norm(), 0.0, kTol);
  EXPECT_NEAR(s.left_travel_m, d, kTol);
  EXPECT_NEAR(s.right_travel_m, d, kTol);
  // Mid-ramp: v = a t, x = a t^2 / 2.
  const RobotState m = r.stateAt(us(0.2));
  EXPECT_NEAR(m.advance_m_s, 0.1, kTol);
  EXPECT_NEAR((m.T_world_robot.translation() - Eigen::Vector3d(1, 2, 0)).norm(), 0.01, kTol);
}

TEST(Kinematics, ConstantCommandDrivesACircleOfRadiusVOverW) {
  // The acceleration limit scales v and w together, so even the ramp stays on the circle.
  const double v = 0.2, w = 0.5, R = v / w;
  RobotSim r(simple(), Terrain::flat(), 0.0, 0.0, 0.0, 0);
  r.setSpeed(0, v, w);
  r.advanceTo(us(20.0));
  const Eigen::Vector2d centre(0.0, R);  // left of the start, heading +x
  for (double t = 0.0; t <= 20.0; t += 0.137) {
    const RobotState s = r.stateAt(us(t));
    const Eigen::Vector2d p = s.T_world_robot.translation().head<2>();
    EXPECT_NEAR((p - centre).norm(), R, kTol) << "t = " << t;
    // Heading tangent to the circle: yaw = arc length / R.
    const double arc = 0.5 * (s.left_travel_m + s.right_travel_m);
    EXPECT_NEAR(s.yaw_rad, arc / R, kTol) << "t = " << t;
  }
  const RobotState s = r.stateAt(us(19.0));
  EXPECT_NEAR(s.w_robot_rad_s.z(), w, kTol);
  // Velocity over a 1 ms step is its chord: v sinc(h) long, turned h = w dt / 2 from the
  // heading at the step's start.
  const double h = 0.5 * w * 1e-3, chord = v * std::sin(h) / h;
  EXPECT_NEAR(s.v_robot_m_s.x(), chord * std::cos(h), kTol);
  EXPECT_NEAR(s.v_robot_m_s.y(), chord * std::sin(h), kTol);
  // The sides' surfaces run at v -+ w B / 2.
  const RobotState a = r.stateAt(us(10.0)), b = r.stateAt(us(12.0));
  EXPECT_NEAR((b.left_travel_m - a.left_travel_m) / 2.0, v - 0.5 * w * 0.33, kTol);
  EXPECT_NEAR((b.right_travel_m - a.right_travel_m) / 2.0, v + 0.5 * w * 0.33, kTol);
}

TEST(Kinematics, TurnInPlaceTurnsAboutTheOrigin) {
  RobotSim r(simple(), Terrain::flat(), 0.5, -0.5, 0.0, 0);
  r.setSpeed(0, 0.0, 1.0);
  r.advanceTo(us(3.0));
  const RobotState s = r.stateAt(us(3.0));
  EXPECT_NEAR((s.T_world_robot.translation() - Eigen::Vector3d(0.5, -0.5, 0)).norm(), 0.0, kTol);
  // 0.5 s ramp at 2 rad/s^2 (0.25 rad), then 2.5 s at 1 rad/s.
  EXPECT_NEAR(s.yaw_rad, 0.25 + 2.5, kTol);
  EXPECT_NEAR(s.left_travel_m, -0.165 * s.yaw_rad, kTol);
}

TEST(Kinematics, CommandsAreClampedToTheLimits) {
  RobotConfig c = simple();
  c.max_advance_m_s = 0.5;
  c.max_rotation_rad_s = 1.5;
  RobotSim r(c, Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 3.0, -9.0);  // RoboComp clamps too
  r.advanceTo(us(4.0));
  const RobotState s = r.stateAt(us(4.0));
  EXPECT_NEAR(s.advance_m_s, 0.5, kTol);
  EXPECT_NEAR(s.rotation_rad_s, -1.5, kTol);

  // A side-speed limit scales both together: |v| + |w| B / 2 = 0.5 + 0.2475 > 0.6.
  c.max_side_speed_m_s = 0.6;
  RobotSim q(c, Terrain::flat(), 0, 0, 0, 0);
  q.setSpeed(0, 0.5, 1.5);
  q.advanceTo(us(4.0));
  const RobotState t = q.stateAt(us(4.0));
  const double k = 0.6 / 0.7475;
  EXPECT_NEAR(t.advance_m_s, 0.5 * k, kTol);
  EXPECT_NEAR(t.rotation_rad_s, 1.5 * k, kTol);
  EXPECT_NEAR(std::abs(t.advance_m_s) + 0.5 * std::abs(t.rotation_rad_s) * 0.33, 0.6, kTol);
}

TEST(Kinematics, AccelerationIsLimited) {
  RobotSim r(simple(), Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 0.5, 0.0);
  r.advanceTo(us(0.5));
  EXPECT_NEAR(r.stateAt(us(0.1)).advance_m_s, 0.05, kTol);
  EXPECT_NEAR(r.stateAt(us(0.4)).advance_m_s, 0.2, kTol);
  r.stop(r.nowUs());
  const std::int64_t t0 = r.nowUs();
  r.advanceTo(t0 + us(2.0));
  const double v0 = r.stateAt(t0).advance_m_s;
  EXPECT_NEAR(r.stateAt(t0 + us(0.1)).advance_m_s, v0 - 0.05, kTol);
  EXPECT_NEAR(r.stateAt(t0 + us(1.5)).advance_m_s, 0.0, kTol);
}

TEST(Kinematics, CommandsTakeEffectAtTheirStamp) {
  RobotSim r(simple(), Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(us(1.0), 0.1, 0.0);  // queued for the future
  r.advanceTo(us(3.0));
  EXPECT_NEAR(r.stateAt(us(1.0)).T_world_robot.translation().x(), 0.0, kTol);
  EXPECT_NEAR(r.stateAt(us(1.0)).advance_m_s, 0.0, kTol);
  EXPECT_NEAR(r.stateAt(us(1.1)).advance_m_s, 0.05, kTol);
  EXPECT_THROW(r.setSpeed(us(2.0), 0.0, 0.0), std::invalid_argument);  // in the past
  EXPECT_THROW(r.setSpeed(r.nowUs(), std::nan(""), 0.0), std::invalid_argument);
}

TEST(Kinematics, QueriesInterpolateWithinTheHistoryWindow) {
  RobotConfig c = simple();
  c.history_s = 2.0;
  RobotSim r(c, Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 0.2, 0.3);
  r.advanceTo(us(10.0));
  EXPECT_THROW(r.stateAt(us(5.0)), std::out_of_range);
  EXPECT_THROW(r.stateAt(r.nowUs() + 1), std::out_of_range);
  EXPECT_GE(r.oldestUs(), r.nowUs() - us(2.0) - c.step_us);
  // Between two steps: linear in position, and the velocity of that interval.
  const std::int64_t t = us(9.0) + 400;
  const RobotState a = r.stateAt(us(9.0)), b = r.stateAt(us(9.0) + 1000), m = r.stateAt(t);
  const Eigen::Vector3d expect =
      a.T_world_robot.translation() +
      0.4 * (b.T_world_robot.translation() - a.T_world_robot.translation());
  EXPECT_NEAR((m.T_world_robot.translation() - expect).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m.v_world_m_s - a.v_world_m_s).norm(), 0.0, 1e-12);
  EXPECT_NEAR(m.v_world_m_s.norm(), 0.2, 1e-6);
}

TEST(Kinematics, SameCommandsGiveTheSameTrajectory) {
  auto run = [] {
    RobotSim r(simple(), Terrain::flat(), 0, 0, 0, 0);
    r.setSpeed(0, 0.3, 0.2);
    r.setSpeed(us(2.5), -0.1, -0.6);
    r.advanceTo(us(6.0));
    return r.stateAt(us(5.5)).T_world_robot.matrix();
  };
  EXPECT_EQ(run(), run());
}

TEST(Kinematics, ConfigIsValidated) {
  RobotConfig c = simple();
  c.axis_length_m = 0.0;
  EXPECT_THROW(RobotSim(c, Terrain::flat(), 0, 0, 0, 0), std::invalid_argument);
  c = simple();
  c.edge_traction = 0.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = simple();
  c.outline.max_pitch_rad = 1.4;  // beyond 1.3 rad
  EXPECT_THROW(c.validate(), std::invalid_argument);
  EXPECT_NO_THROW(RobotConfig::kenaf().validate());
  EXPECT_NO_THROW(RobotConfig::robex().validate());
}

}  // namespace
