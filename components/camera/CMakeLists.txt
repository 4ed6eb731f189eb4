find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio)
add_executable(camera src/main.cpp src/sim_driver.cpp src/v4l2_driver.cpp)
target_link_libraries(camera PRIVATE rc_runtime rc_calibration opencv_core opencv_imgproc opencv_videoio)
target_include_directories(camera PRIVATE src ${OpenCV_INCLUDE_DIRS})
