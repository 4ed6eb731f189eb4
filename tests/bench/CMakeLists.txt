# Benchmark helpers (driven by tests/bench/bench_*.py through `tools/rc bench NAME`).
add_executable(bench_sweep_fetch bench_sweep_fetch.cpp)
target_link_libraries(bench_sweep_fetch PRIVATE rc_interfaces rc_io)
add_executable(bench_simworld bench_simworld.cpp)
target_link_libraries(bench_simworld PRIVATE rc_simulation rc_io)

# Further benchmark helpers, one file per area (bench_fusion.cmake, bench_registration.cmake, ...).
file(GLOB RC_BENCH_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${RC_BENCH_CMAKE})
  include(${f})
endforeach()
