rc_add_unit_test(test_io
  SOURCES test_ply.cpp test_pcd.cpp test_output_path.cpp test_json.cpp
  LIBS rc_io)
