# differentialrobot: the base as RoboCompDifferentialRobot / GenericBase, 6-DoF odometry on "Odometry".
rc_add_component(differentialrobot
  SOURCES src/main.cpp
  SLICE DifferentialRobot GenericBase RcOdometry RcSimulator
  LIBS rc_runtime rc_sensors)
