# mapper: registers fused sweeps into a global map (rc_mapping) and serves rc::Mapper.
# rc_mapper_conv: the Slice <-> library conversions and the Mapper.* keys (tests/unit/mapper).
rc_add_component(mapper
  SOURCES src/main.cpp
  CORE rc_mapper_conv src/conversions.cpp src/config.cpp
  CORE_LIBS rc_mapping rc_interfaces rc_runtime
  SLICE RcMapper RcFusion
  LIBS rc_runtime
  OPENCV core imgcodecs)
