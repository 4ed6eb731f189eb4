# fusion: the desktop-side Ice adapter over rc_fusion (libs/fusion: rc::fusion::StreamFusion).
# rc_fusion_config: the Fusion.* keys read into the library's config (tests/unit/fusion-component).
rc_add_component(fusion
  SOURCES src/main.cpp
  CORE rc_fusion_config src/config.cpp
  CORE_LIBS rc_fusion rc_calibration rc_runtime
  SLICE RcFusion RcLaser RcCamera RcOdometry
  LIBS rc_fusion rc_calibration rc_io rc_runtime)
