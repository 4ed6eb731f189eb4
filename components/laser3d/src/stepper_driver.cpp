#include "stepper_driver.hpp"

#include <rc/runtime/component.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace rc::laser3d {

namespace {
rc::sim::ActuatorConfig modelConfig(const rc::runtime::ActuatorLimits& lim) {
  rc::sim::ActuatorConfig a =
      lim.kind == "rotating" ? rc::sim::ActuatorConfig::rotating() : rc::sim::ActuatorConfig::nodding();
  a.min_angle_rad = lim.min_rad;
  a.max_angle_rad = lim.max_rad;
  a.max_speed_rad_s = lim.max_speed_rad_s;
  a.max_accel_rad_s2 = lim.max_accel_rad_s2;
  a.encoder_resolution_rad = lim.encoder_resolution_rad;
  a.initial_angle_rad = lim.kind == "rotating" ? 0.0 : std::clamp(0.0, lim.min_rad, lim.max_rad);
  return a;
}
}  // namespace

StepperDriver::StepperDriver(const rc::runtime::ActuatorLimits& lim, std::function<int64_t()> clock_us)
    : model_(modelConfig(lim)), clock_us_(std::move(clock_us)),
      period_us_(std::max<int64_t>(1, int64_t(std::llround(lim.reading_period_s * 1e6)))) {
  next_us_ = clock_us_();
}

template <class F>
void StepperDriver::command(const char* what, F&& f) {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    f(std::max(clock_us_(), next_us_ - period_us_ + 1));
  } catch (const std::invalid_argument& e) {
    throw HardwareError(std::string("step motor refused ") + what + ": " + e.what());
  }
}

void StepperDriver::moveTo(double a, double s) {
  command("moveTo", [&](int64_t t) { model_.moveTo(t, a, s); });
}
void StepperDriver::sweep(double lo, double hi, double s) {
  command("sweep", [&](int64_t t) { model_.sweep(t, lo, hi, s); });
}
void StepperDriver::spin(double s) {
  command("spin", [&](int64_t t) { model_.spin(t, s); });
}
void StepperDriver::halt() {
  command("halt", [&](int64_t t) { model_.halt(t); });
}

std::vector<rc::sensors::EncoderReading> StepperDriver::readings() {
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t now = clock_us_();
  std::vector<rc::sensors::EncoderReading> out;
  for (; next_us_ <= now; next_us_ += period_us_) out.push_back({next_us_, model_.encoderAt(next_us_)});
  model_.forgetBefore(now - 10'000'000);
  return out;
}

// Laser3D.Actuator = stepper: the open-loop step motor of the rig's actuator, on the host clock.
std::unique_ptr<ActuatorDriver> makeStepperActuator(rc::runtime::Component&, const rc::runtime::Rig& rig) {
  return std::make_unique<StepperDriver>(rig.actuator, [] {
    return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  });
}

}  // namespace rc::laser3d
