rc_add_unit_test(test_sensors
  SOURCES test_line_assembly.cpp test_joint_fit.cpp test_sweep_assembly.cpp test_laser_conversions.cpp
  LIBS rc_sensors)
