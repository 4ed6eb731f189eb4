# rc-scene: generated buildings (tools/rc scene generate) and top views of scenes.
add_executable(rc-scene main.cpp)
target_link_libraries(rc-scene PRIVATE rc_simulation rc_io)
