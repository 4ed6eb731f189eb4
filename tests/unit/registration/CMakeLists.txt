rc_add_unit_test(test_registration
  SOURCES test_registration.cpp
  LIBS rc_registration rc_io)
# Real scans (../shared/data/lidar-pair, octomap-scan); RC_SHARED_DATA overrides at run time.
# Skipped (GTEST_SKIP, reported by ctest) where the data is absent.
rc_add_unit_test(test_registration_real
  SOURCES test_registration_real.cpp
  LIBS rc_registration rc_io)
target_compile_definitions(test_registration_real PRIVATE RC_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data")
add_test(NAME rc_register_cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_rc_register.py $<TARGET_FILE:rc-register>)
set_tests_properties(rc_register_cli PROPERTIES LABELS unit TIMEOUT 120)
