# simulator: the scene, clock and true poses; serves the simulated hardware (RcSimulator.ice).
# rc_simworld (world, cameras, paced clock; no Ice) is also used in process by the experiments,
# the benches and tests/unit/simulator.
rc_add_component(simulator
  SOURCES src/main.cpp
  CORE rc_simworld src/world.cpp src/cameras.cpp src/clock.cpp
  CORE_LIBS rc_simulation rc_geometry Threads::Threads
  SLICE RcSimulator
  LIBS rc_runtime rc_calibration
  OPENCV core)
