#pragma once
// Plain value types of the 3D laser: what a 2D laser gives, what the actuator reports, and the
// lines and sweeps that laser3d assembles from both. SI units; stamps in microseconds.
#include <cstdint>
#include <string>
#include <vector>

namespace rc::sensors {

// Echoes per beam a multi-echo laser reports at most (UTM-30LX: 3).
inline constexpr int kMaxEchoes = 3;

struct LaserSpec {
  std::string model = "UTM-30LX";
  int beams = 1081;
  double angle_min_rad = -2.356194490192345;  // -135 deg
  double angle_step_rad = 0.004363323129985824;  // 0.25 deg
  double beam_time_s = 0.025 / 1440.0;         // one rotation of the mirror = 1440 steps
  double line_period_s = 0.025;
  double range_min_m = 0.023;
  double range_max_m = 30.0;

  double beamAngle(int i) const { return angle_min_rad + i * angle_step_rad; }
  void validate() const;
};

// One 2D scan as the laser delivers it. ranges_m[i] == 0 means no return.
struct RawScan {
  int64_t seq = 0;
  int64_t stamp_us = 0;  // beam 0
  std::vector<float> ranges_m;
  std::vector<float> intensities;
  // Multi-echo (empty when the laser gives none): per beam its echoes (0..kMaxEchoes), and
  // kMaxEchoes slots per beam (beam i, echo e at i * kMaxEchoes + e) of their ranges (m) and
  // intensities, nearest first, 0 past the count. ranges_m keeps the laser's primary return.
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m;
  std::vector<float> echo_intensities;  // empty or as echo_ranges_m
};

struct EncoderReading {
  int64_t stamp_us = 0;
  double angle_rad = 0.0;
};

// A scan with the joint angle of every beam.
struct Line {
  int64_t seq = 0;
  int64_t stamp_us = 0;
  int sweep_id = -1;  // -1: not part of a sweep
  std::vector<float> ranges_m;
  std::vector<float> intensities;
  std::vector<float> joint_rad;
  // Multi-echo (empty when the laser gives none): per beam its echoes (0..kMaxEchoes), and
  // kMaxEchoes slots per beam (beam i, echo e at i * kMaxEchoes + e) of their ranges (m) and
  // intensities, nearest first, 0 past the count. ranges_m keeps the laser's primary return.
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m;
  std::vector<float> echo_intensities;  // empty or as echo_ranges_m
};

// A complete sweep, line-major: element (l, b) at l * beams + b.
struct Sweep {
  int sweep_id = -1;
  int lines = 0;
  int beams = 0;
  std::vector<int64_t> line_stamps_us;
  std::vector<int64_t> line_seqs;
  std::vector<float> ranges_m;
  std::vector<float> intensities;
  std::vector<float> joint_rad;
  // Multi-echo, as Line's, per grid element (element k's echo e at k * kMaxEchoes + e); kept
  // only while every line appended has them (else empty).
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m;
  std::vector<float> echo_intensities;

  void clear();
  void append(const Line& line);
};

}  // namespace rc::sensors
