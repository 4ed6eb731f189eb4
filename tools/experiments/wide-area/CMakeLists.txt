# The wide-area experiment (tests/experiments/experiment_wide-area.py): the fusion component's
# core (rc_fusion_core) fed in process by rc_exp_capture (tools/experiments/board), and the
# desktop's mapper (rc_mapping) correcting the sweep poses the victims are accumulated in.
if(TARGET rc_fusion_core AND TARGET rc_exp_capture AND TARGET rc_mapping)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
  add_executable(rc-experiment-wide-area wide_area.cpp)
  target_link_libraries(rc-experiment-wide-area PRIVATE rc_exp_capture rc_fusion_core rc_mapping opencv_core opencv_imgproc opencv_imgcodecs)
  target_include_directories(rc-experiment-wide-area PRIVATE ${OpenCV_INCLUDE_DIRS})
endif()
