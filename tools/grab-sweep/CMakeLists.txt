add_executable(rc-grab-sweep main.cpp)
target_link_libraries(rc-grab-sweep PRIVATE rc_interfaces rc_runtime rc_sensors rc_io)
