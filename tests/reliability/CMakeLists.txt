# Reliability under faults, load and bad input (label `reliability`): real processes on loopback,
# driven from Python through tests/integration/rcharness.py. Every test_*.py here is one ctest test.
set(PY /usr/bin/python3)
file(GLOB RC_RELIABILITY_PY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(f ${RC_RELIABILITY_PY})
  get_filename_component(n ${f} NAME_WE)
  string(REGEX REPLACE "^test_" "" n ${n})
  add_test(NAME reliability_${n} COMMAND ${PY} -m unittest -v test_${n} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(reliability_${n} PROPERTIES LABELS reliability TIMEOUT 240
                       ENVIRONMENT "RC_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
# A helper that loads one file with one of the project's parsers (bad-file tests).
add_executable(rc_load_file load_file.cpp)
target_link_libraries(rc_load_file PRIVATE rc_io rc_simulation rc_recording)
