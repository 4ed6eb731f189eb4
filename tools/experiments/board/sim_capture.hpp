#pragma once
// In-process capture for the fusion experiments: the whole simulated robot (libs/simulation's World: scene,
// rotating laser table, tracked base on its path, wheel encoders and gyro) plus the thermal and
// RGB cameras rendered at their true poses, turned into what the desktop side receives (laser
// lines with joint angles, gyro-based 3D odometry, stamped frames with their pan angle), and the
// ground truth the experiments score against. No Ice: the rig comes from an etc/rigs/*.conf file
// read with rc::geometry::PropertiesFile (the same keys and rules the components read).
//
// With CaptureConfig::rig_truth set (the experiments' way: sim_rig.hpp's assembleRig), the
// simulated robot is that rig as assembled: the laser turns with the true chain on the true head,
// the cameras render through the true lenses at the true mounts, the thermal frames carry the
// camera's clock (stamp = exposure + the offset) and the pan encoder's reading, the thermal sensor
// is a real one (realThermalSensor: non-uniformity, drift between flat-field corrections). The
// Capture's rig fields are then the TRUE rig: the renderer's, for scoring and diagnostics only;
// a pipeline takes its rig from calibration (sim_calibration.hpp).
#include "sim_rig.hpp"

#include <rc/fusion/fusion.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/sensors/laser_types.hpp>
#include <rc/sensors/line_assembly.hpp>
#include <rc/simulation/render.hpp>
#include <rc/simulation/scene.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rc::experiments {

struct CaptureConfig {
  std::string scene_file;
  std::string path_file;  // robot path (kenaf); empty = standing at the origin
  std::string rig_file;   // etc/rigs/rotating.conf
  std::vector<std::pair<std::string, std::string>> rig_overrides;  // keys set after reading it
  double table_speed_rad_s = 2 * 3.14159265358979323846 / 10.0;  // 6 rpm
  double thermal_fps = 8.0;
  double rgb_fps = 0.0;  // 0 = no RGB frames
  // Pan of the thermal table: fixed at pan_rad, or (pan_sweep_rad > 0) a triangle wave of that
  // amplitude about pan_rad with pan_sweep_period_s.
  double pan_rad = 0.0;
  double pan_sweep_rad = 0.0;
  double pan_sweep_period_s = 8.0;
  // Set: the pan table's true angle at a time (rad; e.g. a simulated pan actuator's profile, the
  // demo's tracking pan); replaces pan_rad and the triangle.
  std::function<double(std::int64_t)> pan_at_us;
  std::uint64_t seed = 1;
  bool odometry_noise = true;
  bool laser_noise = true;
  bool laser_echoes = false;  // the laser's echoes too (Line::echo_*; the primary return is the same)
  // Capture window in simulator time (us); data before t_begin is simulated but not kept.
  std::int64_t t_begin_us = 0;
  std::int64_t t_end_us = 0;
  bool beam_truth = false;  // ray-cast every beam's centre ray from the true laser pose
  int thermal_samples_per_axis = 3;  // footprint integration (thermal.hpp)
  bool scan_marks = true;  // fill Capture::scan_marks (a dry run of the robot over the whole path)
  // The rig as assembled (replaces the rig file's mounts, chain and lenses; the file still gives
  // the actuator's limits), its thermal clock offset, pan quantisation and a real thermal sensor.
  std::optional<RigTruth> rig_truth;
  bool thermal_clock_offset = true;  // with rig_truth: stamps carry the offset (false: diagnostic)
  // The table angle per beam from the quantised encoder readings: a local fit (as laser3d does,
  // Laser3D.JointFit*); resolution_rad 0 = the rig's Rig.Actuator.EncoderResolution.
  rc::sensors::JointFitConfig joint_fit = defaultJointFit();
  static rc::sensors::JointFitConfig defaultJointFit() {
    rc::sensors::JointFitConfig f;
    f.enabled = true;
    return f;
  }
};

struct OdomSample {
  std::int64_t stamp_us = 0;
  Eigen::Isometry3d T_odom_robot = Eigen::Isometry3d::Identity();  // gyro-based 3D odometry
  Eigen::Isometry3d T_odom_robot_wheel = Eigen::Isometry3d::Identity();
  // Diagnostic: the same gyro and wheel readings integrated taking each gyro sample as the mean
  // rate over its own period (the simulator's GyroSim definition), where rc::sensors::GyroOdometry
  // averages two consecutive samples (a trapezoid: half a sample of lag for such a gyro).
  Eigen::Isometry3d T_odom_robot_period = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_robot_true = Eigen::Isometry3d::Identity();
};

struct ThermalShot {
  std::int64_t id = 0, stamp_us = 0;  // stamp: the camera's clock (exposure + clock offset)
  std::int64_t exposure_us = 0;       // when it was truly taken (truth)
  double pan_rad = 0;                 // the pan encoder's reading
  double pan_true_rad = 0;
  std::vector<float> celsius;  // width * height
  Eigen::Isometry3d T_world_optical_true = Eigen::Isometry3d::Identity();
};

struct RgbShot {
  std::int64_t id = 0, stamp_us = 0;
  std::vector<std::uint8_t> bgr;
  Eigen::Isometry3d T_world_optical_true = Eigen::Isometry3d::Identity();
};

// Truth of one beam's centre ray (beam_truth): the primitive hit (-1 none) and the world point.
struct BeamTruth {
  int primitive = -1;
  float x = 0, y = 0, z = 0;
  float emissivity = 0;     // normal emissivity of the surface there (checker cells differ)
  float temperature_c = 0;  // true surface temperature there
};

struct Capture {
  std::shared_ptr<const rc::sim::Scene> scene;
  rc::sensors::LaserSpec spec;
  rc::geometry::KinematicChain chain;
  Eigen::Isometry3d T_robot_head = Eigen::Isometry3d::Identity();
  // Mounts: RGB camera optical frame on the robot; thermal: pan base on the robot and the optical
  // frame on the pan head (pan = rotation about the base's z).
  Eigen::Isometry3d T_robot_rgb = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_robot_pan = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_pan_thermal = Eigen::Isometry3d::Identity();
  rc::geometry::CameraModel rgb_model, thermal_model;
  std::vector<rc::sensors::Line> lines;  // joint angles wrapped to [0, 2 pi)
  std::vector<BeamTruth> truth;          // lines.size() * beams when beam_truth
  std::vector<OdomSample> odom;
  std::vector<ThermalShot> thermal;
  std::vector<RgbShot> rgb;
  std::vector<std::pair<std::string, std::int64_t>> scan_marks;  // path `scan` labels
  Eigen::Isometry3d T_world_odom = Eigen::Isometry3d::Identity();  // odometry frame in the world

  Eigen::Isometry3d T_robot_thermal(double pan) const;
};

// The path's scan marks (label, stamp) when driven from t0_us = the world's start.
std::vector<std::pair<std::string, std::int64_t>> pathScanMarks(const std::string& scene_file,
                                                                  const std::string& path_file,
                                                                  std::int64_t t0_us);

// Runs the simulation; progress(t_us) is called every 10 simulated seconds if set. on_step(cap,
// t_us), if set, is called after every 0.1 s step with what was produced so far: it may move the
// lines, odometry and frames out (and clear them) to stream a long run.
Capture capture(const CaptureConfig& cfg, const std::function<void(std::int64_t)>& progress = {},
                const std::function<void(Capture&, std::int64_t)>& on_step = {});

// A captured line as the fusion takes it (rc::fusion::LaserLineData) in sweep `sweep_id`: ranges,
// intensities and joint angles moved from `line` (pass a copy to keep it); no echo information.
rc::fusion::LaserLineData toLineData(rc::sensors::Line&& line, const rc::sensors::LaserSpec& spec, int sweep_id);

// Where a capture's lines are in the fixed-length sweeps they are handed over in: sweep k holds
// the lines stamped in [t0_us + k sweep_us, t0_us + (k + 1) sweep_us); earlier lines are dropped.
struct SweepCursor {
  std::int64_t t0_us = 0;
  std::int64_t sweep_us = 0;
  int current = -1;  // the sweep being filled, -1 before the first line
  int lines = 0;     // its lines so far
};

// Hands one capture step to the fusion as the fusion component receives it: the odometry (source
// "gyro3d"), the thermal frames (stamped by the camera's clock, or at their true exposure when
// exposure_stamps: a diagnostic) with the thermal_model, the lines (sweepReady for a sweep when a
// line of the next arrives); then empties the capture's streams and runs core.process().
// finishSweeps() declares the last sweep ready.
void feedStreamFusion(rc::fusion::StreamFusion& core, Capture& cap, const rc::geometry::CameraModel& thermal_model,
                      SweepCursor& cursor, bool exposure_stamps,
                      const std::function<void(const rc::fusion::FusedCloud&)>& on_fused);
void finishSweeps(rc::fusion::StreamFusion& core, const SweepCursor& cursor);

// The simulator's world start stamp (rc::simulator::WorldConfig's default).
constexpr std::int64_t kWorldStartUs = 1'000'000;

}  // namespace rc::experiments
