# rc_add_subfolders([EXCEPT <names>]): add_subdirectory() for every folder below the current one
# that holds a CMakeLists.txt, in name order, so that a new component, unit-test folder or
# experiment is picked up by being there (components/, tests/unit/, tools/experiments/); the
# glob is CONFIGURE_DEPENDS, so the next build re-runs CMake when such a folder appears.
macro(rc_add_subfolders)
  cmake_parse_arguments(_rc_sf "" "" "EXCEPT" ${ARGN})
  file(GLOB _rc_sf_lists CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
  foreach(_rc_sf_list ${_rc_sf_lists})
    get_filename_component(_rc_sf_dir ${_rc_sf_list} DIRECTORY)
    if(NOT _rc_sf_dir IN_LIST _rc_sf_EXCEPT)
      add_subdirectory(${_rc_sf_dir})
    endif()
  endforeach()
endmacro()
