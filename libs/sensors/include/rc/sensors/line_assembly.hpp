#pragma once
// Turning raw scans and actuator readings into lines with a joint angle per beam, and lines into
// sweeps.
#include <rc/sensors/laser_types.hpp>

#include <cstdint>
#include <deque>
#include <optional>

namespace rc::sensors {

// De-quantising the joint angle. An encoder reads the joint in steps of its resolution, so plain
// interpolation between two readings follows a staircase: up to half a step off (1.5 mrad steps on
// the rotating rig: ~0.3 thermal pixels at 2 m). With the fit enabled, the angle at t is the value
// at t of a least-squares line through the readings within +-half_window_s of t (the table turns
// at constant speed: the steps' errors average out), or of a quadratic if the line does not fit
// (a nodding joint's reversal at constant deceleration), on the full window and then on half of
// it. A fit is accepted only when every reading lies within
//   max_residual_rad + max_residual_quanta * resolution_rad
// of it (a smooth motion seen through the quantiser); otherwise, or with fewer than min_readings
// readings on either side of t, the plain interpolation between the two bracketing readings is
// used. With the fit, a line is complete only once the readings reach half_window_s past its last
// beam (that much more latency).
struct JointFitConfig {
  bool enabled = false;
  double half_window_s = 0.15;
  double resolution_rad = 0.0;        // the encoder's step (Rig.Actuator.EncoderResolution)
  double max_residual_quanta = 0.75;  // quantisation alone leaves <= 0.5 step (+ the fit's own error)
  double max_residual_rad = 2e-5;     // absolute part (float readings, an unquantised encoder)
  int min_readings = 3;               // per side of t
  // Throws std::invalid_argument on a bad value.
  void validate() const;
};

// Keeps recent encoder readings and gives the joint angle at any time they bracket, by linear
// interpolation between the two readings around it, or (JointFitConfig) by a local fit.
class JointInterpolator {
 public:
  explicit JointInterpolator(double keep_s = 5.0, JointFitConfig fit = {});

  // Readings must come in increasing stamp order; older or equal stamps are ignored.
  void add(const EncoderReading& r);
  int64_t latestStamp() const { return readings_.empty() ? INT64_MIN : readings_.back().stamp_us; }
  int64_t earliestStamp() const { return readings_.empty() ? INT64_MAX : readings_.front().stamp_us; }
  bool empty() const { return readings_.empty(); }
  const JointFitConfig& fitConfig() const { return fit_; }
  void setFit(const JointFitConfig& fit);
  // True when the readings reach far enough past t for the angle at t to be final (t itself
  // without the fit, t + half_window_s with it).
  bool settled(int64_t t_us) const;

  // Angle at t; nullopt if t is not bracketed by two readings (or equal to one).
  std::optional<double> at(int64_t t_us) const;

  // Angles of n beams at t0 + i * dt_s into out; false unless all are bracketed. With wrap, the
  // angles are given in [0, 2 pi) (a rotating table's unwrapped angle grows without bound, which a
  // float could not hold precisely).
  bool fill(int64_t t0_us, double dt_s, int n, float* out, bool wrap = false) const;

  // Counters since construction (diagnostics): angles given by a line fit, a quadratic fit, or
  // the plain interpolation (with the fit enabled: too few readings, or motion not smooth). The
  // const queries update them: do not call them concurrently without a lock.
  struct Counts {
    long long line = 0, quadratic = 0, plain = 0;
  };
  Counts counts() const { return counts_; }

 private:
  struct Fit {
    bool ok = false;
    int64_t t_ref = 0;
    double q_ref = 0, c0 = 0, c1 = 0, c2 = 0;
    int kind = 0;  // 1 line, 2 quadratic
    double eval(double t_us) const {
      const double x = (t_us - double(t_ref)) * 1e-6;
      return q_ref + c0 + x * (c1 + x * c2);
    }
  };
  // Fits the readings [i0, i1) (line, then quadratic); ok = false if neither passes the test.
  Fit fitRange(size_t i0, size_t i1) const;
  // The angle at t (double us) with the fit; nullopt when the plain interpolation must be used.
  // cache: the last fits' index ranges (fill's beams share them).
  struct Cache {
    size_t i0 = 0, i1 = 0, h0 = 0, h1 = 0;
    bool have = false, have_half = false;
    Fit full, half;
  };
  std::optional<double> fitted(double t_us, Cache& cache) const;
  double plainAt(size_t it, double t_us) const;

  std::deque<EncoderReading> readings_;
  int64_t keep_us_;
  JointFitConfig fit_;
  mutable Counts counts_;
};

// Groups lines into sweeps.
//  - nodding: a sweep is one monotonic pass of the joint between the two angles; it ends where the
//    joint reverses or stops. A pass that did not cover [min, max] (within tolerance) is dropped.
//  - rotating: a sweep spans (max - min) of table angle, starting where the angle passes
//    min + k (max - min) (angles in [0, 2 pi), max - min dividing 2 pi or equal to it).
class SweepAssembler {
 public:
  struct Config {
    std::string kind = "nodding";
    double min_rad = -0.5;
    double max_rad = 0.5;
    double coverage_tolerance_rad = 0.02;  // nodding: how close to the ends a pass must come
    double still_rad = 1e-5;                // joint motion within one line below this is "stopped"
  };

  explicit SweepAssembler(Config c);
  void reset(Config c);

  // Assigns line.sweep_id and accumulates; returns a sweep when this line completed one.
  std::optional<Sweep> push(Line& line);
  // Drops the sweep in progress (e.g. on stop()).
  void abort();
  int completed() const { return completed_; }

 private:
  std::optional<Sweep> finish();
  Config cfg_;
  Sweep current_;
  int next_id_ = 0;
  int completed_ = 0;
  int direction_ = 0;  // nodding: +1 / -1 of the pass in progress, 0 none
  double pass_lo_ = 0, pass_hi_ = 0;
  long long rot_index_ = 0;
  double rot_phase_ = 0;
  bool rot_started_ = false;
};

// Assembles lines: holds scans until the joint readings bracket their last beam (with the joint
// fit: until they reach half_window_s past it).
class LineAssembler {
 public:
  LineAssembler(LaserSpec spec, double keep_s = 5.0, bool wrap = false, JointFitConfig fit = {})
      : spec_(spec), joint_(keep_s, fit), wrap_(wrap) {}
  void setWrap(bool wrap) { wrap_ = wrap; }
  // The joint-angle fit (JointFitConfig); applies to lines not yet given out.
  void setJointFit(const JointFitConfig& fit) { joint_.setFit(fit); }
  void addReading(const EncoderReading& r) { joint_.add(r); }
  void addScan(RawScan scan);
  // The next line whose joint angles are known, if any.
  std::optional<Line> next();
  // Scans waiting for readings.
  size_t pending() const { return pending_.size(); }
  // Drops scans older than what the readings can still cover (e.g. after a gap).
  size_t dropUnbracketable();
  const JointInterpolator& joint() const { return joint_; }

 private:
  LaserSpec spec_;
  JointInterpolator joint_;
  bool wrap_ = false;
  std::deque<RawScan> pending_;
};

}  // namespace rc::sensors
