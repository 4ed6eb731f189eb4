# components/mapper: its Slice <-> library conversions.
rc_add_unit_test(test_mapper_conversions
  SOURCES test_conversions.cpp
  LIBS rc_mapper_conv)
