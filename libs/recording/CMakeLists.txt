# The .rcrec recording format: append-only checksummed chunks, index, recovering reader (pure C++).
add_library(rc_recording STATIC src/recording.cpp src/messages.cpp)
target_include_directories(rc_recording PUBLIC include)
target_compile_features(rc_recording PUBLIC cxx_std_17)
target_link_libraries(rc_recording PUBLIC Threads::Threads)
