// Sensor-to-host clock model; see ClockModel in scip.hpp.
#include <rc/sensors/scip.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rc::scip {
namespace {

int64_t floorDiv(int64_t a, int64_t b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }

}  // namespace

void ClockModel::sync(const std::vector<SyncSample>& samples) {
  if (samples.empty()) throw std::invalid_argument("ClockModel::sync: no samples");
  const int64_t s0 = samples.front().sensor_ms % kStampWrap;
  // The reply's counter value s was read at some host instant t in [send, recv] while the sensor
  // time was in [s, s + 1) ms, so the offset host - sensor lies in (send - (s+1) ms, recv - s ms).
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  const SyncSample* best = &samples.front();
  for (const SyncSample& x : samples) {
    const double s_us = static_cast<double>(unwrapStamp(x.sensor_ms, s0)) * 1000.0;
    lo = std::max(lo, static_cast<double>(x.host_send_us) - s_us - 1000.0);
    hi = std::min(hi, static_cast<double>(x.host_recv_us) - s_us);
    if (x.host_recv_us - x.host_send_us < best->host_recv_us - best->host_send_us) best = &x;
  }
  double offset_us;
  if (lo <= hi) {
    offset_us = 0.5 * (lo + hi);
    sync_halfwidth_us_ = 0.5 * (hi - lo);
  } else {
    // Inconsistent bounds (a clock step, or drift over a long sync): trust the tightest sample.
    const double s_us = static_cast<double>(unwrapStamp(best->sensor_ms, s0)) * 1000.0;
    offset_us = 0.5 * static_cast<double>(best->host_send_us + best->host_recv_us) - s_us - 500.0;
    sync_halfwidth_us_ = 0.5 * static_cast<double>(best->host_recv_us - best->host_send_us) + 500.0;
  }
  anchor_sensor_ms_ = s0;
  anchor_host_us_ = offset_us + (static_cast<double>(s0) + 0.5) * 1000.0;
  buckets_.clear();
  newest_sensor_ms_ = anchor_sensor_ms_;
  slew0_us_ = 0;
  synced_ = true;
}

int64_t ClockModel::unwrap(uint32_t raw_ms, int64_t host_us) const {
  if (!synced_) return raw_ms % kStampWrap;
  const double predicted =
      static_cast<double>(anchor_sensor_ms_) + (static_cast<double>(host_us) - anchor_host_us_) / (1000.0 * host_per_sensor_);
  return unwrapStamp(raw_ms, static_cast<int64_t>(std::llround(predicted)));
}

double ClockModel::anchoredUs(int64_t sensor_ms) const {
  const double d_ms = static_cast<double>(sensor_ms - anchor_sensor_ms_);
  return anchor_host_us_ + d_ms * 1000.0 * host_per_sensor_;
}

double ClockModel::slewUs(int64_t sensor_ms) const {
  if (slew0_us_ == 0) return 0;
  // Stamps before the refit keep all of it (they were given out with it).
  const double gone = kSlewPpm * 1e-6 * 1000.0 * static_cast<double>(std::max<int64_t>(0, sensor_ms - slew_from_ms_));
  return slew0_us_ > 0 ? std::max(0.0, slew0_us_ - gone) : std::min(0.0, slew0_us_ + gone);
}

int64_t ClockModel::toHostUs(int64_t sensor_ms) const {
  return static_cast<int64_t>(std::llround(anchoredUs(sensor_ms) + slewUs(sensor_ms)));
}

void ClockModel::addArrival(int64_t sensor_ms, int64_t host_us) {
  if (!synced_) return;
  newest_sensor_ms_ = std::max(newest_sensor_ms_, sensor_ms);
  const int64_t dx = sensor_ms - anchor_sensor_ms_;
  // Delay of this arrival relative to a rate-1 line through the anchor.
  const double residual = static_cast<double>(host_us) - anchor_host_us_ - static_cast<double>(dx) * 1000.0;
  const int64_t index = floorDiv(dx, kBucketMs);
  if (!buckets_.empty() && index < buckets_.back().index) return;  // out of order
  if (buckets_.empty() || index > buckets_.back().index) {
    buckets_.push_back({index, sensor_ms, residual});
    while (buckets_.size() > kMaxBuckets) buckets_.pop_front();
    fit();
  } else if (residual < buckets_.back().residual_us) {
    buckets_.back().sensor_ms = sensor_ms;
    buckets_.back().residual_us = residual;
  }
}

void ClockModel::fit() {
  // Only completed buckets: the newest one's minimum is still falling.
  const size_t n = buckets_.size() - 1;
  if (n < static_cast<size_t>(kMinBuckets)) return;
  if (buckets_[n - 1].sensor_ms - buckets_.front().sensor_ms < kMinSpanMs) return;
  double mx = 0, my = 0;
  for (size_t i = 0; i < n; ++i) {
    mx += static_cast<double>(buckets_[i].sensor_ms - anchor_sensor_ms_);
    my += buckets_[i].residual_us;
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(buckets_[i].sensor_ms - anchor_sensor_ms_) - mx;
    sxx += x * x;
    sxy += x * (buckets_[i].residual_us - my);
  }
  if (sxx <= 0) return;
  const double slope = sxy / sxx / 1000.0;  // extra host s per sensor s
  if (std::abs(slope) * 1e6 > kMaxDriftPpm) return;
  // The stamps given out so far stay continuous at the newest arrival: what the new line moves
  // them by there is slewed in from there on.
  const double before = anchoredUs(newest_sensor_ms_) + slewUs(newest_sensor_ms_);
  host_per_sensor_ = 1.0 + slope;
  drift_estimated_ = true;
  slew_from_ms_ = newest_sensor_ms_;
  slew0_us_ = before - anchoredUs(newest_sensor_ms_);
}

}  // namespace rc::scip
