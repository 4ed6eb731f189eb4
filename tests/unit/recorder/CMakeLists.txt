# components/recorder: its Slice <-> recording conversions (libs/recording has
# tests/unit/recording).
rc_add_unit_test(test_recorder_conversions
  SOURCES test_conversions.cpp
  LIBS rc_recorder_core)
