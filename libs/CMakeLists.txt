# Pure C++ libraries: no Ice, no Qt. In dependency order.
foreach(lib geometry sensors simulation io calibration fusion registration mapping novelty recording)
  add_subdirectory(${lib})
endforeach()
