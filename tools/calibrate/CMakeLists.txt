add_executable(rc-calibrate main.cpp)
target_link_libraries(rc-calibrate PRIVATE rc_calibration rc_io)
