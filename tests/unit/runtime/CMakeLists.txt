# components/runtime: the driver registry (header-only, Ice-free).
rc_add_unit_test(test_runtime_registry
  SOURCES test_registry.cpp
  LIBS rc_runtime)
