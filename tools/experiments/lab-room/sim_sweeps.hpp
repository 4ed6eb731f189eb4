#pragma once
// Fused sweeps made in-process from the simulator's models for mapping experiments: the Robex
// drives a path (rc::sim::RobotSim on the scene's terrain), stops at every `scan` marker, the
// nodding UTM-30LX (rig of etc/rigs/nodding.conf) tilts through one pass while the robot stands
// still, and each return is placed in the world with the noisy wheel odometry
// (rc::sim::WheelOdometrySim, Robex typical slip and radius errors) at the beam's stamp and the
// quantised motor encoder angle, as the fusion component would. Colour and temperature come
// from the scene's appearance at the true hit (the cameras are not simulated here); temperature
// is kept where the incidence is within 45 deg and the range within 8 m.
#include <rc/mapping/sweep.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rc::experiments {

struct SimSweepConfig {
  std::string scene_file;          // etc/scenes/lab-room.scene
  std::string path_file;           // etc/scenes/lab-room-24.path
  std::string path_text;           // if not empty: this path text instead of the file's
  double tilt_min_rad = -1.5;      // one pass from min to max (alternating direction per scan)
  double tilt_max_rad = 1.5;
  double tilt_speed_rad_s = 0.75;  // 4 s per pass, 160 lines of 1081 beams
  double settle_s = 0.5;           // after the scan marker before the pass starts
  int beam_stride = 1;             // keep every n-th beam (smaller files for tests)
  int max_scans = 0;               // 0 = all scan markers of the path
  int sub_rays = 7;                // laser footprint samples (1 = thin ray, faster)
  uint64_t seed = 1;               // laser noise and odometry noise
  double odometry_noise_scale = 1.0;  // multiplies the Robex's typical slip and radius errors
  int threads = 2;
  std::string key() const;         // everything that changes the output, for caching
};

struct SimSweeps {
  std::vector<rc::mapping::Sweep> sweeps;
  std::vector<Eigen::Isometry3d> truth;  // true T_world_robot at each sweep's start_us
  std::vector<double> turn_rad;          // true heading change since the previous sweep
};

// progress(i, n) after each sweep. Throws std::runtime_error (scene/path errors included).
SimSweeps simulateSweeps(const SimSweepConfig& cfg, const std::function<void(int, int)>& progress = {});

// Cache: DIR/sweep_NNNNNN.ply, DIR/truth.txt (sweep_id, 12 numbers, turn) and DIR/key.txt.
// loadCached returns false when DIR is missing, incomplete or made with another key.
void saveSweeps(const std::string& dir, const SimSweepConfig& cfg, const SimSweeps& s);
bool loadCached(const std::string& dir, const SimSweepConfig& cfg, SimSweeps& out);

}  // namespace rc::experiments
