#include <rc/sensors/line_assembly.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rc::sensors {

void LaserSpec::validate() const {
  if (beams < 1 || beams > 100000) throw std::invalid_argument("laser spec: beams must be in 1..100000");
  if (!(angle_step_rad > 0) || !std::isfinite(angle_min_rad))
    throw std::invalid_argument("laser spec: angle step must be > 0 and angles finite");
  if (!(beam_time_s > 0) || !(line_period_s > 0) || beam_time_s * beams > line_period_s * 1.0001)
    throw std::invalid_argument("laser spec: beam time and line period must be > 0 and the beams fit in a line");
  if (!(range_min_m >= 0) || !(range_max_m > range_min_m))
    throw std::invalid_argument("laser spec: need 0 <= range_min < range_max");
}

void Sweep::clear() {
  sweep_id = -1;
  lines = 0;
  line_stamps_us.clear();
  line_seqs.clear();
  ranges_m.clear();
  intensities.clear();
  joint_rad.clear();
  echo_counts.clear();
  echo_ranges_m.clear();
  echo_intensities.clear();
}

void Sweep::append(const Line& line) {
  if (lines == 0) beams = static_cast<int>(line.ranges_m.size());
  if (static_cast<int>(line.ranges_m.size()) != beams || line.joint_rad.size() != line.ranges_m.size())
    throw std::invalid_argument("sweep: every line must have the same number of beams and joint angles");
  ++lines;
  line_stamps_us.push_back(line.stamp_us);
  line_seqs.push_back(line.seq);
  ranges_m.insert(ranges_m.end(), line.ranges_m.begin(), line.ranges_m.end());
  if (line.intensities.size() == line.ranges_m.size())
    intensities.insert(intensities.end(), line.intensities.begin(), line.intensities.end());
  else
    intensities.insert(intensities.end(), line.ranges_m.size(), 0.0f);
  joint_rad.insert(joint_rad.end(), line.joint_rad.begin(), line.joint_rad.end());
  // Echoes: kept while every line has them (the sweep's columns are whole or empty).
  const size_t n = line.ranges_m.size(), E = static_cast<size_t>(kMaxEchoes);
  const size_t before = static_cast<size_t>(lines - 1) * n;
  const bool line_has = line.echo_counts.size() == n && line.echo_ranges_m.size() == n * E;
  if (line_has && echo_counts.size() == before) {
    echo_counts.insert(echo_counts.end(), line.echo_counts.begin(), line.echo_counts.end());
    echo_ranges_m.insert(echo_ranges_m.end(), line.echo_ranges_m.begin(), line.echo_ranges_m.end());
    if (line.echo_intensities.size() == n * E && echo_intensities.size() == before * E)
      echo_intensities.insert(echo_intensities.end(), line.echo_intensities.begin(), line.echo_intensities.end());
    else
      echo_intensities.clear();
  } else {
    echo_counts.clear();
    echo_ranges_m.clear();
    echo_intensities.clear();
  }
}

// ---- JointInterpolator ----

void JointFitConfig::validate() const {
  if (!(half_window_s > 0) || !std::isfinite(half_window_s) || half_window_s > 10)
    throw std::invalid_argument("joint fit: half window must be in (0, 10] s");
  if (!(resolution_rad >= 0) || !std::isfinite(resolution_rad))
    throw std::invalid_argument("joint fit: encoder resolution must be >= 0 rad");
  if (!(max_residual_quanta >= 0) || !std::isfinite(max_residual_quanta) || !(max_residual_rad >= 0) ||
      !std::isfinite(max_residual_rad) || !(max_residual_rad + max_residual_quanta * resolution_rad > 0))
    throw std::invalid_argument("joint fit: the residual tolerance must be finite and > 0");
  if (min_readings < 1 || min_readings > 100000) throw std::invalid_argument("joint fit: min readings per side must be >= 1");
}

JointInterpolator::JointInterpolator(double keep_s, JointFitConfig fit) : keep_us_(static_cast<int64_t>(keep_s * 1e6)) {
  setFit(fit);
}

void JointInterpolator::setFit(const JointFitConfig& fit) {
  if (fit.enabled) fit.validate();
  fit_ = fit;
}

bool JointInterpolator::settled(int64_t t_us) const {
  const int64_t wait = fit_.enabled ? static_cast<int64_t>(std::llround(fit_.half_window_s * 1e6)) : 0;
  return !readings_.empty() && readings_.back().stamp_us >= t_us + wait;
}

void JointInterpolator::add(const EncoderReading& r) {
  if (!readings_.empty() && r.stamp_us <= readings_.back().stamp_us) return;
  readings_.push_back(r);
  while (readings_.size() > 2 && readings_.front().stamp_us < r.stamp_us - keep_us_) readings_.pop_front();
}

JointInterpolator::Fit JointInterpolator::fitRange(size_t i0, size_t i1) const {
  Fit f;
  const size_t n = i1 - i0;
  if (n < 3) return f;
  const EncoderReading& mid = readings_[i0 + n / 2];
  f.t_ref = mid.stamp_us;
  f.q_ref = mid.angle_rad;
  const double tol = fit_.max_residual_rad + fit_.max_residual_quanta * fit_.resolution_rad;
  // Abscissae scaled to [-1, 1] for conditioning; coefficients converted back to seconds.
  double xs = 0;
  for (size_t k = i0; k < i1; ++k) xs = std::max(xs, std::abs(double(readings_[k].stamp_us - f.t_ref)) * 1e-6);
  if (!(xs > 0)) return f;
  auto X = [&](size_t k) { return double(readings_[k].stamp_us - f.t_ref) * 1e-6 / xs; };
  auto Y = [&](size_t k) { return readings_[k].angle_rad - f.q_ref; };
  auto passes = [&](double c0, double c1, double c2) {
    for (size_t k = i0; k < i1; ++k) {
      const double x = X(k);
      if (!(std::abs(Y(k) - (c0 + x * (c1 + x * c2))) <= tol)) return false;
    }
    return true;
  };
  // Sums of x^0..x^4 and y x^0..x^2.
  double S[5] = {0, 0, 0, 0, 0}, T[3] = {0, 0, 0};
  for (size_t k = i0; k < i1; ++k) {
    const double x = X(k), y = Y(k);
    double p = 1;
    for (int e = 0; e < 5; ++e) {
      S[e] += p;
      if (e < 3) T[e] += p * y;
      p *= x;
    }
  }
  // Line.
  const double den = S[0] * S[2] - S[1] * S[1];
  if (den > 1e-12 * S[0] * S[0]) {
    const double c1 = (S[0] * T[1] - S[1] * T[0]) / den;
    const double c0 = (T[0] - c1 * S[1]) / S[0];
    if (passes(c0, c1, 0)) {
      f.ok = true;
      f.kind = 1;
      f.c0 = c0;
      f.c1 = c1 / xs;
      return f;
    }
  }
  // Quadratic: the 3 x 3 normal equations by Cramer's rule (well conditioned on [-1, 1]).
  if (n >= 4) {
    const double a[3][3] = {{S[0], S[1], S[2]}, {S[1], S[2], S[3]}, {S[2], S[3], S[4]}};
    auto det3 = [](const double m[3][3]) {
      return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
             m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const double D = det3(a);
    if (std::abs(D) > 1e-12 * S[0] * S[0] * S[0]) {
      double c[3];
      for (int j = 0; j < 3; ++j) {
        double m[3][3];
        for (int r = 0; r < 3; ++r)
          for (int q = 0; q < 3; ++q) m[r][q] = q == j ? T[r] : a[r][q];
        c[j] = det3(m) / D;
      }
      if (passes(c[0], c[1], c[2])) {
        f.ok = true;
        f.kind = 2;
        f.c0 = c[0];
        f.c1 = c[1] / xs;
        f.c2 = c[2] / (xs * xs);
        return f;
      }
    }
  }
  return f;
}

std::optional<double> JointInterpolator::fitted(double t, Cache& cache) const {
  const double h_us = fit_.half_window_s * 1e6;
  auto lower = [&](double v) {
    return size_t(std::lower_bound(readings_.begin(), readings_.end(), v,
                                   [](const EncoderReading& r, double x) { return double(r.stamp_us) < x; }) -
                  readings_.begin());
  };
  auto upper = [&](double v) {
    return size_t(std::upper_bound(readings_.begin(), readings_.end(), v,
                                   [](double x, const EncoderReading& r) { return x < double(r.stamp_us); }) -
                  readings_.begin());
  };
  const size_t split = lower(t);  // readings before t: [.., split)
  const size_t need = size_t(fit_.min_readings);
  for (int pass = 0; pass < 2; ++pass) {
    const double h = pass == 0 ? h_us : 0.5 * h_us;
    const size_t i0 = lower(t - h), i1 = upper(t + h);
    if (split - i0 < need || i1 - split < need) continue;
    bool& have = pass == 0 ? cache.have : cache.have_half;
    size_t& c0 = pass == 0 ? cache.i0 : cache.h0;
    size_t& c1 = pass == 0 ? cache.i1 : cache.h1;
    Fit& f = pass == 0 ? cache.full : cache.half;
    if (!have || c0 != i0 || c1 != i1) {
      f = fitRange(i0, i1);
      have = true;
      c0 = i0;
      c1 = i1;
    }
    if (f.ok) {
      (f.kind == 1 ? counts_.line : counts_.quadratic)++;
      return f.eval(t);
    }
  }
  return std::nullopt;
}

double JointInterpolator::plainAt(size_t i, double t) const {
  // i: the first reading at or after t.
  const EncoderReading& b = readings_[i];
  if (double(b.stamp_us) == t || i == 0) return b.angle_rad;
  const EncoderReading& a = readings_[i - 1];
  const double s = (t - double(a.stamp_us)) / double(b.stamp_us - a.stamp_us);
  return a.angle_rad + s * (b.angle_rad - a.angle_rad);
}

std::optional<double> JointInterpolator::at(int64_t t) const {
  if (readings_.empty() || t < readings_.front().stamp_us || t > readings_.back().stamp_us) return std::nullopt;
  if (fit_.enabled) {
    Cache cache;
    if (auto q = fitted(double(t), cache)) return q;
  }
  auto it = std::lower_bound(readings_.begin(), readings_.end(), t,
                             [](const EncoderReading& r, int64_t v) { return r.stamp_us < v; });
  if (fit_.enabled) ++counts_.plain;
  return plainAt(size_t(it - readings_.begin()), double(t));
}

bool JointInterpolator::fill(int64_t t0, double dt_s, int n, float* out, bool wrap) const {
  if (n <= 0) return true;
  const double dt_us = dt_s * 1e6;
  const int64_t t_last = t0 + static_cast<int64_t>(std::llround((n - 1) * dt_us));
  if (readings_.empty() || t0 < readings_.front().stamp_us || t_last > readings_.back().stamp_us) return false;
  // Walk the readings once: beams are in time order.
  auto it = std::lower_bound(readings_.begin(), readings_.end(), t0,
                             [](const EncoderReading& r, int64_t v) { return r.stamp_us < v; });
  Cache cache;
  for (int i = 0; i < n; ++i) {
    const double t = double(t0) + i * dt_us;
    while (it != readings_.end() && double(it->stamp_us) < t) ++it;
    if (it == readings_.end()) return false;  // cannot happen given the bracket check
    std::optional<double> qf;
    if (fit_.enabled) {
      qf = fitted(t, cache);
      if (!qf) ++counts_.plain;
    }
    double q = qf ? *qf : plainAt(size_t(it - readings_.begin()), t);
    if (wrap) {
      q = std::fmod(q, 2 * M_PI);
      if (q < 0) q += 2 * M_PI;
      // Just below 2 pi the nearest float is above it: that angle is 0 on the circle.
      if (static_cast<double>(static_cast<float>(q)) >= 2 * M_PI) q = 0.0;
    }
    out[i] = static_cast<float>(q);
  }
  return true;
}

// ---- SweepAssembler ----

SweepAssembler::SweepAssembler(Config c) { reset(c); }

void SweepAssembler::reset(Config c) {
  if (!(c.max_rad > c.min_rad)) throw std::invalid_argument("sweep assembler: need min < max");
  if (c.kind != "nodding" && c.kind != "rotating")
    throw std::invalid_argument("sweep assembler: kind must be 'nodding' or 'rotating'");
  cfg_ = c;
  current_.clear();
  direction_ = 0;
  rot_started_ = false;
}

void SweepAssembler::abort() {
  current_.clear();
  direction_ = 0;
  rot_started_ = false;
}

std::optional<Sweep> SweepAssembler::finish() {
  std::optional<Sweep> out;
  if (current_.lines > 0) {
    bool complete = true;
    if (cfg_.kind == "nodding")
      complete = pass_lo_ <= cfg_.min_rad + cfg_.coverage_tolerance_rad &&
                 pass_hi_ >= cfg_.max_rad - cfg_.coverage_tolerance_rad;
    if (complete) {
      ++completed_;
      out = std::move(current_);
    }
  }
  current_ = Sweep{};
  direction_ = 0;
  return out;
}

std::optional<Sweep> SweepAssembler::push(Line& line) {
  if (line.joint_rad.empty()) throw std::invalid_argument("sweep assembler: line without joint angles");
  const double q0 = line.joint_rad.front(), q1 = line.joint_rad.back();
  std::optional<Sweep> done;
  if (cfg_.kind == "nodding") {
    const double dq = q1 - q0;
    const int dir = std::abs(dq) < cfg_.still_rad ? 0 : (dq > 0 ? 1 : -1);
    if (dir == 0) {
      done = finish();
      line.sweep_id = -1;
      return done;
    }
    if (dir != direction_) {
      done = finish();
      direction_ = dir;
      current_.sweep_id = next_id_++;
      pass_lo_ = std::min(q0, q1);
      pass_hi_ = std::max(q0, q1);
    }
    // A line crossing a limit still counts for coverage with its extreme beams.
    for (float q : line.joint_rad) {
      pass_lo_ = std::min<double>(pass_lo_, q);
      pass_hi_ = std::max<double>(pass_hi_, q);
    }
  } else {
    const double span = cfg_.max_rad - cfg_.min_rad;
    double phase = std::fmod(double(q0) - cfg_.min_rad, 2 * M_PI);
    if (phase < 0) phase += 2 * M_PI;
    long long idx = static_cast<long long>(std::floor(phase / span + 1e-12));
    // Passing the origin of the phase is a boundary too, even when span is the whole circle.
    if (rot_started_ && std::abs(phase - rot_phase_) > M_PI) idx = rot_index_ + 1000;
    rot_phase_ = phase;
    if (!rot_started_) {
      rot_started_ = true;
      rot_index_ = idx;
      // The first sweep starts at the next boundary: a partial revolution is not a sweep.
      current_.clear();
      line.sweep_id = -1;
      return std::nullopt;
    }
    if (idx != rot_index_) {
      const bool had_partial = current_.sweep_id < 0;
      done = had_partial ? std::nullopt : finish();
      if (had_partial) current_ = Sweep{};
      rot_index_ = static_cast<long long>(std::floor(phase / span + 1e-12));
      current_.sweep_id = next_id_++;
    } else if (current_.sweep_id < 0) {
      line.sweep_id = -1;
      return std::nullopt;
    }
  }
  line.sweep_id = current_.sweep_id;
  const int id = current_.sweep_id;
  current_.append(line);
  current_.sweep_id = id;
  return done;
}

// ---- LineAssembler ----

void LineAssembler::addScan(RawScan scan) { pending_.push_back(std::move(scan)); }

std::optional<Line> LineAssembler::next() {
  if (pending_.empty()) return std::nullopt;
  RawScan& s = pending_.front();
  Line line;
  const int n = static_cast<int>(s.ranges_m.size());
  if (n > 0 && !joint_.settled(s.stamp_us + static_cast<int64_t>(std::llround((n - 1) * spec_.beam_time_s * 1e6))))
    return std::nullopt;
  line.joint_rad.resize(n);
  if (!joint_.fill(s.stamp_us, spec_.beam_time_s, n, line.joint_rad.data(), wrap_)) return std::nullopt;
  line.seq = s.seq;
  line.stamp_us = s.stamp_us;
  line.ranges_m = std::move(s.ranges_m);
  line.intensities = std::move(s.intensities);
  line.echo_counts = std::move(s.echo_counts);
  line.echo_ranges_m = std::move(s.echo_ranges_m);
  line.echo_intensities = std::move(s.echo_intensities);
  pending_.pop_front();
  return line;
}

size_t LineAssembler::dropUnbracketable() {
  size_t dropped = 0;
  // Scans older than the readings can never be completed; a long stall of readings is bounded too.
  while (!pending_.empty() && (pending_.front().stamp_us < joint_.earliestStamp() || pending_.size() > 400)) {
    pending_.pop_front();
    ++dropped;
  }
  return dropped;
}

}  // namespace rc::sensors
