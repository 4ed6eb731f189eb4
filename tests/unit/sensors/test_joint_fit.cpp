// JointFitConfig: de-quantising encoder readings by a local least-squares fit. Readings are a
// known motion (constant speed, or a nodding reversal at constant deceleration) passed through a
// quantiser q * round(angle / q), as the simulator's encoder and a real incremental encoder give;
// the true angle is the closed form, so the errors are exact.
#include <rc/sensors/line_assembly.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <vector>

namespace {

using rc::sensors::JointFitConfig;
using rc::sensors::JointInterpolator;
using rc::sensors::LaserSpec;
using rc::sensors::LineAssembler;
using rc::sensors::RawScan;

constexpr double kQ = 0.00153398;  // the rotating rig's encoder step (2 pi / 4096)

JointFitConfig fitOn(double q = kQ) {
  JointFitConfig f;
  f.enabled = true;
  f.resolution_rad = q;
  return f;
}

double quantise(double a, double q) { return q > 0 ? q * std::round(a / q) : a; }

void addReadings(JointInterpolator& j, const std::function<double(double)>& angle, double q, int64_t from_us,
                 int64_t to_us, int64_t step_us = 5'000) {
  for (int64_t t = from_us; t <= to_us; t += step_us) j.add({t, quantise(angle(t * 1e-6), q)});
}

struct Errors {
  double max = 0, rms = 0;
};

Errors errorsOver(const JointInterpolator& j, const std::function<double(double)>& angle, int64_t from_us,
                  int64_t to_us, int64_t step_us = 173) {
  Errors e;
  int n = 0;
  for (int64_t t = from_us; t <= to_us; t += step_us) {
    const auto q = j.at(t);
    EXPECT_TRUE(q.has_value()) << t;
    if (!q) continue;
    const double d = *q - angle(t * 1e-6);
    e.max = std::max(e.max, std::abs(d));
    e.rms += d * d;
    ++n;
  }
  e.rms = std::sqrt(e.rms / std::max(1, n));
  return e;
}

TEST(JointFit, RecoversAQuantisedRampWellUnderTheQuantum) {
  // Several speeds, including 6 rpm (2.05 quanta per 5 ms reading: the staircase's error drifts
  // slowly, the hard case for averaging) and speeds below one quantum per reading.
  for (double w : {0.6283185, 0.2, -1.1, 3.7}) {
    auto angle = [w](double t) { return 0.37 + w * t; };
    JointInterpolator plain(10.0), fit(10.0, fitOn());
    addReadings(plain, angle, kQ, 0, 3'000'000);
    addReadings(fit, angle, kQ, 0, 3'000'000);
    const Errors ep = errorsOver(plain, angle, 500'000, 2'500'000);
    const Errors ef = errorsOver(fit, angle, 500'000, 2'500'000);
    // Plain interpolation follows the staircase (the test could fail: its error is large) ...
    EXPECT_GT(ep.max, 0.3 * kQ) << w;
    EXPECT_GT(ep.rms, 0.1 * kQ) << w;
    // ... the fit is well under the quantum everywhere.
      // Measured: max 0.025..0.044, rms 0.009..0.020 quanta (plain: max 0.50, rms 0.21..0.27).
    EXPECT_LT(ef.max, 0.08 * kQ) << w;
    EXPECT_LT(ef.rms, 0.03 * kQ) << w;
    EXPECT_GT(fit.counts().line, 0) << w;
    EXPECT_EQ(fit.counts().plain, 0) << w;
  }
}

TEST(JointFit, FillUsesTheFitPerBeamAndWraps) {
  const LaserSpec spec;
  const double w = 0.6283185;
  auto angle = [w](double t) { return 6.2 + w * t; };  // crosses 2 pi in the line below
  JointInterpolator fit(10.0, fitOn());
  addReadings(fit, angle, kQ, 0, 1'000'000);
  std::vector<float> out(size_t(spec.beams));
  const int64_t t0 = 500'000;
  ASSERT_TRUE(fit.fill(t0, spec.beam_time_s, spec.beams, out.data(), /*wrap=*/true));
  for (int i = 0; i < spec.beams; ++i) {
    const double truth = angle((t0 + i * spec.beam_time_s * 1e6) * 1e-6);
    ASSERT_GE(out[size_t(i)], 0.0f);
    ASSERT_LT(double(out[size_t(i)]), 2 * M_PI);
    ASSERT_NEAR(std::remainder(double(out[size_t(i)]) - truth, 2 * M_PI), 0.0, 0.1 * kQ) << i;
  }
}

// A nodding joint: +v, decelerating at A through the reversal at t_r, then -v.
struct Nod {
  double v = 0.5, A = 20.0, t_r = 1.0, q_r = 0.8;
  double operator()(double t) const {
    const double tb = v / A;  // half the reversal's duration
    const double d = t - t_r;
    if (std::abs(d) <= tb) return q_r - 0.5 * A * d * d;
    return q_r - 0.5 * A * tb * tb - v * (std::abs(d) - tb);
  }
};

TEST(JointFit, AReversalIsNotSmeared) {
  const Nod nod;
  JointInterpolator plain(10.0), fit(10.0, fitOn());
  addReadings(plain, nod, kQ, 0, 2'000'000);
  addReadings(fit, nod, kQ, 0, 2'000'000);
  // Around the reversal (where a line fit over 0.3 s would be off by ~A h^2 / 4 = 0.1 rad) the
  // error stays at the plain interpolation's bound: half a step plus the chord error A dt^2 / 8.
  const double bound = 0.5 * kQ + nod.A * 25e-6 / 8 + 1e-7;
  const Errors near = errorsOver(fit, nod, 700'000, 1'300'000, 97);
  EXPECT_LT(near.max, bound);
  const Errors near_plain = errorsOver(plain, nod, 700'000, 1'300'000, 97);
  EXPECT_LE(near.rms, near_plain.rms * 1.05);
  // Away from it (constant speed within the window) the fit is well under the quantum again.
  const Errors far1 = errorsOver(fit, nod, 300'000, 600'000);
  const Errors far2 = errorsOver(fit, nod, 1'400'000, 1'700'000);
  EXPECT_LT(far1.max, 0.1 * kQ);
  EXPECT_LT(far2.max, 0.1 * kQ);
  const auto c = fit.counts();
  EXPECT_GT(c.line, 0);
  EXPECT_GT(c.quadratic + c.plain, 0);  // the reversal itself: not a line
}

TEST(JointFit, ExactReadingsStayExact) {
  // An unquantised encoder (resolution 0): a ramp is fitted exactly, like the plain interpolation.
  auto angle = [](double t) { return -0.4 + 0.73 * t; };
  JointInterpolator fit(10.0, fitOn(0.0));
  addReadings(fit, angle, 0.0, 0, 1'000'000);
  const Errors e = errorsOver(fit, angle, 200'000, 800'000);
  EXPECT_LT(e.max, 1e-9);
}

TEST(JointFit, MotionThatIsNotSmoothFallsBackToPlainInterpolation) {
  // The plain test's non-linear sequence, densified: jumps far above the tolerance, so no fit
  // passes and each query uses the two readings around it.
  JointInterpolator fit(10.0, fitOn());
  const double vals[] = {0.0, 1.0, 5.0, -3.0, 2.0, 7.0, -1.0, 4.0, 0.5, 6.0};
  for (int k = 0; k < 10; ++k) fit.add({k * 10'000, vals[k]});
  for (int k = 0; k + 1 < 10; ++k)
    for (int64_t d : {1'000, 5'000, 9'000}) {
      const double s = d / 10'000.0;
      ASSERT_NEAR(*fit.at(k * 10'000 + d), vals[k] + s * (vals[k + 1] - vals[k]), 1e-12) << k << ' ' << d;
    }
  EXPECT_EQ(fit.counts().line + fit.counts().quadratic, 0);
  // Too few readings on a side (the first 5 ms of the history) is plain interpolation too.
  JointInterpolator few(10.0, fitOn());
  auto angle = [](double t) { return 0.1 + 0.6 * t; };
  addReadings(few, angle, kQ, 0, 500'000);
  (void)few.at(2'000);
  EXPECT_EQ(few.counts().plain, 1);
}

TEST(JointFit, LineAssemblerWaitsForTheWindowPastTheLastBeam) {
  const LaserSpec spec;  // last beam 18.75 ms after the stamp
  JointFitConfig f = fitOn();
  f.half_window_s = 0.1;
  LineAssembler la(spec, 5.0, false, f);
  auto angle = [](double t) { return 0.2 + 0.6283185 * t; };
  RawScan s;
  s.seq = 3;
  s.stamp_us = 1'000'000;
  s.ranges_m.assign(size_t(spec.beams), 2.0f);
  la.addScan(s);
  for (int64_t t = 0; t <= 1'115'000; t += 5'000) la.addReading({t, quantise(angle(t * 1e-6), kQ)});
  EXPECT_FALSE(la.next().has_value());  // bracketed, but 1.115 s < last beam + window = 1.11875 s
  la.addReading({1'120'000, quantise(angle(1.12), kQ)});
  auto line = la.next();
  ASSERT_TRUE(line.has_value());
  for (int i = 0; i < spec.beams; ++i)
    ASSERT_NEAR(line->joint_rad[size_t(i)], angle((s.stamp_us + i * spec.beam_time_s * 1e6) * 1e-6), 0.1 * kQ) << i;
}

TEST(JointFit, BadSettingsAreRefused) {
  JointFitConfig f = fitOn();
  f.half_window_s = 0;
  EXPECT_THROW(JointInterpolator(5.0, f), std::invalid_argument);
  f = fitOn();
  f.min_readings = 0;
  EXPECT_THROW(JointInterpolator(5.0, f), std::invalid_argument);
  f = fitOn(0.0);
  f.max_residual_rad = 0;
  EXPECT_THROW(JointInterpolator(5.0, f), std::invalid_argument);
  f = fitOn();
  f.resolution_rad = NAN;
  EXPECT_THROW(JointInterpolator(5.0, f), std::invalid_argument);
  JointInterpolator j;
  EXPECT_THROW(j.setFit(f), std::invalid_argument);
  f.enabled = false;  // a disabled fit is not checked
  EXPECT_NO_THROW(j.setFit(f));
}

}  // namespace
