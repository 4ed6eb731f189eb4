# novelty: rc.NoveltyDetector over libs/novelty; reports on the IceStorm topic "Novelties".
add_executable(novelty src/main.cpp src/conversions.cpp)
target_link_libraries(novelty PRIVATE rc_runtime rc_novelty rc_io)
target_include_directories(novelty PRIVATE src)
