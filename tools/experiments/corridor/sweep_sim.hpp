#pragma once
// Simulated sweeps for the registration experiments and benchmark: a static robot with the
// thermography paper's rotating rig (UTM-30LX tilted 60 deg on a table turning about z, 0.6 m
// above the base) takes one full turn; every laser point gets the temperature a fused sweep
// would carry: the thermal camera's reading (radiometry of libs/simulation: surface temperature
// field and heat sources, Fresnel emissivity at the viewing angle, reflected ambient, NETD noise
// and the camera's offset), with the fusion's validity rules: seen by the thermal camera on its
// pan table (pan +-90 deg, +-25 deg horizontal and +-32 deg vertical field of view), not
// occluded, glancing angle and distance within the fusion's limits (FusionConfig). Points are in the robot
// frame (x y z), as rc::reg::PointCloud and as an rc::io::Cloud with fused-sweep columns
// (temperature NaN where invalid, glancing, flags).
#include <rc/fusion/fusion.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/io/cloud.hpp>
#include <rc/registration/registration.hpp>
#include <rc/simulation/scene.hpp>

#include <memory>

namespace rc::regsim {

struct SweepOptions {
  int lines = 400;                  // laser lines over one turn of the table
  double max_range_m = 0;           // drop returns farther than this (0: the laser's own limit)
  // The fusion's validity rules (rc::fusion::FusionConfig's defaults, the deployed ones).
  double thermal_max_range_m = rc::fusion::FusionConfig{}.thermal_max_distance_m;
  double max_glancing_rad = rc::fusion::FusionConfig{}.max_glancing_rad;
  double netd_c = 0.1;
  double thermal_offset_c = 0.3;    // the camera's (constant) offset
  double range_noise_m = 0.01;
  uint64_t seed = 1;
};

struct Sweep {
  rc::reg::PointCloud cloud;  // robot frame
  rc::io::Cloud io;           // the same as fused-sweep columns
};

Sweep simulateSweep(const std::shared_ptr<const rc::sim::Scene>& scene, const rc::geometry::Isometry3d& T_world_robot,
                    const SweepOptions& options);

// x, y, yaw (rad) -> robot pose on the floor.
rc::geometry::Isometry3d planarPose(double x, double y, double yaw);

}  // namespace rc::regsim
