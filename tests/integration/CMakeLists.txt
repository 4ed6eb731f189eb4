# Integration tests: real processes over Ice on loopback, called from Python and C++ clients.
add_executable(test_laser3d_client laser3d_client.cpp)
target_link_libraries(test_laser3d_client PRIVATE rc_interfaces GTest::gtest_main)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc videoio)
add_executable(test_make_video make_video.cpp)
target_link_libraries(test_make_video PRIVATE opencv_core opencv_imgproc opencv_videoio)

set(PY /usr/bin/python3)
# Every test_*.py here is one ctest test; extra C++ clients come from *.cmake files beside them.
file(GLOB RC_INTEGRATION_PY CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
set(RC_INTEGRATION_TESTS)
foreach(f ${RC_INTEGRATION_PY})
  get_filename_component(n ${f} NAME_WE)
  string(REGEX REPLACE "^test_" "" n ${n})
  list(APPEND RC_INTEGRATION_TESTS ${n})
endforeach()
file(GLOB RC_INTEGRATION_CMAKE CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(f ${RC_INTEGRATION_CMAKE})
  include(${f})
endforeach()
# tests/rcunittest.py exits 77 when a test skipped (ctest: Skipped, not Passed).
foreach(t ${RC_INTEGRATION_TESTS})
  add_test(NAME integration_${t} COMMAND ${PY} ${PROJECT_SOURCE_DIR}/tests/rcunittest.py test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(integration_${t} PROPERTIES LABELS integration TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "RC_BUILD_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
# Four short demo runs (about a minute each on 2 cores, more on a loaded machine).
if(TEST integration_reproducible)
  set_tests_properties(integration_reproducible PROPERTIES TIMEOUT 900)
endif()
