# tools/rc bench load: many clients fetching whole sweeps at a rate (bench_load.py drives it).
add_executable(bench_load ${CMAKE_CURRENT_LIST_DIR}/bench_load.cpp)
target_link_libraries(bench_load PRIVATE rc_interfaces rc_io Threads::Threads)
