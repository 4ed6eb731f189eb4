# Colour/thermal fusion of laser sweeps (pure C++: Eigen, libs/geometry, libs/io, libs/sensors):
# the fuser, the steps around it (pipeline.cpp) and the live fusion of streamed sweeps (sweep
# assembly, victim tracking, stream_fusion.cpp).
add_library(rc_fusion STATIC
  src/pose_buffer.cpp
  src/inputs.cpp
  src/fuser.cpp
  src/fuser_geometry.cpp
  src/fuser_images.cpp
  src/fuser_kernels.cpp
  src/fuser_kernels_avx512.cpp
  src/thermo_map.cpp
  src/fused_io.cpp
  src/thermal_time_blend.cpp
  src/thermal_alignment.cpp
  src/pipeline.cpp
  src/sweep_assembler.cpp
  src/victim_tracker.cpp
  src/stream_fusion.cpp
  src/thermal_coverage.cpp)
target_include_directories(rc_fusion PUBLIC include PRIVATE src)
target_link_libraries(rc_fusion PUBLIC rc_geometry rc_io Eigen3::Eigen PRIVATE rc_sensors)
# The per-point loops are written to vectorise. -O3 with -fno-math-errno and -fno-trapping-math
# (no errno from sqrt, no FP traps: selects may then be if-converted) lets GCC do it; the generic
# kernels (fuser_kernels.cpp) are cloned for AVX-512, AVX2 and baseline x86-64 (target_clones,
# picked at load time).
target_compile_options(rc_fusion PRIVATE -O3 -fno-math-errno -fno-trapping-math)
# The hand-written AVX-512 kernels: their own translation unit, for AVX-512F and DQ. Only reached
# through the kernel table after the CPU check (FuserKernels), so other CPUs never run its code.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties(src/fuser_kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512dq")
endif()
