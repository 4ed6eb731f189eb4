rc_add_unit_test(test_camera_drivers
  SOURCES test_drivers.cpp
  LIBS rc_camera_core)
target_compile_definitions(test_camera_drivers PRIVATE RC_ETC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc")
