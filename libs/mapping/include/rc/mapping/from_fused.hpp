#pragma once
// A fused cloud (rc::fusion) as the mapper takes it (rc::mapping::Sweep): the fields of FusedSweep
// the mapper component reads. Header-only, so rc_mapping itself does not depend on rc_fusion; a
// target that includes this header links both (the offline tools and the experiments do).
#include <rc/fusion/fusion.hpp>
#include <rc/mapping/sweep.hpp>

namespace rc::mapping {

inline Sweep mappingSweep(const rc::fusion::FusedCloud& c) {
  Sweep s;
  s.sweep_id = c.sweep_id;
  s.start_us = c.start_us;
  s.end_us = c.end_us;
  s.T_world_robot_start = c.T_world_robot_start;
  s.T_world_robot_end = c.T_world_robot_end;
  s.hot_threshold_c = c.hot_threshold_c;
  s.xyz_world.resize(c.size());
  for (size_t i = 0; i < c.size(); ++i)
    s.xyz_world[i] = Eigen::Vector3f(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
  s.rgb = c.rgb;
  s.temperature_c = c.temperature_c;
  s.flags = c.flags;
  s.stamps_us = c.stamps_us;
  return s;
}

}  // namespace rc::mapping
