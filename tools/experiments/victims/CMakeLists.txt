# The victims experiment (tests/experiments/experiment_victims.py): generated buildings
# (rc::sim::generateBuilding), the shipped pipeline in one process (rc_exp_capture's simulated
# robot and renderers, rc::fusion::StreamFusion with the library defaults = etc/fusion.conf, the
# desktop's mapper), scored against each victim's visible body.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_executable(rc-experiment-victims victims.cpp)
target_link_libraries(rc-experiment-victims PRIVATE rc_exp_rig rc_io rc_exp_capture rc_fusion rc_mapping rc_simulation rc_cli opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(rc-experiment-victims PRIVATE ${OpenCV_INCLUDE_DIRS})
