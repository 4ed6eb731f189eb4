# novelty: rc.NoveltyDetector over libs/novelty; reports on the IceStorm topic "Novelties".
rc_add_component(novelty
  SOURCES src/main.cpp src/conversions.cpp
  SLICE RcNovelty RcMapper
  LIBS rc_runtime rc_novelty rc_io)
