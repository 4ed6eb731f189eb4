# Pure C++ libraries: no Ice, no Qt.
foreach(lib geometry sensors simulation io calibration fusion registration mapping novelty recording)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
