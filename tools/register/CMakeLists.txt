add_executable(rc-register main.cpp)
target_link_libraries(rc-register PRIVATE rc_registration rc_io)
