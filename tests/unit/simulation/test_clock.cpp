// The simulator's paced clock (libs/simulation: rc/simulation/clock.hpp) against a fake wall clock:
// free running at the time scale, held at the slowest producer's frontier + slack, running on
// from where it was held (no jump), monotonic.
#include <rc/simulation/clock.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>

namespace {

using rc::simulator::PacedClock;
using namespace std::chrono_literals;

struct FakeWall {
  PacedClock::WallClock::time_point t{};
  PacedClock::WallClock::time_point operator()() const { return t; }
};

TEST(PacedClock, RunsAtTheTimeScaleWithoutProducers) {
  FakeWall w;
  PacedClock c(1'000'000, 2.0, [&] { return w(); });
  EXPECT_EQ(c.now(), 1'000'000);
  w.t += 500ms;
  EXPECT_EQ(c.now(), 2'000'000);  // 0.5 s wall x 2
  EXPECT_EQ(c.heldUs(), 0);
  EXPECT_DOUBLE_EQ(c.achievedScale(), 2.0);
  EXPECT_EQ(c.wallAt(3'000'000), PacedClock::WallClock::time_point{} + 1000ms);
}

TEST(PacedClock, HoldsAtTheSlowestProducerAndRunsOnFromThere) {
  FakeWall w;
  PacedClock c(0, 1.0, [&] { return w(); });
  int64_t laser = 0, camera = 0;
  c.addProducer([&] { return laser; }, 50'000);
  c.addProducer([&] { return camera; }, 100'000);
  w.t += 40ms;
  EXPECT_EQ(c.now(), 40'000);  // within both slacks
  w.t += 960ms;                // 1 s of wall time, the laser still at 0
  EXPECT_EQ(c.now(), 50'000);  // held at laser + slack
  EXPECT_EQ(c.heldUs(), 950'000);
  laser = 2'000'000;            // the laser catches up; the camera (at 0, slack 0.1 s) allows 0.1 s
  EXPECT_EQ(c.now(), 50'000);   // no jump: the held time is not made up
  w.t += 100ms;
  EXPECT_EQ(c.now(), 100'000);  // runs on at the scale from the hold, up to camera + slack
  w.t += 100ms;
  EXPECT_EQ(c.now(), 100'000);  // now the camera holds it
  EXPECT_EQ(c.heldUs(), 1'100'000);  // 1.2 s of wall time, 0.1 s simulated
  camera = 2'000'000;
  w.t += 300ms;
  EXPECT_EQ(c.now(), 400'000);
  EXPECT_NEAR(c.achievedScale(), 0.4 / 1.5, 1e-9);
  // wallAt follows the last hold: 0.1 s more simulated time is 0.1 s of wall time from now.
  EXPECT_EQ(c.wallAt(500'000), w.t + 100ms);
}

TEST(PacedClock, IsMonotonicWhenAProducerGoesBack) {
  FakeWall w;
  PacedClock c(0, 1.0, [&] { return w(); });
  int64_t f = 1'000'000;
  c.addProducer([&] { return f; }, 0);
  w.t += 500ms;
  EXPECT_EQ(c.now(), 500'000);
  f = 100'000;  // a producer that restarted (e.g. a camera rebuilt): the clock does not go back
  w.t += 100ms;
  EXPECT_EQ(c.now(), 500'000);
  f = 2'000'000;
  w.t += 100ms;
  EXPECT_EQ(c.now(), 600'000);
}

TEST(PacedClock, PausedItStandsStillAndResumedRunsOnFromThere) {
  FakeWall w;
  PacedClock c(0, 2.0, [&] { return w(); });
  c.setPaused(true);
  EXPECT_TRUE(c.paused());
  w.t += 10s;
  EXPECT_EQ(c.now(), 0);
  EXPECT_EQ(c.heldUs(), 0);  // a pause is not a hold
  c.setPaused(false);
  w.t += 1s;
  EXPECT_EQ(c.now(), 2'000'000);
  EXPECT_DOUBLE_EQ(c.achievedScale(), 2.0);  // the paused wall time does not count
  c.setPaused(true);
  w.t += 1s;
  EXPECT_EQ(c.now(), 2'000'000);
  EXPECT_DOUBLE_EQ(c.achievedScale(), 2.0);
}

TEST(PacedClock, AScheduledPauseStopsExactlyThere) {
  FakeWall w;
  PacedClock c(0, 1.0, [&] { return w(); });
  c.pauseAt(1'234'567);
  w.t += 1s;
  EXPECT_EQ(c.now(), 1'000'000);
  EXPECT_FALSE(c.paused());
  w.t += 5s;  // well past it, in one step
  EXPECT_EQ(c.now(), 1'234'567);
  EXPECT_TRUE(c.paused());
  w.t += 5s;
  EXPECT_EQ(c.now(), 1'234'567);
  EXPECT_EQ(c.heldUs(), 0);
  c.setPaused(false);
  w.t += 1s;
  EXPECT_EQ(c.now(), 2'234'567);
}

TEST(PacedClock, RejectsBadArguments) {
  EXPECT_THROW(PacedClock(0, 0.0), std::invalid_argument);
  PacedClock c(0, 1.0);
  EXPECT_THROW(c.addProducer([] { return int64_t(0); }, -1), std::invalid_argument);
}

}  // namespace

TEST(PacedClock, StartedPausedItStandsExactlyAtTheStart) {
  // Pausing after construction lets the wall time in between through (a few µs that differ by
  // run); started paused, the clock is at start_us to the microsecond.
  FakeWall w;
  PacedClock late(1'000'000, 2.0, [&] { return w(); });
  w.t += std::chrono::microseconds(3);
  late.setPaused(true);
  EXPECT_EQ(late.now(), 1'000'006);
  PacedClock c(1'000'000, 2.0, [&] { return w(); }, true);
  EXPECT_TRUE(c.paused());
  w.t += 10s;
  EXPECT_EQ(c.now(), 1'000'000);
  c.setPaused(false);
  w.t += 1s;
  EXPECT_EQ(c.now(), 3'000'000);
  EXPECT_EQ(c.heldUs(), 0);
}
