# The libFuzzer targets, built with clang (-fsanitize=fuzzer,address,undefined) from the library
# sources themselves so that the code under test is instrumented. Driven from ../CMakeLists.txt.
cmake_minimum_required(VERSION 3.20)
project(rc_fuzzers CXX)
set(CMAKE_CXX_STANDARD 17)
set(R ${RC_ROOT})
add_compile_options(-O1 -g -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
add_link_options(-fsanitize=fuzzer,address,undefined)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)

add_executable(fuzz_scip ${R}/tests/fuzz/fuzz_scip.cpp ${R}/libs/sensors/src/scip_codec.cpp)
target_include_directories(fuzz_scip PRIVATE ${R}/libs/sensors/include)

add_executable(fuzz_ply ${R}/tests/fuzz/fuzz_ply.cpp ${R}/libs/io/src/ply.cpp)
target_include_directories(fuzz_ply PRIVATE ${R}/libs/io/include)

add_executable(fuzz_recording ${R}/tests/fuzz/fuzz_recording.cpp ${R}/libs/recording/src/recording.cpp
                              ${R}/libs/recording/src/messages.cpp)
target_include_directories(fuzz_recording PRIVATE ${R}/libs/recording/include)

file(GLOB GEOMETRY ${R}/libs/geometry/src/*.cpp)
add_executable(fuzz_scene ${R}/tests/fuzz/fuzz_scene.cpp ${R}/libs/simulation/src/parse.cpp
                          ${R}/libs/simulation/src/scene.cpp ${R}/libs/simulation/src/accel.cpp
                          ${R}/libs/simulation/src/mesh_io.cpp ${R}/libs/simulation/src/appearance.cpp ${GEOMETRY})
target_include_directories(fuzz_scene PRIVATE ${R}/libs/simulation/include ${R}/libs/simulation/src
                           ${R}/libs/geometry/include /usr/include/eigen3 ${OpenCV_INCLUDE_DIRS})
target_link_libraries(fuzz_scene PRIVATE opencv_core opencv_imgcodecs)
