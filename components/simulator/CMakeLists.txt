# simulator: serves the simulated hardware (RcSimulator.ice) over the robot in its scene that
# libs/simulation runs (World, CameraSim, PacedClock; the experiments, the benches and
# tests/unit/simulation drive the same classes in process).
rc_add_component(simulator
  SOURCES src/main.cpp
  SLICE RcSimulator
  LIBS rc_simulation rc_runtime rc_calibration
  OPENCV core)
