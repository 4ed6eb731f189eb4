#pragma once
// What the in-process fusion experiments (wide-area, victims) hand the fusion and the mapper: a
// SimRig as the fusion's laser rig and camera mounts, and a fused cloud as the mapper's sweep.
// Header only: the targets that include it link rc_fusion and rc_mapping themselves.
#include "sim_rig.hpp"

#include <rc/fusion/stream_fusion.hpp>
#include <rc/mapping/from_fused.hpp>
#include <rc/sensors/laser_types.hpp>

namespace rc::experiments {

// The fusion's laser rig: the rig's laser chain and head, the laser's range limits.
inline rc::fusion::LaserRig fusionLaserRig(const SimRig& r, const rc::sensors::LaserSpec& spec) {
  rc::fusion::LaserRig rig;
  rig.chain = r.chain;
  rig.T_robot_head = r.T_robot_head;
  rig.range_min_m = spec.range_min_m;
  rig.range_max_m = spec.range_max_m;
  return rig;
}

// The rig's RGB and thermal mounts and thermal lens in the sweep assembly, as in process: nothing
// is late (wait_timeout_s one hour) and the odometry is the capture's gyro3d.
inline void setInProcessAssembly(rc::fusion::SweepAssemblyConfig& a, const SimRig& r) {
  a.T_robot_rgb = r.T_robot_rgb;
  a.thermal_mount.T_robot_pan = r.T_robot_pan;
  a.thermal_mount.T_pan_camera = r.T_pan_thermal;
  a.thermal_model = r.thermal_model;
  a.wait_timeout_s = 3600;
  a.odometry_source = "gyro3d";
}

// A fused cloud as the mapper takes it (one home: rc/mapping/from_fused.hpp).
using rc::mapping::mappingSweep;

}  // namespace rc::experiments
