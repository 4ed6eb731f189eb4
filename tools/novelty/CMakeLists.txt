# rc-novelty: offline novelty detection between two PLY/PCD clouds (tools/rc novelty ...).
add_executable(rc-novelty rc_novelty.cpp)
target_link_libraries(rc-novelty PRIVATE rc_novelty rc_io rc_registration rc_cli)
