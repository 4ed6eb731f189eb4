# mapper: registers fused sweeps into a global map (rc_mapping) and serves rc::Mapper.
rc_add_component(mapper
  SOURCES src/main.cpp
  CORE rc_mapper_conv src/conversions.cpp
  CORE_LIBS rc_mapping rc_interfaces rc_runtime
  SLICE RcMapper RcFusion
  LIBS rc_runtime
  OPENCV core imgcodecs)
