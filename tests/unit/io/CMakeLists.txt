rc_add_unit_test(test_io
  SOURCES test_ply.cpp test_pcd.cpp
  LIBS rc_io)
