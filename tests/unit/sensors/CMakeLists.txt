# libs/sensors: line and sweep assembly, joint fit, laser conversions, wheel and gyro odometry,
# panoramas (rc_sensors) and the SCIP 2.0 codec, clock and driver (rc_scip). The driver test also
# runs the real rc-scip-emulator executable.
rc_add_unit_test(test_sensors
  SOURCES test_line_assembly.cpp test_joint_fit.cpp test_sweep_assembly.cpp test_laser_conversions.cpp
          test_wheel_gyro_odometry.cpp test_panorama.cpp
          test_scip_codec.cpp test_scip_clock.cpp test_scip_driver.cpp test_scip_multiecho.cpp
  LIBS rc_sensors rc_scip)
target_compile_definitions(test_sensors PRIVATE RC_SCIP_EMULATOR="$<TARGET_FILE:rc-scip-emulator>")
add_dependencies(test_sensors rc-scip-emulator)
