# The pan-bundle capture format (pan_capture.hpp): read by rc-calibrate pan-bundle, written by the
# calibration in the loop (tools/experiments/common/sim_calibration.cpp, pan_capture_dir).
add_library(rc_pan_capture STATIC pan_capture.cpp)
target_include_directories(rc_pan_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_pan_capture PUBLIC rc_calibration rc_io)

add_executable(rc-calibrate main.cpp laser_placement.cpp pan_bundle_cli.cpp)
target_link_libraries(rc-calibrate PRIVATE rc_pan_capture rc_calibration rc_io rc_recording rc_fusion rc_mapping)
