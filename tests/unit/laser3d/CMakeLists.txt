rc_add_unit_test(test_laser3d_core
  SOURCES test_core.cpp
  LIBS rc_laser3d_core rc_simulation)
rc_add_unit_test(test_laser3d_drivers
  SOURCES test_drivers.cpp
  LIBS rc_laser3d_core)
target_compile_definitions(test_laser3d_drivers PRIVATE RC_ETC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc")
