# components/novelty: its Slice <-> library conversions (libs/novelty has tests/unit/novelty).
rc_add_unit_test(test_novelty_conversions
  SOURCES test_conversions.cpp
  LIBS rc_novelty_conv)
