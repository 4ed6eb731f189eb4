add_library(rc_registration STATIC
  src/cloud.cpp
  src/kdtree.cpp
  src/normals.cpp
  src/icp.cpp
  src/degeneracy.cpp
  src/json.cpp)
target_include_directories(rc_registration PUBLIC include)
target_link_libraries(rc_registration PUBLIC Eigen3::Eigen rc_io PRIVATE Threads::Threads)
