# The calibration experiment's driver (tests/experiments/experiment_calibration.py runs it).
add_executable(rc-experiment-calibration calib_experiment.cpp)
target_link_libraries(rc-experiment-calibration PRIVATE rc_exp_rig rc_calibration rc_simulation rc_geometry rc_io rc_cli)
