// Wheel and gyro-3D odometry against closed forms; RoboComp's ground-plane conventions.
#include <rc/sensors/odometry.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace rc::sensors;

namespace {
const BaseGeometry kBase{0.1, 0.4, 4096};
double ticksPerMetre() { return kBase.ticks_per_rev / (2 * M_PI * kBase.wheel_radius_m); }
}  // namespace

TEST(WheelOdometry, StraightLineIsExact) {
  WheelOdometry o(kBase);
  o.update(0, 0, 0);
  // 2 m in 100 steps: both wheels the same ticks (ticks rounded: error below one tick).
  for (int k = 1; k <= 100; ++k) {
    const int64_t t = int64_t(std::llround(k * 0.02 * ticksPerMetre()));
    o.update(k * 20000, t, t);
  }
  const auto& s = o.state();
  EXPECT_NEAR(s.T_odom_robot.translation().x(), 2.0, 1.0 / ticksPerMetre());
  EXPECT_NEAR(s.T_odom_robot.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(s.v_robot.x(), 1.0, 0.02);  // 0.02 m per 20 ms, +- one tick per step
}

TEST(WheelOdometry, CircleOfRadiusVOverOmega) {
  // v = 0.5 m/s, w = 0.5 rad/s: a circle of radius 1 m; after a quarter turn at (1, 1).
  WheelOdometry o(kBase);
  o.update(0, 0, 0);
  const double v = 0.5, w = 0.5, dt = 0.001;
  const double vl = v - w * kBase.axis_length_m / 2, vr = v + w * kBase.axis_length_m / 2;
  const int n = int(std::lround((M_PI / 2) / w / dt));
  for (int k = 1; k <= n; ++k)
    o.update(k * 1000, int64_t(std::llround(vl * k * dt * ticksPerMetre())), int64_t(std::llround(vr * k * dt * ticksPerMetre())));
  const auto t = o.state().T_odom_robot.translation();
  // Tick quantisation: about 1/6500 m per tick; a few ticks of error over the arc.
  EXPECT_NEAR(t.x(), 1.0, 2e-3);
  EXPECT_NEAR(t.y(), 1.0, 2e-3);
  EXPECT_NEAR(yawOf(o.state().T_odom_robot), M_PI / 2, 2e-3);
}

TEST(GyroOdometry, ClimbsAlongThePitchedHeading) {
  // Pitch up (nose up is negative pitch about y in a z-up, x-forward frame) at 0.2 rad/s for 1 s,
  // then drive 1 m: the robot rises by sin(0.2) m.
  GyroOdometry o(kBase);
  o.update(0, 0, 0, Eigen::Vector3d::Zero());
  int64_t t = 0;
  for (int k = 1; k <= 1000; ++k) o.update(t += 1000, 0, 0, Eigen::Vector3d(0, -0.2, 0));
  o.update(t += 1000, 0, 0, Eigen::Vector3d::Zero());
  const int64_t ticks = int64_t(std::llround(1.0 * ticksPerMetre()));
  for (int k = 1; k <= 100; ++k) o.update(t += 10000, ticks * k / 100, ticks * k / 100, Eigen::Vector3d::Zero());
  const auto p = o.state().T_odom_robot.translation();
  // The trapezoid rule at the two rate steps adds half a step (1 ms x 0.2 rad/s) of pitch.
  EXPECT_NEAR(p.z(), std::sin(0.2), 3e-4);
  EXPECT_NEAR(p.x(), std::cos(0.2), 3e-4);
  EXPECT_NEAR(o.state().distance_m, 1.0, 1e-3);
}

TEST(GyroOdometry, NoMotionNoDrift) {
  GyroOdometry o(kBase);
  for (int k = 0; k <= 500; ++k) o.update(k * 20000, 1234, 1234, Eigen::Vector3d::Zero());
  EXPECT_LT(o.state().T_odom_robot.translation().norm(), 1e-12);
}

TEST(RoboCompConventions, RoundTripAndAxes) {
  // Forward 1 m (our x) is RoboComp z = 1000 mm; left 1 m (our y) is RoboComp x = -1000 mm.
  auto p = toRoboComp(1.0, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(p.z_mm, 1000.0);
  EXPECT_DOUBLE_EQ(p.x_mm, 0.0);
  p = toRoboComp(0.0, 1.0, 0.3);
  EXPECT_DOUBLE_EQ(p.x_mm, -1000.0);
  EXPECT_DOUBLE_EQ(p.alpha_rad, -0.3);  // turning left is negative alpha in RoboComp
  for (double yaw : {-3.0, -1.0, 0.0, 0.5, 2.9}) {
    double x, y, a;
    fromRoboComp(toRoboComp(1.25, -0.75, yaw), x, y, a);
    EXPECT_DOUBLE_EQ(x, 1.25);
    EXPECT_DOUBLE_EQ(y, -0.75);
    EXPECT_DOUBLE_EQ(a, yaw);
  }
  // RoboComp integrates x += v sin(alpha), z += v cos(alpha): the same motion as ours.
  const double yaw = 0.4, v = 1.0;
  const auto d = toRoboComp(v * std::cos(yaw), v * std::sin(yaw), yaw);
  EXPECT_NEAR(d.x_mm, 1000 * v * std::sin(d.alpha_rad), 1e-9);
  EXPECT_NEAR(d.z_mm, 1000 * v * std::cos(d.alpha_rad), 1e-9);
}

TEST(BaseGeometry, Validates) {
  EXPECT_THROW(WheelOdometry(BaseGeometry{0, 0.4, 100}), std::invalid_argument);
  EXPECT_THROW(GyroOdometry(BaseGeometry{0.1, -1, 100}), std::invalid_argument);
  EXPECT_THROW(WheelOdometry(BaseGeometry{0.1, 0.4, 0}), std::invalid_argument);
}
