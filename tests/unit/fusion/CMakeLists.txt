# The reference fusion (OpenCV, double, a slerp per beam): the baseline of test_fusion_kernels and
# of bench_fusion.
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
add_library(rc_fusion_baseline STATIC baseline/fusion_baseline.cpp)
target_include_directories(rc_fusion_baseline PUBLIC baseline)
target_include_directories(rc_fusion_baseline SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rc_fusion_baseline PUBLIC rc_fusion opencv_core PRIVATE opencv_calib3d)

# The fusion tests, with their own main: --kernels=auto|generic|avx512 picks the Fuser kernel set
# (kernels.hpp). They run as they are (auto), and once more with the generic kernels as
# generic_loops.*, so that the loops CPUs without AVX-512 run stay tested on machines with it.
add_executable(test_fusion test_main.cpp test_pose_buffer.cpp test_geometry.cpp test_images.cpp
               test_thermo_map.cpp test_io.cpp test_fuser_options.cpp test_victims.cpp test_time_blend.cpp
               test_pipeline.cpp test_sweep_assembler.cpp test_victim_tracker.cpp test_victims_placed.cpp test_stream_fusion.cpp
               test_echoes.cpp test_thermal_coverage.cpp test_thermal_alignment.cpp test_stream_fallback_frames.cpp)
target_link_libraries(test_fusion PRIVATE rc_fusion rc_sensors GTest::gtest)
gtest_discover_tests(test_fusion DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
gtest_discover_tests(test_fusion TEST_PREFIX "generic_loops." EXTRA_ARGS --kernels=generic DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS unit)

# Both kernel sets on one sweep: byte-identical, and within the baseline's stated tolerance.
rc_add_unit_test(test_fusion_kernels SOURCES test_kernels.cpp LIBS rc_fusion rc_fusion_baseline)

# The AVX-512 translation unit holds only its kernels (nothing a CPU without AVX-512 could run).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  add_test(NAME FuserKernels.Avx512UnitHoldsOnlyItsKernels
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} "-DOBJECTS=$<JOIN:$<TARGET_OBJECTS:rc_fusion>,|>"
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_avx512_unit.cmake)
  set_tests_properties(FuserKernels.Avx512UnitHoldsOnlyItsKernels PROPERTIES LABELS unit)
endif()

# The fused-point schema against the Slice constants and the mapping reader.
rc_add_unit_test(test_fusion_schema SOURCES test_schema.cpp LIBS rc_fusion rc_mapping rc_interfaces)
