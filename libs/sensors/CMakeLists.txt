# Laser line assembly (joint angle per beam, sweeps) and the SCIP 2.0 driver.
add_library(rc_sensors STATIC src/line_assembly.cpp src/laser_conversions.cpp src/panorama.cpp src/odometry.cpp)
target_include_directories(rc_sensors PUBLIC include)
target_link_libraries(rc_sensors PUBLIC rc_geometry)

include(${CMAKE_CURRENT_SOURCE_DIR}/scip.cmake)
