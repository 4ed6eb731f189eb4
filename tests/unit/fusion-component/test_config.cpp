// components/fusion: the Fusion.* keys read into the library's config (readFusionConfig). An
// absent key gives the library's default (rc::fusion::StreamFusionConfig{}, the one home of the
// defaults); a key given overrides it in the key's unit; a bad value is a ConfigError naming
// the key.
#include "config.hpp"

#include <Ice/Ice.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace fu = rc::fusion;
namespace rt = rc::runtime;

namespace {

fu::StreamFusionConfig read(const std::vector<std::pair<std::string, std::string>>& keys) {
  Ice::PropertiesPtr props = Ice::createProperties();
  for (const auto& [k, v] : keys) props->setProperty(k, v);
  rt::Config cfg(props, "test.conf");
  return rc::fusioncomp::readFusionConfig(cfg);
}

// The ConfigError's message for `keys` (empty when none is thrown).
std::string error(const std::vector<std::pair<std::string, std::string>>& keys) {
  try {
    read(keys);
  } catch (const rt::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(FusionComponentConfig, AbsentKeysGiveTheLibraryDefaults) {
  const fu::StreamFusionConfig lib;
  const fu::StreamFusionConfig c = read({});
  // Exact: an absent key returns the struct's value untouched (no degree round trip).
  EXPECT_EQ(c.fusion.max_glancing_rad, lib.fusion.max_glancing_rad);
  EXPECT_EQ(c.fusion.frontal_tie_rad, lib.fusion.frontal_tie_rad);
  EXPECT_EQ(c.fusion.thermal_max_distance_m, lib.fusion.thermal_max_distance_m);
  EXPECT_EQ(c.fusion.thermal_edge_mode, lib.fusion.thermal_edge_mode);
  EXPECT_EQ(c.fusion.mixed_edge_rule, lib.fusion.mixed_edge_rule);
  EXPECT_EQ(c.fusion.echo_mixed_rule, lib.fusion.echo_mixed_rule);
  EXPECT_EQ(std::isnan(c.fusion.hot_threshold_c), std::isnan(lib.fusion.hot_threshold_c));
  EXPECT_EQ(c.smooth.enabled, lib.smooth.enabled);
  EXPECT_EQ(c.smooth.half_beams, lib.smooth.half_beams);
  EXPECT_EQ(c.chunk.chunk_s, lib.chunk.chunk_s);
  EXPECT_EQ(c.chunk.thermal_fallback_margin_s, lib.chunk.thermal_fallback_margin_s);
  EXPECT_EQ(c.time_blend_max_gap_s, lib.time_blend_max_gap_s);
  EXPECT_EQ(c.victims.detection.min_points, lib.victims.detection.min_points);
  EXPECT_EQ(c.victims.evidence_sweeps, lib.victims.evidence_sweeps);
  EXPECT_EQ(c.assembly.odometry_source, lib.assembly.odometry_source);
  EXPECT_EQ(c.sweep_history, lib.sweep_history);
  EXPECT_EQ(c.victim_evidence_max, lib.victim_evidence_max);
}

TEST(FusionComponentConfig, KeysOverrideInTheirUnits) {
  const fu::StreamFusionConfig c = read({{"Fusion.MaxGlancingDeg", "30"},
                                         {"Fusion.ThermalEdgeMode", "nearest"},
                                         {"Fusion.MixedEdgeRule", "off"},
                                         {"Fusion.SmoothHalfBeams", "3"},
                                         {"Fusion.NormalHalfBeams", "8"},
                                         {"Fusion.NormalHalfLines", "2"},
                                         {"Fusion.ChunkSeconds", "0.5"},
                                         {"Fusion.HotThreshold", "35.5"},
                                         {"Fusion.Victims.MinPoints", "17"},
                                         {"Fusion.SweepHistory", "0"},
                                         {"Fusion.Victims.KeptSweeps", "300"},
                                         {"Fusion.Victims.MinSightings", "1"},
                                         {"Fusion.Victims.Refine", "false"},
                                         {"Fusion.Victims.FoldContained", "false"},
                                         {"Fusion.Victims.MinHotHeight", "0.04"},
                                         {"Fusion.Victims.MinHotConsistency", "0.25"}});
  EXPECT_DOUBLE_EQ(c.fusion.max_glancing_rad, M_PI / 6);  // degrees in the file, radians in the struct
  EXPECT_EQ(c.fusion.thermal_edge_mode, fu::ThermalEdgeMode::Nearest);
  EXPECT_EQ(c.fusion.mixed_edge_rule, fu::MixedEdgeRule::Off);
  EXPECT_EQ(c.smooth.half_beams, 3);
  EXPECT_EQ(c.fusion.normal_half_beams, 8);
  EXPECT_EQ(c.fusion.normal_half_lines, 2);
  EXPECT_EQ(c.chunk.chunk_s, 0.5);
  EXPECT_EQ(c.fusion.hot_threshold_c, 35.5f);
  EXPECT_EQ(c.victims.detection.min_points, 17);
  EXPECT_EQ(c.sweep_history, 1u);  // at least one sweep is kept
  EXPECT_EQ(c.victim_evidence_max, 300u);
  EXPECT_EQ(c.victims.min_sightings, 1u);
  EXPECT_FALSE(c.victims.refine_from_all_sightings);
  EXPECT_FALSE(c.victims.fold_contained);
  EXPECT_TRUE(read({}).victims.fold_contained);
  EXPECT_DOUBLE_EQ(c.victims.detection.body.model.min_hot_p90_m, 0.04);
  EXPECT_DOUBLE_EQ(c.victims.detection.min_hot_consistency, 0.25);
  EXPECT_EQ(read({}).victims.min_sightings, 3u);  // the library's default, shipped
  // "auto" is the NaN threshold (per-sweep binarisation).
  EXPECT_TRUE(std::isnan(read({{"Fusion.HotThreshold", "auto"}}).fusion.hot_threshold_c));
}

TEST(FusionComponentConfig, BadValuesNameTheirKey) {
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{
           {"Fusion.ThermalEdgeMode", "wobble"},
           {"Fusion.MixedEdgeRule", "sometimes"},
           {"Fusion.ThermalMixedBand", "0.7"},
           {"Fusion.FramePruneRotationDeg", "200"},
           {"Fusion.TimeBlendMaxGap", "0"},
           {"Fusion.NormalHalfBeams", "0"},
           {"Fusion.NormalHalfLines", "17"},
           {"Fusion.ThermalFallbackSeconds", "9"},
           {"Fusion.HotThreshold", "warm"},
           {"Fusion.Victims.EvidenceSweeps", "-1"},
           {"Fusion.Victims.KeptSweeps", "-5"},
           {"Fusion.Victims.MinSightings", "0"},
           {"Fusion.Victims.Refine", "maybe"},
           {"Fusion.Victims.FoldContained", "2"},
           {"Fusion.Victims.MinHotHeight", "-0.1"},
           {"Fusion.Victims.MinHotConsistency", "1.5"}}) {
    const std::string msg = error({{key, value}});
    EXPECT_NE(msg.find(key), std::string::npos) << key << "=" << value << ": '" << msg << "'";
  }
  // The message also says where the value came from.
  EXPECT_NE(error({{"Fusion.ThermalEdgeMode", "wobble"}}).find("test.conf"), std::string::npos);
}
