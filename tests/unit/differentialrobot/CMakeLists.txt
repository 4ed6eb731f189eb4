rc_add_unit_test(test_differentialrobot_drivers
  SOURCES test_drivers.cpp
  LIBS rc_differentialrobot_core)
target_compile_definitions(test_differentialrobot_drivers PRIVATE RC_ETC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc")
