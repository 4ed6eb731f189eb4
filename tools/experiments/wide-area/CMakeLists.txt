# The wide-area experiment (tests/experiments/experiment_wide-area.py): the live fusion the
# component runs (rc::fusion::StreamFusion) fed in process by rc_exp_capture
# (tools/experiments/board), and the desktop's mapper (rc_mapping) correcting the sweep poses the
# victims are accumulated in.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(rc-experiment-wide-area wide_area.cpp)
target_link_libraries(rc-experiment-wide-area PRIVATE rc_cli rc_exp_rig rc_io rc_exp_capture rc_fusion rc_mapping opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(rc-experiment-wide-area PRIVATE ${OpenCV_INCLUDE_DIRS})
