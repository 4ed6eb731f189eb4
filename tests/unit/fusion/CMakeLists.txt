rc_add_unit_test(test_fusion
  SOURCES test_pose_buffer.cpp test_geometry.cpp test_images.cpp test_thermo_map.cpp test_io.cpp
          test_fuser_options.cpp test_victims.cpp test_time_blend.cpp
          test_pipeline.cpp test_sweep_assembler.cpp test_victim_tracker.cpp test_stream_fusion.cpp
  LIBS rc_fusion rc_sensors)
# The same tests once more with the fuser's hand-written AVX-512 paths off (RC_FUSION_GENERIC=1),
# so that the generic loops other CPUs run stay tested on machines with AVX-512.
gtest_discover_tests(test_fusion TEST_PREFIX "generic_loops." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS unit ENVIRONMENT RC_FUSION_GENERIC=1)
# The fused-point schema against the Slice constants and the mapping reader.
rc_add_unit_test(test_fusion_schema SOURCES test_schema.cpp LIBS rc_fusion rc_mapping rc_interfaces)
