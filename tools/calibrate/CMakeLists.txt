add_executable(rc-calibrate main.cpp laser_placement.cpp)
target_link_libraries(rc-calibrate PRIVATE rc_calibration rc_io rc_recording rc_fusion rc_mapping)
