# The board experiment (tests/experiments/experiment_board.py) and the in-process capture both
# fusion experiments share (rc_exp_capture: libs/simulation's World + cameras rendered at true poses).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(rc_exp_capture STATIC sim_capture.cpp)
target_include_directories(rc_exp_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_exp_capture PUBLIC rc_exp_rig rc_sensors rc_simulation rc_geometry rc_fusion)

add_executable(rc-experiment-board board.cpp board_echoes.cpp)
target_link_libraries(rc-experiment-board PRIVATE rc_cli rc_exp_capture rc_exp_rig rc_io rc_fusion opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(rc-experiment-board PRIVATE ${OpenCV_INCLUDE_DIRS})
