#include <rc/simulation/world.hpp>

#include <chrono>
#include <algorithm>
#include <cmath>

namespace rc::simulator {

World::World(WorldConfig cfg)
    : cfg_(std::move(cfg)), actuator_(cfg_.actuator), now_us_(cfg_.start_us), next_scan_us_(cfg_.start_us),
      next_reading_us_(cfg_.start_us) {
  if (!cfg_.scene) throw std::invalid_argument("world: no scene");
  if (!(cfg_.reading_period_s > 0)) throw std::invalid_argument("world: reading period must be > 0");
  laser_ = std::make_unique<rc::sim::SimulatedLaser>(cfg_.scene, cfg_.laser);
  if (cfg_.robot) {
    auto terrain = rc::sim::Terrain::fromScene(cfg_.scene);
    const auto xyz = toXyzRpyOf(cfg_.T_world_robot);
    if (cfg_.path)
      robot_ = std::make_unique<rc::sim::RobotSim>(
          rc::sim::RobotSim::fromPath(*cfg_.robot, terrain, *cfg_.path, cfg_.start_us, xyz[2]));
    else
      robot_ = std::make_unique<rc::sim::RobotSim>(*cfg_.robot, terrain, xyz[0], xyz[1], xyz[5], cfg_.start_us, xyz[2]);
    const auto s0 = robot_->stateAt(cfg_.start_us);
    encoders_ = std::make_unique<rc::sim::WheelEncoderSim>(cfg_.encoders, s0);
    gyro_ = std::make_unique<rc::sim::GyroSim>(cfg_.gyro, s0);
    next_base_us_ = cfg_.start_us + int64_t(std::llround(cfg_.base_period_s * 1e6));
  }
}

std::array<double, 6> World::toXyzRpyOf(const rc::geometry::Isometry3d& T) { return rc::geometry::toXyzRpy(T); }

rc::geometry::Isometry3d World::robotPoseLocked(int64_t t_us) const {
  return robot_ ? robot_->T_world_robot(t_us) : cfg_.T_world_robot;
}

rc::geometry::Isometry3d World::T_world_robot(int64_t t_us) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return robotPoseLocked(t_us);
}

void World::setBaseSpeed(int64_t t_us, double v, double w) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!robot_) throw std::invalid_argument("base: this simulation has no moving base (Simulator.Robot is not set)");
  if (!std::isfinite(v) || std::abs(v) > robot_->config().max_advance_m_s + 1e-9)
    throw std::invalid_argument("advMS: must be finite and at most the base's maximum advance speed");
  if (!std::isfinite(w) || std::abs(w) > robot_->config().max_rotation_rad_s + 1e-9)
    throw std::invalid_argument("rotRadS: must be finite and at most the base's maximum rotation speed");
  robot_->setSpeed(std::max({t_us, now_us_ + 1, robot_->nowUs() + 1}), v, w);
}

std::vector<BaseReading> World::baseReadingsAfter(int64_t after_us) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<BaseReading> out;
  for (auto it = base_readings_.rbegin(); it != base_readings_.rend() && it->stamp_us > after_us; ++it) out.push_back(*it);
  std::reverse(out.begin(), out.end());
  return out;
}

rc::geometry::Isometry3d World::T_world_laser(int64_t t_us) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return robotPoseLocked(t_us) * cfg_.T_robot_head * cfg_.chain.T_head_laser(actuator_.angleAt(t_us));
}

int64_t World::now() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_us_;
}

int64_t World::nextEventUs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const int64_t scan_end = next_scan_us_ + laser_->model().beamOffsetUs(laser_->model().beams - 1);
  return std::min(scan_end, next_reading_us_);
}

int64_t World::nextScanUs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return next_scan_us_;
}

int64_t World::scanSlackUs() const {
  const auto& m = laser_->model();
  return 2 * int64_t(std::llround(m.line_period_s * 1e6)) + m.beamOffsetUs(m.beams - 1);
}

int64_t World::scansProduced() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seq_;
}

int64_t World::scansExpired() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return scans_expired_;
}

int World::advanceTo(int64_t t_us) {
  const auto& m = laser_->model();
  const int64_t last_beam = m.beamOffsetUs(m.beams - 1);
  const int64_t line_us = int64_t(std::llround(m.line_period_s * 1e6));
  const int64_t reading_us = int64_t(std::llround(cfg_.reading_period_s * 1e6));
  const int64_t keep_us = int64_t(cfg_.keep_s * 1e6);
  int made = 0;
  for (;;) {
    int64_t scan_t0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (robot_) {
        robot_->advanceTo(t_us);
        const int64_t base_us = int64_t(std::llround(cfg_.base_period_s * 1e6));
        while (next_base_us_ <= t_us) {
          const auto st = robot_->stateAt(next_base_us_);
          const auto e = encoders_->read(st);
          const auto g = gyro_->measure(st);
          base_readings_.push_back({next_base_us_, e.left_ticks, e.right_ticks, g.rate_rad_s});
          next_base_us_ += base_us;
        }
        while (!base_readings_.empty() && base_readings_.front().stamp_us < t_us - keep_us) base_readings_.pop_front();
      }
      while (next_reading_us_ <= t_us) {
        readings_.push_back({next_reading_us_, actuator_.encoderAt(next_reading_us_)});
        next_reading_us_ += reading_us;
      }
      while (!readings_.empty() && readings_.front().stamp_us < t_us - keep_us) readings_.pop_front();
      if (next_scan_us_ + last_beam > t_us) {
        now_us_ = std::max(now_us_, t_us);
        actuator_.forgetBefore(t_us - keep_us);
        break;
      }
      scan_t0 = next_scan_us_;
      next_scan_us_ += line_us;
      // The actuator cannot be commanded in the past of what is produced.
      now_us_ = std::max(now_us_, scan_t0 + last_beam);
    }
    // Ray casting outside the lock: commands may come meanwhile (they take effect after now_us_).
    auto scan = std::make_shared<Scan>();
    scan->stamp_us = scan_t0;
    scan->ranges_m.resize(m.beams);
    scan->intensities.resize(m.beams);
    rc::sim::EchoBuffers echoes;
    if (m.multi_echo) {
      const size_t slots = size_t(m.beams) * rc::sim::LaserModel::kMaxEchoes;
      scan->echo_counts.resize(m.beams);
      scan->echo_ranges_m.resize(slots);
      scan->echo_intensities.resize(slots);
      echoes = {scan->echo_counts.data(), scan->echo_ranges_m.data(), scan->echo_intensities.data()};
    }
    laser_->scan(
        scan_t0,
        [&](int64_t t) {
          double q;
          rc::geometry::Isometry3d T_wr;
          {
            std::lock_guard<std::mutex> lock(mutex_);
            q = actuator_.angleAt(t);
            T_wr = robotPoseLocked(t);
          }
          return rc::geometry::Isometry3d(T_wr * cfg_.T_robot_head * cfg_.chain.T_head_laser(q));
        },
        scan->ranges_m.data(), scan->intensities.data(), echoes);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      scan->seq = seq_++;
      scans_.push_back(scan);
      while (!scans_.empty() && scans_.front()->stamp_us < t_us - keep_us) scans_.pop_front();
    }
    cv_.notify_all();
    ++made;
  }
  return made;
}

int64_t World::commandTime(int64_t t_us) const { return std::max(t_us, now_us_ + 1); }

void World::moveTo(int64_t t, double a, double s) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuator_.moveTo(commandTime(t), a, s);
}
void World::sweep(int64_t t, double lo, double hi, double s) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuator_.sweep(commandTime(t), lo, hi, s);
}
void World::spin(int64_t t, double s) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuator_.spin(commandTime(t), s);
}
void World::halt(int64_t t) {
  std::lock_guard<std::mutex> lock(mutex_);
  actuator_.halt(commandTime(t));
}

std::vector<std::shared_ptr<const Scan>> World::scansAfter(int64_t after_seq, int wait_ms, size_t max_count) {
  std::unique_lock<std::mutex> lock(mutex_);
  auto have = [&] { return woken_ || (!scans_.empty() && scans_.back()->seq > after_seq); };
  if (wait_ms > 0 && !have()) cv_.wait_for(lock, std::chrono::milliseconds(wait_ms), have);
  std::vector<std::shared_ptr<const Scan>> out;
  for (auto& s : scans_)
    if (s->seq > after_seq) {
      // The client fell behind the kept history (keep_s): the scans in between expired unread.
      if (out.empty() && after_seq >= 0 && s->seq > after_seq + 1) scans_expired_ += s->seq - after_seq - 1;
      out.push_back(s);
      if (out.size() >= max_count) break;
    }
  return out;
}

std::vector<Reading> World::readingsAfter(int64_t after_us) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Reading> out;
  for (auto it = readings_.rbegin(); it != readings_.rend() && it->stamp_us > after_us; ++it) out.push_back(*it);
  std::reverse(out.begin(), out.end());
  return out;
}

void World::wakeAll() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    woken_ = true;
  }
  cv_.notify_all();
}

}  // namespace rc::simulator
