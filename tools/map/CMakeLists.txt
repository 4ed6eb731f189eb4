# rc-map: the mapping pipeline offline over a directory of fused sweeps (tools/rc map DIR).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_executable(rc-map main.cpp)
target_link_libraries(rc-map PRIVATE rc_mapping opencv_core opencv_imgcodecs)
target_include_directories(rc-map PRIVATE ${OpenCV_INCLUDE_DIRS})
