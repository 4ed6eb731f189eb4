#pragma once
// The simulated robot in its scene, free of Ice: the clock, the actuator, the laser and the
// buffers of what the hardware produced. The simulator component serves it; benchmarks and tests
// drive it directly.
#include <rc/geometry/kinematics.hpp>
#include <rc/simulation/actuator.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/odometry.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>

#include <condition_variable>
#include <array>
#include <optional>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

namespace rc::simulator {

struct WorldConfig {
  std::shared_ptr<const rc::sim::Scene> scene;
  rc::sim::LaserModel laser;
  rc::sim::ActuatorConfig actuator;
  double reading_period_s = 0.005;  // encoder read-out period
  rc::geometry::KinematicChain chain;
  rc::geometry::Isometry3d T_robot_head = rc::geometry::Isometry3d::Identity();
  rc::geometry::Isometry3d T_world_robot = rc::geometry::Isometry3d::Identity();
  int64_t start_us = 1'000'000;  // simulator clock at start
  double keep_s = 5.0;           // how long scans and readings stay available
  // The moving base: when set, the robot drives on the scene's terrain (T_world_robot is then its
  // start pose, x y yaw) and its encoders and gyro are read every base_period_s.
  std::optional<rc::sim::RobotConfig> robot;
  std::optional<rc::sim::Path> path;  // drive this path from the start (else wait for commands)
  rc::sim::WheelEncoderConfig encoders;
  rc::sim::GyroConfig gyro;
  double base_period_s = 0.02;
};

struct BaseReading {
  int64_t stamp_us = 0;
  int64_t left_ticks = 0, right_ticks = 0;
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();
};

struct Scan {
  int64_t seq = 0;
  int64_t stamp_us = 0;
  std::vector<float> ranges_m;
  std::vector<float> intensities;
  // With laser.multi_echo (else empty): rc::sim::EchoBuffers' layout (kMaxEchoes per beam).
  std::vector<uint8_t> echo_counts;
  std::vector<float> echo_ranges_m;
  std::vector<float> echo_intensities;
};

struct Reading {
  int64_t stamp_us = 0;
  double angle_rad = 0;
};

class World {
 public:
  explicit World(WorldConfig cfg);

  // Produces everything due up to simulated time t_us (scans whose last beam is <= t_us, readings
  // on their grid). Returns the number of scans made.
  int advanceTo(int64_t t_us);
  int64_t now() const;  // the time advanced to
  // When the next scan or reading is due.
  int64_t nextEventUs() const;
  // The stamp of the next laser line to produce: every line before it has been produced.
  int64_t nextScanUs() const;
  // How far a paced clock may run ahead of nextScanUs() so that advancing to it always produces
  // the next line: two line periods and one line's beam sweep.
  int64_t scanSlackUs() const;

  // Actuator commands, taking effect at max(t_us, now()+1). Throw std::invalid_argument.
  void moveTo(int64_t t_us, double angle, double speed);
  void sweep(int64_t t_us, double lo, double hi, double speed);
  void spin(int64_t t_us, double speed);
  void halt(int64_t t_us);

  // Scans with seq > after_seq, waiting up to wait_ms (real time) for one.
  std::vector<std::shared_ptr<const Scan>> scansAfter(int64_t after_seq, int wait_ms, size_t max_count = 80);
  std::vector<Reading> readingsAfter(int64_t after_us);
  // Wakes waiters (shutdown).
  void wakeAll();

  rc::geometry::Isometry3d T_world_laser(int64_t t_us) const;
  rc::geometry::Isometry3d T_world_robot(int64_t t_us) const;
  // The base: speed commands (m/s, rad/s; throws std::invalid_argument), raw readings.
  void setBaseSpeed(int64_t t_us, double advance_m_s, double rotation_rad_s);
  std::vector<BaseReading> baseReadingsAfter(int64_t after_us);
  bool hasBase() const { return robot_ != nullptr; }
  const WorldConfig& config() const { return cfg_; }
  const rc::sim::Scene& scene() const { return *cfg_.scene; }
  int64_t scansProduced() const;
  // Scans a client asked for in order after they had left the kept history (keep_s): lost unread.
  int64_t scansExpired() const;

 private:
  int64_t commandTime(int64_t t_us) const;
  rc::geometry::Isometry3d robotPoseLocked(int64_t t_us) const;
  static std::array<double, 6> toXyzRpyOf(const rc::geometry::Isometry3d& T);
  WorldConfig cfg_;
  std::unique_ptr<rc::sim::SimulatedLaser> laser_;
  mutable std::mutex mutex_;  // guards actuator_, buffers, clocks
  std::condition_variable cv_;
  rc::sim::ActuatorModel actuator_;
  int64_t now_us_;
  int64_t next_scan_us_;
  int64_t next_reading_us_;
  int64_t seq_ = 0;
  int64_t scans_expired_ = 0;
  bool woken_ = false;
  std::deque<std::shared_ptr<const Scan>> scans_;
  std::deque<Reading> readings_;
  std::unique_ptr<rc::sim::RobotSim> robot_;
  std::unique_ptr<rc::sim::WheelEncoderSim> encoders_;
  std::unique_ptr<rc::sim::GyroSim> gyro_;
  int64_t next_base_us_ = 0;
  std::deque<BaseReading> base_readings_;
};

}  // namespace rc::simulator
