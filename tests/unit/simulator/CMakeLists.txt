rc_add_unit_test(test_simulator_clock
  SOURCES test_clock.cpp
  LIBS rc_simworld)
