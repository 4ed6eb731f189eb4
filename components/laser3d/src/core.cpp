#include "core.hpp"

#include <cmath>
#include <sstream>

namespace rc::laser3d {

namespace {
std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

Core::Core(const rc::runtime::Rig& rig, rc::sensors::LaserSpec spec, int history, rc::sensors::JointFitConfig joint_fit)
    : rig_(rig), spec_(std::move(spec)), history_(std::max(1, history)),
      lines_(spec_, 5.0, rig.actuator.kind == "rotating", joint_fit),
      sweeps_(rc::sensors::SweepAssembler::Config{rig.actuator.kind, rig.actuator.min_rad,
                                                   rig.actuator.kind == "rotating" ? rig.actuator.min_rad + 2 * M_PI
                                                                                   : rig.actuator.max_rad}) {
  spec_.validate();
}

double Core::sweepPeriod(double min_rad, double max_rad, double speed) const {
  const double D = max_rad - min_rad;
  if (rig_.actuator.kind == "rotating") return D / speed;
  const double A = rig_.actuator.max_accel_rad_s2;
  // Rest to rest: a trapezoid, or a triangle when the range is too short to reach the speed.
  if (speed * speed / A > D) return 2.0 * std::sqrt(D / A);
  return D / speed + speed / A;
}

void Core::validate(const SweepCommand& c) const {
  const auto& lim = rig_.actuator;
  if (!std::isfinite(c.min_rad)) throw ArgumentError("minAng", "must be a finite number of radians, got " + num(c.min_rad));
  if (!std::isfinite(c.max_rad)) throw ArgumentError("maxAng", "must be a finite number of radians, got " + num(c.max_rad));
  if (!std::isfinite(c.speed_rad_s)) throw ArgumentError("speed", "must be a finite number of rad/s, got " + num(c.speed_rad_s));
  if (!(c.min_rad < c.max_rad))
    throw ArgumentError("minAng", "must be below maxAng (minAng " + num(c.min_rad) + ", maxAng " + num(c.max_rad) + ")");
  if (lim.kind == "nodding") {
    if (c.min_rad < lim.min_rad - 1e-9)
      throw ArgumentError("minAng", "is past the actuator's limit " + num(lim.min_rad) + " rad (got " + num(c.min_rad) + ")");
    if (c.max_rad > lim.max_rad + 1e-9)
      throw ArgumentError("maxAng", "is past the actuator's limit " + num(lim.max_rad) + " rad (got " + num(c.max_rad) + ")");
  } else if (c.max_rad - c.min_rad > 2 * M_PI + 1e-5) {  // 2 pi as a float is a little above
    throw ArgumentError("maxAng", "a rotating table's sweep spans at most 2 pi rad (got " + num(c.max_rad - c.min_rad) + ")");
  }
  if (!(c.speed_rad_s > 0)) throw ArgumentError("speed", "must be > 0 rad/s, got " + num(c.speed_rad_s));
  if (c.speed_rad_s > lim.max_speed_rad_s + 1e-9)
    throw ArgumentError("speed", "is above the actuator's maximum " + num(lim.max_speed_rad_s) + " rad/s (got " +
                                     num(c.speed_rad_s) + ")");
  if (c.once && c.num_scans < 1)
    throw ArgumentError("numScans", "must be >= 1 when once is true, got " + std::to_string(c.num_scans));
}

SweepPlan Core::sweep(ActuatorDriver& act, const SweepCommand& cmd) {
  validate(cmd);
  std::lock_guard<std::mutex> lock(mutex_);
  if (!hardware_ok_) throw HardwareError("the laser or actuator is not available: " + last_error_);
  rc::sensors::SweepAssembler::Config sc{rig_.actuator.kind, cmd.min_rad, cmd.max_rad};
  sweeps_.reset(sc);
  sweeps_done_ = 0;
  still_count_ = 0;
  cmd_ = cmd;
  if (rig_.actuator.kind == "nodding") {
    act.moveTo(cmd.min_rad, rig_.actuator.max_speed_rad_s);
    phase_ = Phase::MovingToStart;
    sweep_from_us_ = INT64_MAX;
  } else {
    act.spin(cmd.speed_rad_s);
    phase_ = Phase::Sweeping;
    // Sweeps count once the table is at speed.
    const int64_t now = prev_reading_ ? prev_reading_->stamp_us : 0;
    sweep_from_us_ = now + int64_t(1e6 * (cmd.speed_rad_s / rig_.actuator.max_accel_rad_s2 + 0.05));
  }
  return {cmd.once ? cmd.num_scans : -1, sweepPeriod(cmd.min_rad, cmd.max_rad, cmd.speed_rad_s)};
}

void Core::stop(ActuatorDriver& act) {
  std::lock_guard<std::mutex> lock(mutex_);
  phase_ = Phase::Idle;
  sweeps_.abort();
  act.halt();
}

void Core::process(ActuatorDriver& act, std::vector<rc::sensors::RawScan>&& scans,
                   const std::vector<rc::sensors::EncoderReading>& readings,
                   const std::function<void(const rc::sensors::Line&)>& on_line,
                   const std::function<void(std::shared_ptr<const rc::sensors::Sweep>)>& on_sweep) {
  std::lock_guard<std::mutex> lock(mutex_);
  const double res = std::max(rig_.actuator.encoder_resolution_rad, 1e-6);
  for (const auto& r : readings) {
    lines_.addReading(r);
    joint_ = r.angle_rad;
    if (phase_ == Phase::MovingToStart) {
      const bool at_start = std::abs(r.angle_rad - cmd_.min_rad) <= std::max(2 * res, 1e-3);
      const bool still = prev_reading_ && std::abs(r.angle_rad - prev_reading_->angle_rad) <= 1.5 * res;
      still_count_ = at_start && still ? still_count_ + 1 : 0;
      if (still_count_ >= 2) {
        act.sweep(cmd_.min_rad, cmd_.max_rad, cmd_.speed_rad_s);
        phase_ = Phase::Sweeping;
        sweep_from_us_ = r.stamp_us;
      }
    }
    prev_reading_ = r;
  }
  for (auto& s : scans) lines_.addScan(std::move(s));
  while (auto line = lines_.next()) {
    ++lines_received_;
    if (phase_ == Phase::Sweeping && line->stamp_us >= sweep_from_us_) {
      if (auto done = sweeps_.push(*line)) {
        auto sp = std::make_shared<const rc::sensors::Sweep>(std::move(*done));
        last_ = sp;
        history_map_[sp->sweep_id] = sp;
        while (int(history_map_.size()) > history_) history_map_.erase(history_map_.begin());
        ++sweeps_done_;
        on_sweep(sp);
        if (cmd_.once && sweeps_done_ >= cmd_.num_scans) {
          act.halt();
          phase_ = Phase::Idle;
          sweeps_.abort();
          line->sweep_id = -1;
        }
      }
    } else {
      line->sweep_id = -1;
    }
    on_line(*line);
  }
  lines_.dropUnbracketable();
}

std::shared_ptr<const rc::sensors::Sweep> Core::lastSweep() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_;
}

std::shared_ptr<const rc::sensors::Sweep> Core::sweepById(int id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = history_map_.find(id);
  return it == history_map_.end() ? nullptr : it->second;
}

Status Core::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Status s;
  s.sweeping = phase_ != Phase::Idle;
  s.continuous = !cmd_.once;
  s.sweeps_done = sweeps_done_;
  s.sweeps_requested = cmd_.once ? cmd_.num_scans : -1;
  s.command = cmd_;
  s.joint_rad = joint_;
  s.lines_received = lines_received_;
  s.hardware_ok = hardware_ok_;
  s.last_error = last_error_;
  return s;
}

void Core::setHardware(bool ok, const std::string& error) {
  std::lock_guard<std::mutex> lock(mutex_);
  hardware_ok_ = ok;
  if (!error.empty()) last_error_ = error;
}

}  // namespace rc::laser3d
