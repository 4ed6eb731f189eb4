add_library(rc_geometry STATIC src/pose.cpp src/kinematics.cpp src/camera_model.cpp src/rig.cpp)
target_include_directories(rc_geometry PUBLIC include)
target_link_libraries(rc_geometry PUBLIC Eigen3::Eigen)
