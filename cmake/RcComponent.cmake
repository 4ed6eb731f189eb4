# rc_add_component: a component is one call in components/<name>/CMakeLists.txt.
#
#   rc_add_component(<name>
#     SOURCES   <files>       the executable's files (src/main.cpp, ...); binary build/bin/<name>
#     [CORE     <target> <files>]
#                             a static library <target> of the files that tests and tools also use
#                             (the Ice-free core, the drivers and their registry, conversions); the
#                             executable links it
#     [CORE_LIBS <targets>]   what the core links (PUBLIC: whoever links the core gets them)
#     [SLICE    <names>]      the interfaces it serves or calls, as interfaces/<name>.ice (checked
#                             at configure time; the generated code is in rc_interfaces)
#     [LIBS     <targets>]    what the executable links besides the core
#     [OPENCV   <modules>])   OpenCV 4 modules (core, imgproc, videoio, ...): found here, linked to
#                             the executable; a core that needs them names opencv_<module> in CORE_LIBS
#                             (OpenCV's targets carry their include path)
#
# Sources are relative to the calling folder, whose src/ is on the include path of both targets.
function(rc_add_component name)
  cmake_parse_arguments(C "" "" "SOURCES;CORE;CORE_LIBS;SLICE;LIBS;OPENCV" ${ARGN})
  set(core "")
  if(C_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "rc_add_component(${name}): unknown arguments ${C_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT C_SOURCES)
    message(FATAL_ERROR "rc_add_component(${name}): SOURCES is required")
  endif()
  foreach(ice ${C_SLICE})
    if(NOT EXISTS ${RC_SLICE_DIR}/${ice}.ice)
      message(FATAL_ERROR "rc_add_component(${name}): SLICE ${ice}: no interfaces/${ice}.ice")
    endif()
  endforeach()
  if(C_OPENCV)
    find_package(OpenCV 4 REQUIRED COMPONENTS ${C_OPENCV})
  endif()

  if(C_CORE)
    list(POP_FRONT C_CORE core)
    if(NOT C_CORE)
      message(FATAL_ERROR "rc_add_component(${name}): CORE ${core} has no files")
    endif()
    add_library(${core} STATIC ${C_CORE})
    target_include_directories(${core} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${core} PUBLIC ${C_CORE_LIBS})
  elseif(C_CORE_LIBS)
    message(FATAL_ERROR "rc_add_component(${name}): CORE_LIBS without CORE")
  endif()

  add_executable(${name} ${C_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  if(core)
    target_link_libraries(${name} PRIVATE ${core})
  endif()
  if(C_SLICE)
    target_link_libraries(${name} PRIVATE rc_interfaces)
  endif()
  target_link_libraries(${name} PRIVATE ${C_LIBS})
  foreach(m ${C_OPENCV})
    target_link_libraries(${name} PRIVATE opencv_${m})
  endforeach()
  if(C_OPENCV)
    target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  endif()
  set_property(TARGET ${name} PROPERTY RC_SLICE ${C_SLICE})
endfunction()
