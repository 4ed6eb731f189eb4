# mapper: registers fused sweeps into a global map (rc_mapping) and serves rc::Mapper.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_library(rc_mapper_conv STATIC src/conversions.cpp)
target_include_directories(rc_mapper_conv PUBLIC src)
target_link_libraries(rc_mapper_conv PUBLIC rc_mapping rc_interfaces rc_runtime)
add_executable(mapper src/main.cpp)
target_link_libraries(mapper PRIVATE rc_mapper_conv rc_runtime opencv_core opencv_imgcodecs)
target_include_directories(mapper PRIVATE ${OpenCV_INCLUDE_DIRS})
