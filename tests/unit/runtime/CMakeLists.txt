# components/runtime: the driver registry (header-only, Ice-free) and the rc::Pose conversion.
rc_add_unit_test(test_runtime_registry
  SOURCES test_registry.cpp
  LIBS rc_runtime)
rc_add_unit_test(test_runtime_pose
  SOURCES test_pose.cpp
  LIBS rc_runtime)
