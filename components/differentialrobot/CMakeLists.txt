# differentialrobot: the base as RoboCompDifferentialRobot / GenericBase, 6-DoF odometry on "Odometry";
# drivers sim and robocomp.
rc_add_component(differentialrobot
  SOURCES src/main.cpp
  CORE rc_differentialrobot_core src/drivers_factory.cpp src/sim_driver.cpp src/robocomp_driver.cpp
  CORE_LIBS rc_runtime rc_sensors
  SLICE DifferentialRobot GenericBase RcOdometry RcSimulator)
