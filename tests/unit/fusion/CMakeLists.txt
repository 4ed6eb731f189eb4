rc_add_unit_test(test_fusion
  SOURCES test_pose_buffer.cpp test_geometry.cpp test_images.cpp test_thermo_map.cpp test_io.cpp
          test_fuser_options.cpp test_victims.cpp test_time_blend.cpp
  LIBS rc_fusion rc_sensors)
