rc_add_unit_test(test_mapping
  SOURCES test_pose_graph.cpp test_voxel_map.cpp test_sweep_io.cpp test_mapper.cpp
  LIBS rc_mapping rc_io)
