# The experiments' shared Python parts (the drivers themselves run from tools/rc experiment).
add_test(NAME experiments_seedtable COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_seedtable.py)
set_tests_properties(experiments_seedtable PROPERTIES LABELS unit ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# The experiments' rig error and calibration errors (tools/experiments/common): seconds.
include(GoogleTest)
add_executable(test_sim_rig test_sim_rig.cpp)
target_link_libraries(test_sim_rig PRIVATE rc_exp_rig GTest::gtest_main)
target_compile_definitions(test_sim_rig PRIVATE RC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_sim_rig DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The demo's tracking pan: one C++ home (tools/experiments/common/pan_plan.hpp) against the
# servo model and against tools/demo.py's plan (seconds).
add_executable(test_pan_plan test_pan_plan.cpp)
target_link_libraries(test_pan_plan PRIVATE rc_exp_rig GTest::gtest_main)
gtest_discover_tests(test_pan_plan DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
add_test(NAME experiments_pan_plan_demo COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_pan_plan.py ${CMAKE_BINARY_DIR})
set_tests_properties(experiments_pan_plan_demo PROPERTIES LABELS unit SKIP_RETURN_CODE 77 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# experiment_novelty's usage: --help prints it on stdout and exits 0; an unknown option exits 2
# with it on stderr.
add_test(NAME experiments_novelty_help
  COMMAND sh -c "out=$('$<TARGET_FILE:experiment_novelty>' --help) || exit 1; echo \"$out\" | grep -q '^usage: experiment_novelty' || exit 1; \
'$<TARGET_FILE:experiment_novelty>' --frobnicate 2> /dev/null; [ $? -eq 2 ]")
set_tests_properties(experiments_novelty_help PROPERTIES LABELS unit)

# rc-calibrate pan-bundle end to end on a small capture written by the calibration in the loop
# (SimCalibrationConfig::pan_capture_dir), against the in-process estimate and the simulated
# truth; bad input and refusals (about 30 s of CPU).
add_executable(test_pan_bundle_cli test_pan_bundle_cli.cpp)
target_link_libraries(test_pan_bundle_cli PRIVATE rc_exp_rig rc_pan_capture GTest::gtest_main)
target_compile_definitions(test_pan_bundle_cli PRIVATE RC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           RC_CALIBRATE_BIN="$<TARGET_FILE:rc-calibrate>")
add_dependencies(test_pan_bundle_cli rc-calibrate)
gtest_discover_tests(test_pan_bundle_cli DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The fast coverage estimate of a scanning plan (tools/experiments/common/pan_plan_coverage.hpp) on
# the analytic box room: known answers of fusion's time rules (seconds).
add_executable(test_pan_plan_coverage test_pan_plan_coverage.cpp)
target_link_libraries(test_pan_plan_coverage PRIVATE rc_exp_coverage GTest::gtest_main)
target_compile_definitions(test_pan_plan_coverage PRIVATE RC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_pan_plan_coverage DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
