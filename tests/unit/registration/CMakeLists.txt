rc_add_unit_test(test_registration
  SOURCES test_registration.cpp
  LIBS rc_registration rc_io)
add_test(NAME rc_register_cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_rc_register.py $<TARGET_FILE:rc-register>)
set_tests_properties(rc_register_cli PROPERTIES LABELS unit TIMEOUT 120)
