# Novelty benchmark: our detector against PCL's OctreePointCloudChangeDetector on the same pairs.
# PCL only in this one translation unit (libpcl-dev: installed by tools/rc).
find_package(PCL 1.13 REQUIRED COMPONENTS common octree)
find_package(TBB REQUIRED)
add_executable(bench_novelty ${CMAKE_CURRENT_LIST_DIR}/bench_novelty.cpp)
target_include_directories(bench_novelty SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(bench_novelty PRIVATE rc_novelty rc_novelty_sim rc_io TBB::tbb ${PCL_LIBRARIES})
