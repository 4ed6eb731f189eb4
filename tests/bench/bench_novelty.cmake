# Novelty benchmark: our detector against PCL's OctreePointCloudChangeDetector on the same pairs.
# PCL only in this one translation unit.
find_package(PCL 1.13 QUIET COMPONENTS common octree)
if(PCL_FOUND AND TARGET rc_novelty_sim)
  add_executable(bench_novelty ${CMAKE_CURRENT_LIST_DIR}/bench_novelty.cpp)
  target_include_directories(bench_novelty SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  find_package(TBB REQUIRED)
  target_link_libraries(bench_novelty PRIVATE rc_novelty rc_novelty_sim rc_io TBB::tbb ${PCL_LIBRARIES})
else()
  message(STATUS "bench_novelty: PCL (common, octree) not found; the benchmark is skipped")
endif()
