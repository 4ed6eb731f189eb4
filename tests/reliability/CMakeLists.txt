# Reliability under faults, load and bad input (label `reliability`): real processes on loopback,
# driven from Python through tests/integration/rcharness.py. Every test_*.py here is one ctest test.
set(PY /usr/bin/python3)
file(GLOB RC_RELIABILITY_PY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
# tests/rcunittest.py exits 77 when a test skipped (ctest: Skipped, not Passed). A class named
# *Heavy is its own test with label `heavy` (minutes, gigabytes; not in tools/rc test).
set(RC_RUN ${PY} ${PROJECT_SOURCE_DIR}/tests/rcunittest.py)
set(RC_ENV "RC_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
foreach(f ${RC_RELIABILITY_PY})
  get_filename_component(n ${f} NAME_WE)
  string(REGEX REPLACE "^test_" "" n ${n})
  # Test classes: those deriving from unittest.TestCase, and the *Heavy ones (any base).
  file(STRINGS ${f} classes REGEX "^class [A-Za-z0-9_]+(Heavy\\(|\\(.*unittest\\.TestCase\\))")
  set(light)
  set(heavy)
  foreach(cl ${classes})
    string(REGEX REPLACE "^class ([A-Za-z0-9_]+).*" "\\1" cl "${cl}")
    if(cl MATCHES "Heavy$")
      list(APPEND heavy test_${n}.${cl})
    else()
      list(APPEND light test_${n}.${cl})
    endif()
  endforeach()
  if(light)
    add_test(NAME reliability_${n} COMMAND ${RC_RUN} ${light} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(reliability_${n} PROPERTIES LABELS reliability TIMEOUT 240 SKIP_RETURN_CODE 77 ENVIRONMENT "${RC_ENV}")
  endif()
  if(heavy)
    add_test(NAME reliability_${n}_heavy COMMAND ${RC_RUN} ${heavy} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(reliability_${n}_heavy PROPERTIES LABELS heavy TIMEOUT 1200 SKIP_RETURN_CODE 77
                         ENVIRONMENT "${RC_ENV};RC_RELIABILITY_HEAVY=1")
  endif()
endforeach()
# A helper that loads one file with one of the project's parsers (bad-file tests).
add_executable(rc_load_file load_file.cpp)
target_link_libraries(rc_load_file PRIVATE rc_io rc_simulation rc_recording)
