rc_add_unit_test(test_motion
  SOURCES test_kinematics.cpp test_path.cpp test_terrain.cpp test_odometry.cpp
          test_scene_paths.cpp
  LIBS rc_simulation)
target_compile_definitions(test_motion PRIVATE
  RC_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc/scenes")
