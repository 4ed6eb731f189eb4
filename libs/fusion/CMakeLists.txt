# Colour/thermal fusion of laser sweeps (pure C++: Eigen, libs/geometry, libs/io, libs/sensors):
# the fuser, the steps around it (pipeline.cpp) and the live fusion of streamed sweeps (sweep
# assembly, victim tracking, stream_fusion.cpp).
add_library(rc_fusion STATIC
  src/pose_buffer.cpp
  src/inputs.cpp
  src/fuser.cpp
  src/thermo_map.cpp
  src/fused_io.cpp
  src/thermal_time_blend.cpp
  src/pipeline.cpp
  src/sweep_assembler.cpp
  src/victim_tracker.cpp
  src/stream_fusion.cpp)
target_include_directories(rc_fusion PUBLIC include PRIVATE src)
target_link_libraries(rc_fusion PUBLIC rc_geometry rc_io Eigen3::Eigen PRIVATE rc_sensors)
# The per-point loops are written to vectorise. -O3 with -fno-math-errno and -fno-trapping-math
# (no errno from sqrt, no FP traps: selects may then be if-converted) lets GCC do it; the hot
# loops are cloned for AVX-512, AVX2 and baseline x86-64 (target_clones, picked at run time).
target_compile_options(rc_fusion PRIVATE -O3 -fno-math-errno -fno-trapping-math)
