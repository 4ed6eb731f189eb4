# The lab-room mapping experiment: fused sweeps made from the simulator's models, mapped in the
# four modes (driven by tests/experiments/experiment_lab-room.py).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(rc_lab_room_sweeps STATIC sim_sweeps.cpp)
target_include_directories(rc_lab_room_sweeps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rc_lab_room_sweeps PUBLIC rc_mapping rc_fusion rc_simulation rc_geometry Threads::Threads)
add_executable(rc-experiment-lab-room main.cpp)
target_link_libraries(rc-experiment-lab-room PRIVATE rc_cli rc_lab_room_sweeps rc_mapping rc_io opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(rc-experiment-lab-room PRIVATE ${OpenCV_INCLUDE_DIRS})
