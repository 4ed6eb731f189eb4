# thermalcamera: a thermal camera on a pan table as rc.ThermalCamera; drivers sim and y16.
rc_add_component(thermalcamera
  SOURCES src/main.cpp
  CORE rc_thermalcamera_core src/drivers_factory.cpp src/sim_driver.cpp src/y16_driver.cpp
  CORE_LIBS rc_runtime rc_sensors rc_simulation opencv_core opencv_videoio
  SLICE RcCamera RcSimulator
  OPENCV core videoio)
