# fusion: the desktop-side Ice adapter over rc_fusion (libs/fusion: rc::fusion::StreamFusion).
add_executable(fusion src/main.cpp src/config.cpp)
target_link_libraries(fusion PRIVATE rc_fusion rc_calibration rc_io rc_runtime)
