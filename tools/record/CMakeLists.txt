# rc-record (tools/rc record FILE [--duration S]; rc-record info FILE) and rc-replay
# (tools/rc replay FILE [--speed X | --fast]).
add_executable(rc-record rc_record.cpp)
target_link_libraries(rc-record PRIVATE rc_recorder_core)
add_executable(rc-replay rc_replay.cpp)
target_link_libraries(rc-replay PRIVATE rc_recorder_core)
foreach(t rc-record rc-replay)
  target_compile_definitions(${t} PRIVATE RC_SOURCE_ROOT="${PROJECT_SOURCE_DIR}")
endforeach()
