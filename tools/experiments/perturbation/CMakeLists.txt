add_executable(rc-experiment-perturbation perturbation.cpp)
target_link_libraries(rc-experiment-perturbation PRIVATE rc_cli rc_regsim rc_registration rc_io)
