#pragma once
// The simulated rig as values, and the errors that make a real one differ from its drawing.
//
// A rig file (etc/rigs/*.conf) is the nominal rig: the drawing's mounts and the cameras' nominal
// fields of view. The robot the simulator builds for a seed is that rig as assembled: every mount
// a few millimetres and a few tenths of a degree off, the lenses' focal lengths about 1 % off with
// an off-centre principal point and a real lens's distortion, the pan table's axis tilted and
// offset, the thermal camera's clock a constant offset from the laser host's. The renderer and the
// laser use the true rig (assembleRig); the pipeline sees only the nominal rig and what the
// project's calibration estimates from simulated board captures of the true rig
// (sim_calibration.hpp). docs/simulation.md ("The rig as assembled") gives the values.
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/simulation/thermal.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rc::experiments {

struct SimRig {
  std::string kind = "rotating";  // Rig.Kind
  rc::geometry::KinematicChain chain;
  rc::geometry::Isometry3d T_robot_head = rc::geometry::Isometry3d::Identity();
  double encoder_resolution_rad = 0;  // the laser table's encoder (one count)
  // RGB camera: optical frame on the robot.
  rc::geometry::Isometry3d T_robot_rgb = rc::geometry::Isometry3d::Identity();
  rc::geometry::CameraModel rgb_model;
  // Thermal camera: the pan table's base on the robot (z = the pan axis) and the optical frame on
  // the pan head; pan q: T_robot_thermal(q) = T_robot_pan * Rz(q) * T_pan_thermal.
  rc::geometry::Isometry3d T_robot_pan = rc::geometry::Isometry3d::Identity();
  rc::geometry::Isometry3d T_pan_thermal = rc::geometry::Isometry3d::Identity();
  rc::geometry::CameraModel thermal_model;
  double pan_resolution_rad = 0;  // the pan servo's encoder (one count)

  rc::geometry::Isometry3d T_robot_thermal(double pan_rad) const;
};

// The rig a rig file describes (keys overridden by `overrides` first): the drawing's mounts and
// undistorted lenses with the nominal fields of view. Throws rc::geometry::RigError.
SimRig nominalRig(const std::string& rig_file,
                  const std::vector<std::pair<std::string, std::string>>& overrides = {});

// Assembly and clock errors, 1 sigma unless stated (each drawn per seed; docs/simulation.md).
struct AssemblyErrorConfig {
  bool enabled = true;                    // false: the true rig is the nominal one
  double mount_translation_sigma_m = 0.002;  // per axis, every mount
  double mount_rotation_sigma_rad = 0.003;   // per axis (0.17 deg), every mount
  double focal_sigma_rel = 0.01;             // fx and fy scaled together
  double principal_point_sigma_px = 2.0;     // rgb; thermal: half of it (half the resolution)
  // A real lens's distortion: k1, k2 around these, radial-tangential as OpenCV.
  double rgb_k1 = -0.10, rgb_k2 = 0.03, thermal_k1 = -0.15, thermal_k2 = 0.05;
  double k1_sigma = 0.02, tangential_sigma = 0.0005;
  double pan_axis_tilt_sigma_rad = 0.005;    // per axis across the axis (0.29 deg)
  double pan_axis_offset_sigma_m = 0.002;    // per axis across the axis
  double clock_offset_max_s = 0.030;         // uniform in +-: thermal stamp - true exposure time
  void validate() const;                     // throws std::invalid_argument naming the field
};

struct RigTruth {
  SimRig rig;                          // as assembled: what the renderer and the laser use
  double thermal_clock_offset_s = 0;   // a thermal frame's stamp = its exposure's time + this
};

// The rig as assembled for `seed` (the same seed, the same robot).
RigTruth assembleRig(const SimRig& nominal, std::uint64_t seed, const AssemblyErrorConfig& cfg = {});

// The thermal camera of a real rig: ThermalSensor's defaults (NETD 0.1 degC, offset 0.5 degC) plus
// the non-uniformity of an uncooled microbolometer (vignetting -1 degC at the corners, 0.08 degC
// fixed pattern, an offset drift of 0.3 degC/min 1 sigma between flat-field corrections every 60
// s). footprint: ThermalSensor::samples_per_axis.
rc::sim::ThermalSensor realThermalSensor(std::uint64_t seed, int samples_per_axis = 3);

// An encoder's reading of `angle_rad` (round to the nearest count; resolution <= 0: exact).
double quantise(double angle_rad, double resolution_rad);

}  // namespace rc::experiments
