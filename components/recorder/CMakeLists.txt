# recorder: the robot's streams into one .rcrec file; the replay publisher shares its code.
add_library(rc_recorder_core STATIC src/recorder.cpp src/conversions.cpp)
target_include_directories(rc_recorder_core PUBLIC src)
target_link_libraries(rc_recorder_core PUBLIC rc_runtime rc_recording)
add_executable(recorder src/main.cpp)
target_link_libraries(recorder PRIVATE rc_recorder_core)
