rc_add_unit_test(test_thermalcamera_drivers
  SOURCES test_drivers.cpp
  LIBS rc_thermalcamera_core)
target_compile_definitions(test_thermalcamera_drivers PRIVATE RC_ETC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc")
