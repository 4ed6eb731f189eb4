# libs/simulation: scenes and ray casting, the simulated laser and actuator, the robot base
# (kinematics, terrain, paths), simulated odometry, cameras
# (intrinsics, radiometry, renderers, appearance). OpenCV's calib3d is the reference
# implementation for projection and undistortion.
find_package(OpenCV 4 REQUIRED COMPONENTS core calib3d)
rc_add_unit_test(test_simulation
  SOURCES test_scene.cpp test_laser.cpp test_laser_echoes.cpp test_actuator.cpp
          test_robot.cpp test_path.cpp test_terrain.cpp test_odometry_noise.cpp
          test_scene_paths.cpp
          test_camera.cpp test_thermal.cpp test_render.cpp test_appearance.cpp
  LIBS rc_simulation opencv_core opencv_calib3d)
target_include_directories(test_simulation SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(test_simulation PRIVATE
  RC_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../../etc/scenes")

# The building generator and the victim postures it uses (own binary: its invariants run over
# many seeds).
rc_add_unit_test(test_building
  SOURCES test_building_generator.cpp test_victim_postures.cpp
  LIBS rc_simulation)

# The simulated robot in its scene: the paced clock against a fake wall clock, the cameras'
# frames in simulated time (World, CameraSim, PacedClock).
rc_add_unit_test(test_simulator_clock
  SOURCES test_clock.cpp test_cameras.cpp
  LIBS rc_simulation)
