# What RoboComp's generated generic worker does, as a small library: config, CommonBehavior,
# compute loop, proxies with retry, IceStorm publishers and subscribers, clean shutdown.
add_library(rc_runtime STATIC src/component.cpp src/log.cpp src/topics.cpp src/rig.cpp src/peer.cpp)
target_include_directories(rc_runtime PUBLIC include)
target_link_libraries(rc_runtime PUBLIC rc_interfaces rc_geometry Threads::Threads)
