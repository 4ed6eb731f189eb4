rc_add_unit_test(test_geometry
  SOURCES test_pose.cpp test_kinematics.cpp test_rig.cpp
  LIBS rc_geometry)
