# recorder: the robot's streams into one .rcrec file; the replay publisher shares its code.
rc_add_component(recorder
  SOURCES src/main.cpp
  CORE rc_recorder_core src/recorder.cpp src/conversions.cpp
  CORE_LIBS rc_runtime rc_recording
  SLICE RcLaser RcCamera RcOdometry RcSimulator)
