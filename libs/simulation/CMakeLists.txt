# The simulator's core: scenes, ray casting, the simulated laser, actuator and cameras, and the
# simulated robot in its scene (World, CameraSim, PacedClock: world.hpp, cameras.hpp, clock.hpp)
# that the simulator component serves and the experiments, benches and tests drive in process.
file(GLOB RC_SIMULATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rc_simulation STATIC ${RC_SIMULATION_SOURCES})
target_include_directories(rc_simulation PUBLIC include PRIVATE src)
target_link_libraries(rc_simulation PUBLIC rc_geometry Eigen3::Eigen Threads::Threads)
# OpenCV for image files only (texture images, writing rendered frames).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
target_include_directories(rc_simulation SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rc_simulation PRIVATE opencv_core opencv_imgcodecs)
target_compile_features(rc_simulation PUBLIC cxx_std_17)

if(NOT DEFINED RC_BUILD_BENCHMARKS OR RC_BUILD_BENCHMARKS)
  add_executable(bench_raycast bench/bench_raycast.cpp)
  target_link_libraries(bench_raycast PRIVATE rc_simulation rc_io)
  # The default scene, so the benchmark runs without arguments from any folder.
  target_compile_definitions(bench_raycast PRIVATE
    RC_DEFAULT_SCENE="${CMAKE_CURRENT_SOURCE_DIR}/../../etc/scenes/lab-room.scene")
  add_executable(bench_render bench/bench_render.cpp)
  target_link_libraries(bench_render PRIVATE rc_simulation rc_io)
  target_compile_definitions(bench_render PRIVATE
    RC_DEFAULT_SCENE="${CMAKE_CURRENT_SOURCE_DIR}/../../etc/scenes/lab-room.scene")
endif()
