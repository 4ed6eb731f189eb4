# rc-map: the mapping pipeline offline over a directory of fused sweeps (tools/rc map DIR).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_executable(rc-map main.cpp)
target_link_libraries(rc-map PRIVATE rc_mapping rc_cli opencv_core opencv_imgcodecs)
target_include_directories(rc-map PRIVATE ${OpenCV_INCLUDE_DIRS})

# rc-thermal-coverage: a map's thermal coverage (rc::fusion::thermalCoverage); tools/rc demo runs it.
add_executable(rc-thermal-coverage coverage.cpp)
target_link_libraries(rc-thermal-coverage PRIVATE rc_fusion rc_geometry rc_io rc_cli)
