#include "sweep_sim.hpp"

#include <rc/geometry/kinematics.hpp>
#include <rc/io/fused_schema.hpp>
#include <rc/simulation/appearance.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/thermal.hpp>

#include <cmath>
#include <random>

namespace rc::regsim {

rc::geometry::Isometry3d planarPose(double x, double y, double yaw) { return rc::geometry::fromXyzRpy(x, y, 0, 0, 0, yaw); }

Sweep simulateSweep(const std::shared_ptr<const rc::sim::Scene>& scene, const rc::geometry::Isometry3d& T_world_robot,
                    const SweepOptions& o) {
  rc::sim::LaserModel model;
  model.range_noise_sigma_m = o.range_noise_m;
  model.seed = o.seed;
  rc::sim::SimulatedLaser laser(scene, model);
  const auto chain = rc::geometry::KinematicChain::rotating(60.0 * M_PI / 180.0, 0.05);
  const rc::geometry::Isometry3d T_robot_head = rc::geometry::fromXyzRpy(0, 0, 0.60, 0, 0, 0);
  // Thermal camera: on a pan table at (0.10, 0, 0.80) in the robot frame.
  const Eigen::Vector3d cam_robot(0.13, 0, 0.85);
  const Eigen::Vector3d cam_world = T_world_robot * cam_robot;
  const double half_h = 25.0 * M_PI / 180.0, half_v = 32.0 * M_PI / 180.0, pan_max = M_PI / 2;
  rc::sim::Radiometry rad;
  const auto& env = scene->environment();
  std::mt19937_64 rng(o.seed * 7919 + 17);
  std::normal_distribution<double> netd(0, o.netd_c);
  Sweep s;
  std::vector<float> ranges(size_t(model.beams)), inten(size_t(model.beams));
  auto& io = s.io;
  std::vector<float> temp, glance, flags, xs, ys, zs, intensity;
  for (int k = 0; k < o.lines; ++k) {
    const double q = 2 * M_PI * k / o.lines;
    const rc::geometry::Isometry3d T_robot_laser = T_robot_head * chain.T_head_laser(q);
    const int64_t stamp = 1'000'000 + int64_t(k) * 25'000;
    laser.scan(stamp, T_world_robot * T_robot_laser, ranges.data(), inten.data());
    for (int i = 0; i < model.beams; ++i) {
      const float r = ranges[size_t(i)];
      if (!(r > 0)) continue;
      if (o.max_range_m > 0 && r > o.max_range_m) continue;
      const Eigen::Vector3d p_robot = T_robot_head * chain.point(r, model.beamAngle(i), q);
      const Eigen::Vector3d p_world = T_world_robot * p_robot;
      // What the thermal camera reads there.
      float h = NAN, g = NAN;
      int fl = 0;
      const Eigen::Vector3d d_robot = p_robot - cam_robot;
      const double dist = d_robot.norm();
      const double az = std::atan2(d_robot.y(), d_robot.x());
      const double el = std::atan2(d_robot.z(), std::hypot(d_robot.x(), d_robot.y()));
      if (std::abs(az) <= pan_max + half_h && std::abs(el) <= half_v && dist > 0.05) {
        const Eigen::Vector3d dir = (p_world - cam_world) / dist;
        const auto hit = scene->cast(cam_world, dir, dist + 0.2);
        if (hit && hit->distance > dist - 0.05) {
          const double cosi = std::clamp(-hit->normal.dot(dir), 0.0, 1.0);
          g = float(std::acos(cosi));
          const auto app = rc::sim::appearanceAt(*scene, *hit);
          const Eigen::Vector3d mirror = dir - 2 * dir.dot(hit->normal) * hit->normal;
          const double reading = rc::sim::apparentTemperatureC(rad, app.temperature_c, app.emissivity, cosi,
                                                               rc::sim::environmentRadiance(env, rad, mirror));
          const double value = reading + o.thermal_offset_c + netd(rng);
          if (g > o.max_glancing_rad) fl |= rc::io::FlagGlancing;
          else if (dist > o.thermal_max_range_m) fl |= rc::io::FlagTooFar;
          else fl |= rc::io::FlagTemperature, h = float(value);
        } else {
          fl |= rc::io::FlagOccluded;
        }
      }
      io.x.push_back(float(p_robot.x()));
      io.y.push_back(float(p_robot.y()));
      io.z.push_back(float(p_robot.z()));
      xs.push_back(float(p_robot.x())), ys.push_back(float(p_robot.y())), zs.push_back(float(p_robot.z()));
      temp.push_back(h);
      glance.push_back(g);
      flags.push_back(float(fl));
      intensity.push_back(inten[size_t(i)]);
    }
  }
  const auto& col = rc::io::kFusedPlyFloatColumns;
  using namespace rc::io;
  io.float_names = {col[kColXs], col[kColYs], col[kColZs], col[kColTemperature], col[kColIntensity], col[kColGlancing], col[kColFlags]};
  io.float_values = {xs, ys, zs, temp, intensity, glance, flags};
  s.cloud = rc::reg::fromIoCloud(io);
  return s;
}

}  // namespace rc::regsim
