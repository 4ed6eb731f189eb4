rc_add_unit_test(test_simulation
  SOURCES test_scene.cpp test_laser.cpp test_actuator.cpp
  LIBS rc_simulation)
target_compile_definitions(test_simulation PRIVATE
  RC_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc/scenes")

# The building generator and the victim postures it uses (own binary: its invariants run over
# many seeds).
rc_add_unit_test(test_building
  SOURCES test_building_generator.cpp test_victim_postures.cpp
  LIBS rc_simulation)
