# fusion: the desktop-side Ice adapter over rc_fusion (libs/fusion). rc_fusion_core holds the
# Ice-free logic (buffers, sweep completion, victims, config and file output) for tests.
rc_add_component(fusion
  SOURCES src/main.cpp
  CORE rc_fusion_core src/core.cpp src/io.cpp src/pipeline.cpp
  CORE_LIBS rc_fusion rc_runtime opencv_core
  SLICE RcFusion RcLaser RcCamera RcOdometry
  OPENCV core)
