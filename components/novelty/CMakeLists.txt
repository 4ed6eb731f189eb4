# novelty: rc.NoveltyDetector over libs/novelty; reports on the IceStorm topic "Novelties".
# rc_novelty_conv: its Slice <-> library conversions (tests/unit/novelty-component).
rc_add_component(novelty
  SOURCES src/main.cpp
  CORE rc_novelty_conv src/conversions.cpp
  CORE_LIBS rc_novelty rc_io rc_interfaces rc_runtime
  SLICE RcNovelty RcMapper
  LIBS rc_runtime rc_novelty rc_io)
