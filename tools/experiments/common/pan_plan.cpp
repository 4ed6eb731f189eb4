#include "pan_plan.hpp"

#include <rc/simulation/actuator.hpp>

#include <cmath>
#include <memory>
#include <stdexcept>

namespace rc::experiments {

TrackingPan trackingPan(const rc::geometry::ThermalMount& th, double table_accel_rad_s2, double period_s, double q0_rad) {
  if (!(period_s > 0) || !(table_accel_rad_s2 > 0))
    throw std::runtime_error("trackingPan: period_s and table_accel_rad_s2 must be > 0");
  TrackingPan p;
  p.lo_rad = th.pan_min_rad;
  p.hi_rad = th.pan_max_rad;
  p.accel_rad_s2 = th.pan_max_accel_rad_s2;
  p.period_s = period_s;
  p.q0_rad = q0_rad;
  const double a = p.accel_rad_s2, D = p.hi_rad - p.lo_rad, P = period_s;
  // Rest-to-rest legs of D/v + v/a (trapezoids) that last exactly P.
  const double disc = P * P - 4 * D / a;
  if (!(disc > 0)) throw std::runtime_error("trackingPan: the pan table cannot swing its range in one sweep");
  p.speed_rad_s = 0.5 * a * (P - std::sqrt(disc));
  if (p.speed_rad_s > th.pan_max_speed_rad_s) throw std::runtime_error("trackingPan: tracking needs more than the pan table's speed");
  const double omega = M_PI / P, v = p.speed_rad_s;
  // From rest at q0 the table first goes to the farther end (hi on a tie): a leg of L1, then down
  // to lo, arriving at delay + L1 + P. The laser table's angle then must be lo + pi/2 (mod pi),
  // with its angle omega (t - omega / (2 table_accel)) from 0.
  p.first_rad = std::abs(p.hi_rad - q0_rad) >= std::abs(p.lo_rad - q0_rad) ? p.hi_rad : p.lo_rad;
  const double dist = std::abs(p.first_rad - q0_rad);
  p.first_leg_s = dist >= v * v / a ? dist / v + v / a : 2 * std::sqrt(dist / a);
  const double tau = omega / (2 * table_accel_rad_s2);
  const double base = (p.lo_rad + M_PI / 2) / omega + tau - p.first_leg_s - (p.first_rad == p.hi_rad ? P : 0.0);
  p.delay_s = base - std::floor(base / P) * P;
  p.settle_s = p.delay_s + p.first_leg_s + (p.first_rad == p.hi_rad ? P : 0.0);
  return p;
}

double TrackingPan::steadyAngleAt(double t_s) const {
  const double P = period_s, a = accel_rad_s2, v = speed_rad_s, ta = v / a;
  double s = std::fmod(t_s - settle_s, 2 * P);
  if (s < 0) s += 2 * P;
  const bool up = s < P;
  if (!up) s -= P;
  const double D = hi_rad - lo_rad;
  double d;  // distance covered along the leg
  if (s < ta) d = 0.5 * a * s * s;
  else if (s < P - ta) d = 0.5 * a * ta * ta + v * (s - ta);
  else d = D - 0.5 * a * (P - s) * (P - s);
  return up ? lo_rad + d : hi_rad - d;
}

std::function<double(std::int64_t)> trackingPanActuator(const TrackingPan& plan, const rc::geometry::ThermalMount& th,
                                                        std::int64_t t0_us) {
  rc::sim::ActuatorConfig ac = rc::sim::ActuatorConfig::nodding();
  ac.min_angle_rad = th.pan_min_rad;
  ac.max_angle_rad = th.pan_max_rad;
  ac.max_speed_rad_s = th.pan_max_speed_rad_s;
  ac.max_accel_rad_s2 = th.pan_max_accel_rad_s2;
  ac.encoder_resolution_rad = 0;  // the true angle (a capture quantises the reading)
  ac.initial_angle_rad = plan.q0_rad;
  auto table = std::make_shared<rc::sim::ActuatorModel>(ac);
  table->sweep(t0_us + std::llround(plan.delay_s * 1e6), plan.lo_rad, plan.hi_rad, plan.speed_rad_s);
  return [table](std::int64_t t) { return table->angleAt(t); };
}

}  // namespace rc::experiments
