#pragma once
// What the in-process fusion experiments (wide-area, victims) hand the fusion and the mapper: a
// SimRig as the fusion's laser rig and camera mounts, and a fused cloud as the mapper's sweep.
// Header only: the targets that include it link rc_fusion and rc_mapping themselves.
#include "sim_rig.hpp"

#include <rc/fusion/stream_fusion.hpp>
#include <rc/mapping/sweep.hpp>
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

// A fused cloud as the mapper takes it.
inline rc::mapping::Sweep mappingSweep(const rc::fusion::FusedCloud& c) {
  rc::mapping::Sweep s;
  s.sweep_id = c.sweep_id;
  s.start_us = c.start_us;
  s.end_us = c.end_us;
  s.T_world_robot_start = c.T_world_robot_start;
  s.T_world_robot_end = c.T_world_robot_end;
  s.hot_threshold_c = c.hot_threshold_c;
  s.xyz_world.resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) s.xyz_world[i] = Eigen::Vector3f(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
  s.rgb = c.rgb;
  s.temperature_c = c.temperature_c;
  s.flags = c.flags;
  return s;
}

}  // namespace rc::experiments
