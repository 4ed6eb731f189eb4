#pragma once
// Writing what the mapper made: the map as PLY or PCD (by extension; header line `rc-map 1`,
// x y z, red green blue, temperature (NaN where none), count), and the poses as JSON.
#include <rc/io/json.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/mapping/voxel_map.hpp>

#include <string>
#include <vector>

namespace rc::io {
struct Cloud;
}

namespace rc::mapping {

rc::io::Cloud mapToCloud(const MapPoints& map);
// .ply or .pcd (case-insensitive); throws MappingError for another extension, rc::io::CloudError
// for I/O errors.
void saveMap(const std::string& path, const MapPoints& map);
// {"mode", "keyframes", "loop_closures", "sweeps": [{"sweep_id", "stamp_us", "keyframe",
// "T_world_robot" (12 row-major numbers, 3x4, 9 significant digits), "T_world_robot_odometry"}]}
rc::io::Json posesJson(const std::vector<SweepPose>& poses, const std::string& mode, int keyframes, int loop_closures);

}  // namespace rc::mapping
