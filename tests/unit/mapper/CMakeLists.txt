# components/mapper: its Slice <-> library conversions and its Mapper.* keys.
rc_add_unit_test(test_mapper_conversions
  SOURCES test_conversions.cpp
  LIBS rc_mapper_conv)
rc_add_unit_test(test_mapper_config
  SOURCES test_config.cpp
  LIBS rc_mapper_conv)
