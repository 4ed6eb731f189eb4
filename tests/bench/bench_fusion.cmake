# bench_fusion: rc::fusion::Fuser against the straightforward OpenCV fusion (rc_fusion_baseline,
# tests/unit/fusion/baseline) on a simulated sweep (driven by tests/bench/bench_fusion.py through
# `tools/rc bench fusion`).
add_executable(bench_fusion ${CMAKE_CURRENT_LIST_DIR}/bench_fusion.cpp)
target_link_libraries(bench_fusion PRIVATE rc_fusion rc_fusion_baseline rc_sensors rc_simworld rc_simulation)
target_compile_definitions(bench_fusion PRIVATE
  RC_DEFAULT_SCENE="${CMAKE_CURRENT_LIST_DIR}/../../etc/scenes/wide-area.scene")
