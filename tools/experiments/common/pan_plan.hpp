#pragma once
// The demo's tracking pan (tools/rc demo --pan track, the default; tools/demo.py pan_plan;
// docs/thermal-coverage.md), the one C++ home of it for the experiments.
//
// The rotating rig's scan plane, tilted about the turning table, crosses the horizon in front of
// the robot at azimuth (table angle mod pi) - 90 deg, moving from -90 to +90 deg once per sweep
// (half a turn, P = pi / omega). The pan table swings over its whole range [lo, hi] with
// rest-to-rest legs (trapezoids: accelerate at the table's a, cruise at v, brake) that last exactly
// P (D / v + v / a = P, D = hi - lo), commanded `delay_s` after the laser table starts from angle
// 0 at its own max acceleration: from rest at q0 the pan table first goes to the farther end (hi
// on a tie), then every leg towards hi runs with the laser's front crossing.
//
// trackingPan() solves the plan exactly as tools/demo.py pan_plan does (tests/experiments/
// test_pan_plan.py compares the two); the pan's true angle at a time is then either
//  - trackingPanActuator(): the simulated pan servo (rc::sim::ActuatorModel, bounded to the
//    mount's limits, its speed and acceleration) given the demo's command sweep(lo, hi, v) at
//    t0 + delay, from rest at q0: what the simulator component does for the demo; or
//  - TrackingPan::steadyAngleAt(): the same motion once it is periodic (after settle_s), in
//    closed form: a robot parked with its pan already tracking (the corridor's two stands).
#include <rc/geometry/rig.hpp>

#include <cstdint>
#include <functional>

namespace rc::experiments {

struct TrackingPan {
  double lo_rad = 0, hi_rad = 0;  // the mount's range
  double accel_rad_s2 = 0;        // the pan table's max acceleration
  double period_s = 0;            // P: one leg = one laser sweep
  double speed_rad_s = 0;         // v, solved: D / v + v / a = P
  double delay_s = 0;             // the command's time after the laser table's start, [0, P)
  double q0_rad = 0;              // the pan at rest before the command
  double first_rad = 0;           // the end the first leg goes to
  double first_leg_s = 0;         // that leg's duration
  // Seconds after the laser table's start when the periodic motion begins: the first leg towards
  // hi from lo (delay + first leg, + P when the first leg went to hi).
  double settle_s = 0;
  // The true pan angle at t_s seconds after the laser table's start, for t_s >= settle_s (the
  // periodic motion continued backwards before it: a parked robot's pan already tracking).
  double steadyAngleAt(double t_s) const;
};

// tools/demo.py pan_plan("track", ...): th the thermal mount (limits, speed, acceleration),
// table_accel_rad_s2 the laser table's max acceleration, period_s one sweep (half a turn), q0_rad
// the pan at rest. Throws std::runtime_error when the table cannot swing its range in one sweep or
// needs more than its max speed.
TrackingPan trackingPan(const rc::geometry::ThermalMount& th, double table_accel_rad_s2, double period_s,
                        double q0_rad = 0);

// The simulated pan servo running the plan from rest (t0_us: the laser table's start): angle (rad)
// at a time (us), as rc::sim::ActuatorModel (nodding, the mount's limits, exact read-out).
std::function<double(std::int64_t)> trackingPanActuator(const TrackingPan& plan, const rc::geometry::ThermalMount& th,
                                                        std::int64_t t0_us);

}  // namespace rc::experiments
