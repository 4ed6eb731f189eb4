find_package(TBB REQUIRED)
rc_add_unit_test(test_novelty
  SOURCES test_emd.cpp test_gmm.cpp test_superquadric.cpp test_detector.cpp test_voxel.cpp test_parallel.cpp
  LIBS rc_novelty TBB::tbb)
# test_parallel.cpp tests the library's private executor header (libs/novelty/src/parallel.hpp).
target_include_directories(test_novelty PRIVATE ${PROJECT_SOURCE_DIR}/libs/novelty/src)
