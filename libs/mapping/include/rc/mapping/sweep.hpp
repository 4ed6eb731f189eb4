#pragma once
// A fused sweep as the mapper sees it (the fields of rc::FusedSweep that mapping uses), its PLY
// file (docs/fusion-algorithms.md, "Fused sweep file", and docs/mapping.md), and the sources that
// feed the offline pipeline one sweep at a time.
#include <rc/io/fused_schema.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::mapping {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct MappingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Flag bits of a point: rc::io::FusedFlag (rc/io/fused_schema.hpp).
using rc::io::FusedFlag;

struct Sweep {
  int sweep_id = 0;
  int64_t start_us = 0;
  int64_t end_us = 0;
  // Odometry poses of the robot at start_us and end_us (odometry world frame).
  Eigen::Isometry3d T_world_robot_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_robot_end = Eigen::Isometry3d::Identity();
  float hot_threshold_c = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> xyz_world;  // odometry world frame, m (motion-compensated)
  std::vector<uint8_t> rgb;                // 3 per point; meaningful where FlagRgb
  std::vector<float> temperature_c;        // NaN where unobserved
  std::vector<uint8_t> flags;              // FusedFlag bits, empty = none known
  // Beam stamps, us (the fusion's; empty = unknown). The mapper corrects the motion within a
  // sweep by them (MapperConfig::deskew); without them a sweep keeps the shape fusion gave it.
  std::vector<int64_t> stamps_us;
  // Optional odometry covariance of the motion since the previous sweep, 6x6 over
  // (x y z roll pitch yaw) in the previous sweep's robot frame; absent in the PLY format (the
  // mapper then uses its motion model).
  std::optional<Matrix6d> odometry_covariance;

  size_t size() const { return xyz_world.size(); }
  // Throws MappingError if the columns differ in length or a pose is not finite.
  void validate() const;
  // The points in the robot frame at start_us (T_world_robot_start^-1 * xyz_world): the frame the
  // mapper estimates a pose for.
  std::vector<Eigen::Vector3f> pointsInSweepFrame() const;
};

// Reads a fused-sweep PLY (header line `rc-fused-sweep 1`). Throws MappingError naming the file
// and what is missing; rc::io::CloudError for I/O and PLY syntax.
Sweep readSweepPly(const std::string& path);
// Writes the format (x y z, red green blue, temperature, flags; the other per-point properties of
// the format are written as NaN/0 when the Sweep does not carry them).
void writeSweepPly(const std::string& path, const Sweep& sweep);

// 3x4 row-major numbers <-> pose.
Eigen::Isometry3d poseFrom12(const double* m);
void poseTo12(const Eigen::Isometry3d& T, double* m);

// Where sweeps come from: a directory of PLYs now; a recording reader plugs in the same way.
class SweepSource {
 public:
  virtual ~SweepSource() = default;
  // Number of sweeps if known (for the progress bar), else -1.
  virtual int count() const = 0;
  // The next sweep, or nullopt at the end. Throws on a bad file (MappingError / CloudError).
  virtual std::optional<Sweep> next() = 0;
};

// Every `*.ply` in `dir` (sorted by name; sweep_NNNNNN.ply sorts in order). Throws MappingError if
// the folder does not exist or holds no PLY.
std::unique_ptr<SweepSource> openSweepDirectory(const std::string& dir);

// A factory for other inputs (e.g. recordings): returns a source if it recognises `path`, else
// nullptr. registerSweepSourceFactory adds one; openSweepSource tries them, then a directory.
using SweepSourceFactory = std::function<std::unique_ptr<SweepSource>(const std::string& path)>;
void registerSweepSourceFactory(SweepSourceFactory f);
std::unique_ptr<SweepSource> openSweepSource(const std::string& path);

}  // namespace rc::mapping
