find_package(TBB REQUIRED)
rc_add_unit_test(test_novelty
  SOURCES test_emd.cpp test_gmm.cpp test_superquadric.cpp test_detector.cpp test_voxel.cpp
  LIBS rc_novelty TBB::tbb)
