#include "conversions.hpp"

#include <string>

namespace rc::mapper {

rc::mapping::Sweep fromSlice(const rc::FusedSweep& s) {
  using rc::mapping::MappingError;
  if (s.points < 0) throw MappingError("sweep " + std::to_string(s.sweepId) + ": negative point count");
  const size_t n = size_t(s.points);
  if (s.xyzWorld.size() != 3 * n)
    throw MappingError("sweep " + std::to_string(s.sweepId) + ": xyzWorld holds " + std::to_string(s.xyzWorld.size()) +
                       " numbers, expected 3 * points = " + std::to_string(3 * n));
  if (!s.rgb.empty() && s.rgb.size() != 3 * n) throw MappingError("sweep " + std::to_string(s.sweepId) + ": rgb must be empty or 3 * points");
  if (!s.temperatureC.empty() && s.temperatureC.size() != n)
    throw MappingError("sweep " + std::to_string(s.sweepId) + ": temperatureC must be empty or one per point");
  if (!s.flags.empty() && s.flags.size() != n) throw MappingError("sweep " + std::to_string(s.sweepId) + ": flags must be empty or one per point");
  if (!s.stampsUs.empty() && s.stampsUs.size() != n)
    throw MappingError("sweep " + std::to_string(s.sweepId) + ": stampsUs must be empty or one per point");
  rc::mapping::Sweep out;
  out.sweep_id = s.sweepId;
  out.start_us = s.startUs;
  out.end_us = s.endUs;
  out.T_world_robot_start = fromSlice(s.worldFromRobotStart);
  out.T_world_robot_end = fromSlice(s.worldFromRobotEnd);
  out.hot_threshold_c = s.hotThresholdC;
  out.xyz_world.resize(n);
  for (size_t i = 0; i < n; ++i) out.xyz_world[i] = Eigen::Vector3f(s.xyzWorld[3 * i], s.xyzWorld[3 * i + 1], s.xyzWorld[3 * i + 2]);
  out.rgb.assign(s.rgb.begin(), s.rgb.end());
  out.temperature_c.assign(s.temperatureC.begin(), s.temperatureC.end());
  out.flags.assign(s.flags.begin(), s.flags.end());
  out.stamps_us.assign(s.stampsUs.begin(), s.stampsUs.end());
  out.validate();
  return out;
}

rc::MapCloud toSlice(const rc::mapping::MapPoints& m, int revision) {
  rc::MapCloud c;
  c.points = int(m.size());
  c.voxelM = m.voxel_m;
  c.xyz.resize(3 * m.size());
  for (size_t i = 0; i < m.size(); ++i)
    for (int k = 0; k < 3; ++k) c.xyz[3 * i + k] = m.xyz[i][k];
  c.rgb.assign(m.rgb.begin(), m.rgb.end());
  c.temperatureC.assign(m.temperature_c.begin(), m.temperature_c.end());
  c.revision = revision;
  return c;
}

rc::KeyframePose toSlice(const rc::mapping::SweepPose& p) {
  return {p.sweep_id, p.stamp_us, toSlice(p.T_world_robot_odometry), toSlice(p.T_world_robot)};
}

rc::SweepPose sweepPoseSlice(const rc::mapping::SweepPose& p) {
  return {p.sweep_id, p.stamp_us, p.keyframe, toSlice(p.T_world_robot_odometry), toSlice(p.T_world_robot)};
}

rc::RegistrationReport toSlice(const rc::mapping::RegistrationReport& r) {
  rc::RegistrationReport o;
  o.sourceSweepId = r.source_sweep_id;
  o.targetSweepId = r.target_sweep_id;
  o.method = r.outcome.method;
  o.targetFromSource = toSlice(r.outcome.T_target_source);
  o.converged = r.outcome.converged;
  o.iterations = r.outcome.iterations;
  o.fitness = r.outcome.fitness;
  o.inlierRmseM = r.outcome.inlier_rmse_m;
  o.hessian.resize(36);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) o.hessian[6 * i + j] = r.outcome.hessian(i, j);
  o.degenerate = r.outcome.degenerate;
  for (const auto& d : r.outcome.degenerate_directions)
    for (int k = 0; k < 6; ++k) o.degenerateDirections.push_back(d[k]);
  o.seconds = r.outcome.seconds;
  return o;
}

}  // namespace rc::mapper
