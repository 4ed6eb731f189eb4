# Simulated sweeps for the registration benchmark and the perturbation experiment (rc_regsim), and
# the corridor experiment: rendered thermal frames fused by the fusion component's core
# (rc::fusion::StreamFusion) over the in-process capture of tools/experiments/board.
add_library(rc_regsim STATIC sweep_sim.cpp)
target_include_directories(rc_regsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_regsim PUBLIC rc_registration rc_fusion rc_simulation rc_geometry rc_io)
add_executable(rc-experiment-corridor corridor.cpp)
target_link_libraries(rc-experiment-corridor PRIVATE rc_cli rc_exp_capture rc_exp_rig rc_fusion rc_registration rc_io)
# The laser mount's self-calibration alone, per seed, scored against the assembled rig (diagnostic).
add_executable(rc-experiment-laser-mount laser_mount.cpp)
target_link_libraries(rc-experiment-laser-mount PRIVATE rc_exp_rig rc_calibration rc_io)
