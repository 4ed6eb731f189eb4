# camera: an RGB camera as RoboCompCameraSimple and rc.CameraExt; drivers sim and v4l2.
rc_add_component(camera
  SOURCES src/main.cpp
  CORE rc_camera_core src/drivers_factory.cpp src/sim_driver.cpp src/v4l2_driver.cpp
  CORE_LIBS rc_runtime rc_calibration opencv_core opencv_imgproc opencv_videoio
  SLICE CameraSimple RcCamera RcSimulator
  OPENCV core imgproc videoio)
