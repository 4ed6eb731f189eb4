# The component runtime, then every folder here with a CMakeLists.txt: one component each, declared
# by one rc_add_component() call (cmake/RcComponent.cmake).
add_subdirectory(runtime)
file(GLOB children LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  get_filename_component(c ${child} NAME)
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt AND NOT c STREQUAL "runtime")
    add_subdirectory(${c})
  endif()
endforeach()
