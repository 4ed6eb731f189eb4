rc_add_unit_test(test_recording
  SOURCES test_recording.cpp
  LIBS rc_recording)
