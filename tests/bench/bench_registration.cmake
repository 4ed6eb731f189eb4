# bench_registration: ours vs PCL's ICP on one simulated lab-room sweep pair (bench_registration.py).
# PCL is included in this one .cpp only (libpcl-dev: installed by tools/rc).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search registration)
add_executable(bench_registration ${CMAKE_CURRENT_LIST_DIR}/bench_registration.cpp)
target_include_directories(bench_registration SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(bench_registration PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(bench_registration PRIVATE rc_regsim rc_registration rc_io ${PCL_LIBRARIES})
