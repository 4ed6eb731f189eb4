# rc-novelty: offline novelty detection between two PLY/PCD clouds (tools/rc novelty ...).
add_executable(rc-novelty rc_novelty.cpp)
target_link_libraries(rc-novelty PRIVATE rc_novelty rc_io)
if(TARGET rc_registration)
  target_link_libraries(rc-novelty PRIVATE rc_registration)
  target_compile_definitions(rc-novelty PRIVATE RC_NOVELTY_HAVE_REGISTRATION=1)
endif()
