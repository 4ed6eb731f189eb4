// The demo's tracking pan (tools/experiments/common/pan_plan.hpp): the closed-form periodic motion
// equals the simulated pan servo (rc::sim::ActuatorModel) running the demo's command once it
// settles; every leg lasts one sweep; every leg towards hi starts when the laser's scan plane
// crosses the horizon in front of the robot at azimuth lo (table angle, mod pi, = lo + pi/2).
#include "pan_plan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

namespace ex = rc::experiments;

namespace {

rc::geometry::ThermalMount mount(double lo, double hi) {
  rc::geometry::ThermalMount th;
  th.pan_min_rad = lo;
  th.pan_max_rad = hi;
  th.pan_max_speed_rad_s = 2.0;
  th.pan_max_accel_rad_s2 = 8.0;
  return th;
}

TEST(TrackingPan, SteadyFormIsTheServoAfterSettling) {
  // etc/rigs/rotating.conf's table (+-90 deg, 2 rad/s, 8 rad/s^2), the laser table at 20 rad/s^2,
  // one sweep 5 s (6 rpm); the pan at rest at several angles before.
  for (double q0 : {0.0, 0.7, -1.2, M_PI / 2}) {
    const auto th = mount(-M_PI / 2, M_PI / 2);
    const auto p = ex::trackingPan(th, 20.0, 5.0, q0);
    const auto servo = ex::trackingPanActuator(p, th, 0);
    // D / v + v / a = P: each leg lasts one sweep.
    EXPECT_NEAR(M_PI / p.speed_rad_s + p.speed_rad_s / 8.0, 5.0, 1e-12);
    EXPECT_GE(p.delay_s, 0.0);
    EXPECT_LT(p.delay_s, 5.0);
    // The servo starts at q0 at rest and holds it until the command.
    EXPECT_NEAR(servo(0), q0, 1e-12);
    for (double t = p.settle_s; t < p.settle_s + 40; t += 0.37) {
      // The servo's command starts on a whole microsecond (llround of the delay): 0.5 us at up to
      // 2 rad/s is 1e-6 rad.
      EXPECT_NEAR(servo(std::llround(t * 1e6)), p.steadyAngleAt(t), 2e-6) << "q0 " << q0 << " t " << t;
    }
    // Tracking: a leg towards hi starts at lo at rest when the table angle omega (t - tau), mod pi,
    // is lo + pi/2 (the front crossing at azimuth lo); tau = omega / (2 table accel).
    const double omega = M_PI / 5.0, tau = omega / (2 * 20.0);
    for (int k = 0; k < 4; ++k) {
      const double t = p.settle_s + 2 * k * 5.0;
      EXPECT_NEAR(p.steadyAngleAt(t), -M_PI / 2, 1e-12);
      EXPECT_NEAR(p.steadyAngleAt(t + 2.5), 0.0, 1e-9);  // halfway, by symmetry of the trapezoid
      EXPECT_NEAR(p.steadyAngleAt(t + 5.0), M_PI / 2, 1e-9);
      const double q = std::fmod(omega * (t - tau), M_PI);
      EXPECT_NEAR(std::min(std::abs(q - (-M_PI / 2 + M_PI / 2)), std::abs(q - M_PI)), 0.0, 1e-9) << "k " << k;
    }
  }
}

TEST(TrackingPan, ImpossiblePlansAreRefused) {
  // +-90 deg in 1 s at 8 rad/s^2 (needs P^2 > 4 D / a = 1.57 s^2): refused; and a plan needing
  // more than the table's speed.
  EXPECT_THROW(ex::trackingPan(mount(-M_PI / 2, M_PI / 2), 20.0, 1.0), std::runtime_error);
  auto slow = mount(-M_PI / 2, M_PI / 2);
  slow.pan_max_speed_rad_s = 0.5;
  EXPECT_THROW(ex::trackingPan(slow, 20.0, 5.0), std::runtime_error);
  EXPECT_THROW(ex::trackingPan(mount(-1, 1), 0.0, 5.0), std::runtime_error);
}

}  // namespace
