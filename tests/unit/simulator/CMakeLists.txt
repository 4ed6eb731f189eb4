rc_add_unit_test(test_simulator_clock
  SOURCES test_clock.cpp test_cameras.cpp
  LIBS rc_simworld)
