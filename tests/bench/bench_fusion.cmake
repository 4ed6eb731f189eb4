# bench_fusion: rc::fusion::Fuser against the straightforward OpenCV fusion on a simulated sweep
# (driven by tests/bench/bench_fusion.py through `tools/rc bench fusion`).
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
add_executable(bench_fusion ${CMAKE_CURRENT_LIST_DIR}/bench_fusion.cpp ${CMAKE_CURRENT_LIST_DIR}/bench_fusion_baseline.cpp)
target_include_directories(bench_fusion SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(bench_fusion PRIVATE rc_fusion rc_sensors rc_simworld rc_simulation opencv_core opencv_calib3d)
target_compile_definitions(bench_fusion PRIVATE
  RC_DEFAULT_SCENE="${CMAKE_CURRENT_LIST_DIR}/../../etc/scenes/wide-area.scene")
