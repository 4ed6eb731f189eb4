#pragma once
// The records' bodies: plain value structs mirroring the Slice messages (interfaces/RcLaser.ice,
// RcCamera.ice, RcOdometry.ice) without depending on Ice, and their binary encoding.
// Encoding: fields in declaration order, little-endian; a sequence is u32 count then the elements;
// a string is u32 bytes then the bytes. decode() checks every length against what is left and
// throws RecordingError naming the message and field.
#include <rc/recording/format.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace rc::recording {

struct LaserLineMsg {
  static constexpr Stream kStream = Stream::LaserLine;
  int64_t stamp_us = 0;  // beam 0
  int64_t seq = 0;
  int32_t sweep_id = -1;
  float beam_time_s = 0, angle_min_rad = 0, angle_step_rad = 0;
  std::vector<float> ranges_m, intensities, joint_rad;
  // Multi-echo columns (rc::LaserLine's; all three empty without multi-echo): echo_counts per
  // beam (0..kMaxEchoesPerBeam), and kMaxEchoesPerBeam slots per beam (beam i, echo e at 3i + e)
  // of the echoes' ranges (m) and intensities, nearest first, 0 past the count.
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m, echo_intensities;
};
constexpr size_t kMaxEchoesPerBeam = 3;

struct SweepReadyMsg {
  static constexpr Stream kStream = Stream::SweepReady;
  int32_t sweep_id = 0;
  int32_t lines = 0;
  int64_t start_us = 0, end_us = 0;
};

struct Intrinsics {
  int32_t width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0, k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
};

struct RgbFrameMsg {
  static constexpr Stream kStream = Stream::RgbFrame;
  int64_t stamp_us = 0;
  int64_t frame_id = 0;
  Intrinsics intrinsics;
  std::vector<uint8_t> bgr;  // width * height * 3
};

struct ThermalFrameMsg {
  static constexpr Stream kStream = Stream::ThermalFrame;
  int64_t stamp_us = 0;
  int64_t frame_id = 0;
  Intrinsics intrinsics;
  float pan_rad = 0;
  std::vector<float> temperature_c;  // width * height
};

struct OdometryMsg {
  static constexpr Stream kStream = Stream::Odometry;
  int64_t stamp_us = 0;
  int64_t seq = 0;
  std::string source;  // "wheel", "gyro3d"
  double x = 0, y = 0, z = 0, qw = 1, qx = 0, qy = 0, qz = 0;
  double vx = 0, vy = 0, vz = 0, wx = 0, wy = 0, wz = 0;
  std::vector<double> covariance;  // 6x6 row-major or empty
};

// Row-major 3x4 [R | t], metres, as rc::Pose.
using Pose34 = std::array<double, 12>;

struct TruthPoseMsg {
  static constexpr Stream kStream = Stream::TruthPose;
  int64_t stamp_us = 0;
  std::string frame = "robot";  // T_world_<frame>
  Pose34 T_world_frame{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
};

struct LaserInfoMsg {
  static constexpr Stream kStream = Stream::LaserInfo;
  int64_t stamp_us = 0;  // when it was read
  std::string model, driver;
  int32_t beams = 0;
  float angle_min_rad = 0, angle_step_rad = 0, beam_time_s = 0, line_period_s = 0, range_min_m = 0, range_max_m = 0;
  std::string kind;  // "nodding" or "rotating"
  Pose34 T_head_joint{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  double axis_x = 0, axis_y = 0, axis_z = 1;
  Pose34 T_joint_laser{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
};

struct MetaMsg {
  static constexpr Stream kStream = Stream::Meta;
  int64_t stamp_us = 0;
  std::string key, value;
};

std::vector<uint8_t> encode(const LaserLineMsg& m);
std::vector<uint8_t> encode(const SweepReadyMsg& m);
std::vector<uint8_t> encode(const RgbFrameMsg& m);
std::vector<uint8_t> encode(const ThermalFrameMsg& m);
std::vector<uint8_t> encode(const OdometryMsg& m);
std::vector<uint8_t> encode(const TruthPoseMsg& m);
std::vector<uint8_t> encode(const LaserInfoMsg& m);
std::vector<uint8_t> encode(const MetaMsg& m);

// decode<T>(bytes): the message, or RecordingError if the bytes are not a whole, valid T.
template <class T>
T decode(const uint8_t* data, size_t n);
template <class T>
T decode(const std::vector<uint8_t>& b) {
  return decode<T>(b.data(), b.size());
}

// The stamp each message carries (the record's stamp).
inline int64_t stampOf(const LaserLineMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const SweepReadyMsg& m) { return m.end_us; }
inline int64_t stampOf(const RgbFrameMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const ThermalFrameMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const OdometryMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const TruthPoseMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const LaserInfoMsg& m) { return m.stamp_us; }
inline int64_t stampOf(const MetaMsg& m) { return m.stamp_us; }

}  // namespace rc::recording
