# What the fusion experiments share about the rig: the simulated rig's per-seed assembly error and
# a real camera's errors (sim_rig), and the rig as the project's own calibration estimates it from
# simulated board captures of that rig (sim_calibration). Used by board, wide-area, corridor, ...
add_library(rc_exp_rig STATIC sim_rig.cpp sim_board.cpp sim_calibration.cpp)
target_include_directories(rc_exp_rig PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_exp_rig PUBLIC rc_calibration rc_simulation rc_geometry rc_io)

add_executable(rc-experiment-rig calibrate_rig.cpp)
target_link_libraries(rc-experiment-rig PRIVATE rc_exp_rig rc_io rc_cli)
