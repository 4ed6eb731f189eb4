# fusion: the desktop-side Ice adapter over rc_fusion (libs/fusion: rc::fusion::StreamFusion).
rc_add_component(fusion
  SOURCES src/main.cpp src/config.cpp
  SLICE RcFusion RcLaser RcCamera RcOdometry
  LIBS rc_fusion rc_calibration rc_io rc_runtime)
