# What the fusion experiments share about the rig: the simulated rig's per-seed assembly error and
# a real camera's errors (sim_rig), and the rig as the project's own calibration estimates it from
# simulated board captures of that rig (sim_calibration), the demo's tracking pan (pan_plan). Used by
# board, wide-area, corridor, victims, ...
add_library(rc_exp_rig STATIC sim_rig.cpp sim_board.cpp sim_calibration.cpp pan_plan.cpp)
target_include_directories(rc_exp_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_exp_rig PUBLIC rc_calibration rc_simulation rc_geometry rc_io rc_pan_capture)

add_executable(rc-experiment-rig calibrate_rig.cpp)
target_link_libraries(rc-experiment-rig PRIVATE rc_exp_rig rc_io rc_cli)

# The demo's tracking pan as JSON (tests/experiments/test_pan_plan.py compares it with tools/demo.py).
add_executable(rc-pan-plan pan_plan_cli.cpp)
target_link_libraries(rc-pan-plan PRIVATE rc_exp_rig rc_io)

# The fast coverage-only estimate of a scanning plan (docs/thermal-coverage.md, "A fast estimate").
add_library(rc_exp_coverage STATIC pan_plan_coverage.cpp)
target_link_libraries(rc_exp_coverage PUBLIC rc_exp_rig rc_fusion rc_simulation rc_geometry)
add_executable(rc-pan-coverage pan_plan_coverage_cli.cpp)
target_link_libraries(rc-pan-coverage PRIVATE rc_exp_coverage rc_io)
