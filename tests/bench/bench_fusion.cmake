# bench_fusion: the fusion component's per-sweep steps (rc::fusion::fuseSweep with the Fuser)
# against the same steps with the OpenCV fusion (rc_fusion_baseline, tests/unit/fusion/baseline)
# on a simulated sweep, configured by etc/fusion.conf through the component's own reader
# (components/fusion/src/config.cpp); driven by tests/bench/bench_fusion.py (`tools/rc bench fusion`).
add_executable(bench_fusion ${CMAKE_CURRENT_LIST_DIR}/bench_fusion.cpp
               ${CMAKE_CURRENT_LIST_DIR}/../../components/fusion/src/config.cpp)
target_include_directories(bench_fusion PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../../components/fusion/src)
target_link_libraries(bench_fusion PRIVATE rc_fusion rc_fusion_baseline rc_sensors rc_simulation rc_io
                      rc_calibration rc_runtime)
target_compile_definitions(bench_fusion PRIVATE
  RC_DEFAULT_SCENE="${CMAKE_CURRENT_LIST_DIR}/../../etc/scenes/wide-area.scene"
  RC_DEFAULT_CONFIG="${CMAKE_CURRENT_LIST_DIR}/../../etc/fusion.conf")
