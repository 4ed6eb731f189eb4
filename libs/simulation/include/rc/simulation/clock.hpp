#pragma once
// The simulator's clock: simulated time runs at time_scale x wall time, but never ahead of what
// the simulated sensors have produced. Each producer (the laser, each camera) reports the stamp it
// has produced up to; when the slowest one lags by more than its slack, the clock holds until it
// catches up and then runs on from there (the lost wall time is not made up). So a loaded machine
// slows the simulation down instead of dropping scans and frames, and the data do not depend on
// the machine's speed or load. Free of Ice.
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

namespace rc::simulator {

class PacedClock {
 public:
  using WallClock = std::chrono::steady_clock;
  // wall_now: the wall clock (tests pass a fake one). start_paused: the clock stands exactly at
  // start_us until setPaused(false) (pausing it after construction would let a few µs of wall time
  // through, and commands given while paused would take effect at an instant that differs by run).
  PacedClock(int64_t start_us, double time_scale, std::function<WallClock::time_point()> wall_now = WallClock::now,
             bool start_paused = false);

  // A producer: frontier_us() is the stamp up to which it has produced (it will produce the datum
  // at frontier_us() next); the clock never runs more than slack_us ahead of it. frontier_us() must
  // not call back into this clock. Add every producer before the clock is read from other threads.
  void addProducer(std::function<int64_t()> frontier_us, int64_t slack_us);

  // Paused, the clock stands still (commands given meanwhile take effect at the paused instant);
  // resumed, it runs on from there.
  void setPaused(bool paused);
  bool paused();
  // The clock stops at sim_us (it pauses there; setPaused(false) or a later pauseAt lets it run on).
  void pauseAt(int64_t sim_us);

  // Simulated now (µs), monotonic.
  int64_t now();
  // The wall time at which the clock reaches sim_us if nothing holds it.
  WallClock::time_point wallAt(int64_t sim_us);
  double scale() const { return scale_; }
  // Simulated time the clock has been held for (µs): how far behind time_scale x wall it runs.
  int64_t heldUs();
  // The simulated time it achieved per wall second since the start (= time_scale when never held).
  double achievedScale();

 private:
  struct Producer {
    std::function<int64_t()> frontier_us;
    int64_t slack_us;
  };
  int64_t nowLocked(WallClock::time_point wall);
  std::function<WallClock::time_point()> wall_now_;
  double scale_;
  std::mutex mutex_;
  std::vector<Producer> producers_;
  int64_t start_us_;
  WallClock::time_point wall_start_;
  int64_t anchor_us_;                 // simulated time at anchor_wall_
  WallClock::time_point anchor_wall_;
  int64_t last_us_;
  int64_t held_us_ = 0;
  bool paused_ = false;
  int64_t pause_at_us_ = INT64_MAX;
  WallClock::duration paused_wall_{};  // wall time spent paused
  WallClock::time_point paused_since_{};
};

}  // namespace rc::simulator
