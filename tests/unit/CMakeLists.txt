# Folders mirror libs/ and components/ (one test binary per library or component part); each
# folder registers its own with rc_add_unit_test.
include(GoogleTest)
function(rc_add_unit_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

rc_add_subfolders()
