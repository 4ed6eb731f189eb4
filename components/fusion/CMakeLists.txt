# fusion: the desktop-side Ice adapter over rc_fusion (libs/fusion). rc_fusion_core holds the
# Ice-free logic (buffers, sweep completion, victims, config and file output) for tests.
if(TARGET rc_fusion)
  find_package(OpenCV 4 REQUIRED COMPONENTS core)
  add_library(rc_fusion_core STATIC src/core.cpp src/io.cpp src/pipeline.cpp)
  target_include_directories(rc_fusion_core PUBLIC src ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(rc_fusion_core PUBLIC rc_fusion rc_runtime PRIVATE opencv_core)
  add_executable(fusion src/main.cpp)
  target_link_libraries(fusion PRIVATE rc_fusion_core)
endif()
