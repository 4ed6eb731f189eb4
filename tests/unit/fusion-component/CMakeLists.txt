# components/fusion: its Fusion.* keys read into the library's config (libs/fusion has
# tests/unit/fusion).
rc_add_unit_test(test_fusion_component_config
  SOURCES test_config.cpp
  LIBS rc_fusion_config)
