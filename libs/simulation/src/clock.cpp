#include <rc/simulation/clock.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rc::simulator {

PacedClock::PacedClock(int64_t start_us, double time_scale, std::function<WallClock::time_point()> wall_now,
                       bool start_paused)
    : wall_now_(std::move(wall_now)), scale_(time_scale), start_us_(start_us) {
  if (!(time_scale > 0 && std::isfinite(time_scale))) throw std::invalid_argument("time_scale: must be > 0");
  wall_start_ = anchor_wall_ = paused_since_ = wall_now_();
  anchor_us_ = last_us_ = start_us;
  paused_ = start_paused;
}

void PacedClock::addProducer(std::function<int64_t()> frontier_us, int64_t slack_us) {
  if (slack_us < 0) throw std::invalid_argument("slack_us: must be >= 0");
  std::lock_guard<std::mutex> lock(mutex_);
  producers_.push_back({std::move(frontier_us), slack_us});
}

int64_t PacedClock::nowLocked(WallClock::time_point wall) {
  const double dt_s = std::chrono::duration<double>(wall - anchor_wall_).count();
  const int64_t free_us = anchor_us_ + int64_t(std::max(0.0, dt_s) * scale_ * 1e6);
  int64_t limit = paused_ ? last_us_ : free_us;
  for (const auto& p : producers_) limit = std::min(limit, p.frontier_us() + p.slack_us);
  if (!paused_ && limit >= pause_at_us_) {  // the scheduled pause: stop exactly there
    limit = std::max(pause_at_us_, last_us_);
    paused_ = true;
    paused_since_ = wall;
    pause_at_us_ = INT64_MAX;
  }
  int64_t t = free_us;
  if (limit < free_us) {
    // Held: run on from here once the producers catch up.
    t = std::max(limit, last_us_);
    if (!paused_) held_us_ += free_us - t;
    anchor_us_ = t;
    anchor_wall_ = wall;
  }
  last_us_ = std::max(last_us_, t);
  return last_us_;
}

void PacedClock::setPaused(bool paused) {
  const auto wall = wall_now_();
  std::lock_guard<std::mutex> lock(mutex_);
  nowLocked(wall);
  if (paused_ && !paused) paused_wall_ += wall - paused_since_;
  if (!paused_ && paused) paused_since_ = wall;
  paused_ = paused;
  anchor_us_ = last_us_;
  anchor_wall_ = wall;
}

void PacedClock::pauseAt(int64_t sim_us) {
  std::lock_guard<std::mutex> lock(mutex_);
  pause_at_us_ = sim_us;
}

bool PacedClock::paused() {
  std::lock_guard<std::mutex> lock(mutex_);
  return paused_;
}

int64_t PacedClock::now() {
  const auto wall = wall_now_();
  std::lock_guard<std::mutex> lock(mutex_);
  return nowLocked(wall);
}

PacedClock::WallClock::time_point PacedClock::wallAt(int64_t sim_us) {
  std::lock_guard<std::mutex> lock(mutex_);
  return anchor_wall_ + std::chrono::microseconds(int64_t(double(sim_us - anchor_us_) / scale_));
}

int64_t PacedClock::heldUs() {
  const auto wall = wall_now_();
  std::lock_guard<std::mutex> lock(mutex_);
  nowLocked(wall);
  return held_us_;
}

double PacedClock::achievedScale() {
  const auto wall = wall_now_();
  std::lock_guard<std::mutex> lock(mutex_);
  const double s = std::chrono::duration<double>(wall - wall_start_ - paused_wall_ -
                                                 (paused_ ? wall - paused_since_ : WallClock::duration{}))
                       .count();
  return s > 0 ? double(nowLocked(wall) - start_us_) * 1e-6 / s : scale_;
}

}  // namespace rc::simulator
