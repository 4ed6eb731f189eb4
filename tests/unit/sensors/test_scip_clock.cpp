// ClockModel against a simulated sensor clock with known offset, drift and transport delays.
#include <rc/sensors/scip.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace rc::scip {
namespace {

// A sensor whose µs clock reads (host - h0) * (1 + ppm) + offset.
struct SimSensor {
  double ppm;
  double offset_us;
  int64_t h0 = 1'000'000'000;
  double sensorUs(int64_t host) const { return static_cast<double>(host - h0) * (1 + ppm * 1e-6) + offset_us; }
  uint32_t raw(int64_t host) const {
    const int64_t ms = static_cast<int64_t>(std::floor(sensorUs(host) / 1000.0));
    return static_cast<uint32_t>(((ms % kStampWrap) + kStampWrap) % kStampWrap);
  }
  int64_t unwrappedMs(int64_t host) const { return static_cast<int64_t>(std::floor(sensorUs(host) / 1000.0)); }
  // The first host µs at which the sensor clock reads sensor_us.
  int64_t hostUsAt(double sensor_us) const {
    return static_cast<int64_t>(std::ceil(h0 + (sensor_us - offset_us) / (1 + ppm * 1e-6)));
  }
  // Host time of the middle of an unwrapped sensor ms.
  double hostOf(int64_t ms) const { return h0 + ((ms + 0.5) * 1000.0 - offset_us) / (1 + ppm * 1e-6); }
};

std::vector<ClockModel::SyncSample> tm1Samples(const SimSensor& s, int64_t& host, std::mt19937& rng, int n) {
  std::uniform_int_distribution<int> leg(40, 400), gap(100, 2000);
  std::vector<ClockModel::SyncSample> out;
  for (int i = 0; i < n; ++i) {
    const int64_t send = host;
    const int64_t read_at = send + leg(rng);
    const int64_t recv = read_at + leg(rng);
    out.push_back({send, recv, s.raw(read_at)});
    host = recv + gap(rng);
  }
  return out;
}

class ClockDrift : public ::testing::TestWithParam<double> {};

TEST_P(ClockDrift, OffsetFromTm1AndDriftFromArrivals) {
  // Start 3 s before the 24-bit wrap so the scans cross it.
  SimSensor sim{GetParam(), (kStampWrap - 3000.0) * 1000.0 + 123.0};
  std::mt19937 rng(1234);
  int64_t host = sim.h0 + 5000;
  ClockModel clock;
  clock.sync(tm1Samples(sim, host, rng, 20));
  ASSERT_TRUE(clock.synced());
  EXPECT_LT(clock.syncUncertaintyUs(), 500.0);
  const int64_t s_sync = sim.unwrappedMs(host);
  EXPECT_NEAR(clock.toHostUs(s_sync), sim.hostOf(s_sync), clock.syncUncertaintyUs() + 1);

  // Scans every 25 ms of sensor time, arriving after 2 ms plus a random delay; 10% much later.
  std::exponential_distribution<double> jitter(1.0 / 300.0);
  std::uniform_real_distribution<double> u(0, 1);
  double max_err_late = 0;
  int64_t prev_unwrapped = 0;
  const double period_us = 25000;
  for (int k = 1; k <= 400; ++k) {  // 10 s
    const double sensor_us = std::ceil(sim.sensorUs(host) / period_us) * period_us + (k > 1 ? 0 : period_us);
    const int64_t stamp_host_us = sim.hostUsAt(sensor_us);
    double delay = 2000 + jitter(rng);
    if (u(rng) < 0.1) delay += 5000;
    const int64_t arrival = stamp_host_us + static_cast<int64_t>(delay);
    host = arrival + 1;
    const uint32_t raw = sim.raw(stamp_host_us);
    const int64_t s = clock.unwrap(raw, arrival);
    ASSERT_EQ(s, sim.unwrappedMs(stamp_host_us)) << "scan " << k;
    if (k > 1) {
      ASSERT_GT(s, prev_unwrapped);
    }
    prev_unwrapped = s;
    clock.addArrival(s, arrival);
    if (k > 300) max_err_late = std::max(max_err_late, std::abs(clock.toHostUs(s) - sim.hostOf(s)));
  }
  ASSERT_TRUE(clock.driftEstimated());
  EXPECT_NEAR(clock.driftPpm(), GetParam(), 20.0);
  // Uncorrected, 800 ppm would be 6-8 ms off by now.
  EXPECT_LT(max_err_late, 300.0);
}

INSTANTIATE_TEST_SUITE_P(Ppm, ClockDrift, ::testing::Values(800.0, -800.0, 0.0, 50.0));

TEST(Clock, ARefitSlewsTheStampsInsteadOfSteppingThem) {
  // A loaded host: every arrival of some half seconds is late by up to 8 ms, so the lower
  // envelope's early rate fits are thousands of ppm off and change at every bucket. Each refit
  // pivots on the TM1 anchor, seconds back: taken at once it would step every later stamp by
  // (seconds since the anchor) x (rate change), ms within one sweep. Stamps 25 ms apart in sensor
  // time stay 25 ms apart at the model's rate, give or take the slew (kSlewPpm).
  SimSensor sim{300.0, 5e9};
  std::mt19937 rng(77);
  int64_t host = sim.h0 + 5000;
  ClockModel clock;
  clock.sync(tm1Samples(sim, host, rng, 20));
  std::exponential_distribution<double> jitter(1.0 / 300.0);
  std::uniform_real_distribution<double> load(0, 8000);
  const double period_us = 25000;
  double sensor_us = std::ceil(sim.sensorUs(host) / period_us) * period_us + period_us;
  int64_t prev = -1;
  double worst = 0, late_err = 0;
  double bucket_load = 0;
  for (int k = 1; k <= 1200; ++k, sensor_us += period_us) {  // 30 s
    if (k % 20 == 1) bucket_load = k < 400 && (k / 20) % 2 == 0 ? load(rng) : 0;
    const int64_t stamp_host_us = sim.hostUsAt(sensor_us);
    const int64_t arrival = stamp_host_us + static_cast<int64_t>(2000 + bucket_load + jitter(rng));
    const int64_t s = clock.unwrap(sim.raw(stamp_host_us), arrival);
    const double ppm_before = clock.driftPpm();
    clock.addArrival(s, arrival);
    const int64_t h = clock.toHostUs(s);
    if (prev >= 0) {  // at the rate before or after this arrival's refit
      const double dt = static_cast<double>(h - prev);
      worst = std::max(worst, std::min(std::abs(dt - period_us / (1 + ppm_before * 1e-6)),
                                       std::abs(dt - period_us / (1 + clock.driftPpm() * 1e-6))));
    }
    prev = h;
    if (k > 1000) late_err = std::max(late_err, std::abs(static_cast<double>(h) - sim.hostOf(s)));
  }
  const double slew_per_scan = ClockModel::kSlewPpm * 1e-6 * period_us;
  EXPECT_LT(worst, slew_per_scan + 3.0) << "a refit stepped the stamps";
  ASSERT_TRUE(clock.driftEstimated());
  EXPECT_NEAR(clock.driftPpm(), 300.0, 30.0);
  // 20 s after the last refit of note the slew is spent: what is left is the anchored line's own
  // error (its rate within 30 ppm, 30 s from the anchor), not the ms of the early refits.
  EXPECT_LT(late_err, 1000.0) << "the slewed stamps converge on the anchored model";
}

TEST(Clock, UnwrapsAcrossLongGaps) {
  SimSensor sim{0.0, 1000.0};
  std::mt19937 rng(3);
  int64_t host = sim.h0 + 1000;
  ClockModel clock;
  clock.sync(tm1Samples(sim, host, rng, 5));
  for (double hours : {1.0, 4.0, 4.66, 5.0, 11.3}) {
    const int64_t h = host + static_cast<int64_t>(hours * 3600e6);
    EXPECT_EQ(clock.unwrap(sim.raw(h), h + 3000), sim.unwrappedMs(h)) << hours << " h";
  }
}

TEST(Clock, InconsistentSamplesFallBackToTheFastestRoundTrip) {
  ClockModel clock;
  // The second sample contradicts the first (a clock step); the 100 µs round trip wins.
  clock.sync({{0, 100, 1000}, {10000, 12000, 5000}});
  EXPECT_NEAR(static_cast<double>(clock.toHostUs(1000)), 50.0, 1.0);
  EXPECT_THROW(clock.sync({}), std::invalid_argument);
}

}  // namespace
}  // namespace rc::scip
