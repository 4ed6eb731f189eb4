# rc_mapping: sequential registration of fused sweeps, keyframes, a pose graph (Ceres) with
# odometry, ICP and loop-closure edges, a voxelised global map and its top-view renderings.
# Pure C++ (Eigen, Ceres); the ICP itself comes from rc_registration (src/registrar.cpp).
find_package(Ceres 2.1 REQUIRED)
add_library(rc_mapping STATIC
  src/sweep.cpp
  src/voxel_map.cpp
  src/pose_graph.cpp
  src/keyframes.cpp
  src/render.cpp
  src/mapper.cpp
  src/map_io.cpp
  src/registrar.cpp)
target_include_directories(rc_mapping PUBLIC include)
target_link_libraries(rc_mapping PUBLIC rc_io rc_geometry rc_registration Eigen3::Eigen PRIVATE Ceres::ceres)
