# Simulated sweeps for the registration experiments and benchmark, and the corridor experiment.
add_library(rc_regsim STATIC sweep_sim.cpp)
target_include_directories(rc_regsim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_regsim PUBLIC rc_registration rc_fusion rc_simulation rc_geometry rc_io)
add_executable(rc-experiment-corridor corridor.cpp)
target_link_libraries(rc-experiment-corridor PRIVATE rc_regsim)
