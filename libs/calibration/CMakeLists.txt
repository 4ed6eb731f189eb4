# Calibration: camera intrinsics (Zhang's method through OpenCV), laser-camera extrinsics (Tsai's
# linear method + Levenberg-Marquardt with the board-plane constraint), automatic board detection
# in laser sweeps and images, calibration targets as thermal cameras see them (target.hpp: coded
# and ChArUco boards, partial views, either polarity), the thermal camera's pan axis, and the one
# OpenCV camera YAML reader (camera_yaml.hpp), and the self-calibration of a rotating laser's mount
# from its own sweeps (laser_mount.hpp) and its rigid placement on the robot from a drive
# (laser_mount_placement.hpp; placement_rig.hpp: its pairs from the mapper's results and the
# rig file it corrects). Pure C++ (Eigen, OpenCV with its contrib aruco
# module): no Ice, no Qt.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)
add_library(rc_calibration STATIC src/intrinsics.cpp src/extrinsics.cpp src/board_detect.cpp src/pan.cpp src/rig_yaml.cpp
            src/target.cpp src/saddle_grid.cpp src/camera_yaml.cpp src/laser_mount.cpp src/board_pairs.cpp
            src/laser_mount_placement.cpp src/placement_rig.cpp src/pan_bundle.cpp)
target_include_directories(rc_calibration PUBLIC include)
target_include_directories(rc_calibration SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rc_calibration PUBLIC ${OpenCV_LIBS} rc_geometry)
