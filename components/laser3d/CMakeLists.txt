# laser3d: laser + actuator as RoboCompLaser3D and rc.Laser3DExt. rc_laser3d_core (the Ice-free Core,
# the drivers and their registry, the Slice conversions) is what tests/unit/laser3d links.
rc_add_component(laser3d
  SOURCES src/main.cpp
  CORE rc_laser3d_core src/core.cpp src/conversions.cpp src/drivers_factory.cpp src/sim_drivers.cpp
       src/scip_laser_driver.cpp src/stepper_driver.cpp
  CORE_LIBS rc_runtime rc_sensors rc_scip rc_simulation
  SLICE Laser3D RcLaser RcSimulator)
