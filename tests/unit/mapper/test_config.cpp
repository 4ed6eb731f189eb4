// components/mapper: the Mapper.* keys read into the library's config (readMapperConfig). An
// absent key gives the library's default (rc::mapping::MapperConfig{}); a key given overrides it;
// a bad value is a ConfigError naming the key.
#include "config.hpp"

#include <Ice/Ice.h>
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

namespace mp = rc::mapping;
namespace rt = rc::runtime;

namespace {

mp::MapperConfig read(const std::vector<std::pair<std::string, std::string>>& keys) {
  Ice::PropertiesPtr props = Ice::createProperties();
  for (const auto& [k, v] : keys) props->setProperty(k, v);
  rt::Config cfg(props, "test.conf");
  return rc::mappercomp::readMapperConfig(cfg);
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

TEST(MapperComponentConfig, AbsentKeysGiveTheLibraryDefaults) {
  const mp::MapperConfig lib;
  const mp::MapperConfig c = read({});
  EXPECT_EQ(c.mode, lib.mode);
  EXPECT_EQ(c.registration.method, lib.registration.method);
  EXPECT_EQ(c.map_voxel_m, lib.map_voxel_m);
  EXPECT_EQ(c.deskew.enabled, lib.deskew.enabled);
  EXPECT_EQ(c.deskew.slice_s, lib.deskew.slice_s);
  EXPECT_EQ(c.surface_temperature.enabled, lib.surface_temperature.enabled);
  EXPECT_EQ(c.surface_temperature.normal_tolerance_m, lib.surface_temperature.normal_tolerance_m);
  EXPECT_EQ(c.surface_temperature.tangential_tolerance_m, lib.surface_temperature.tangential_tolerance_m);
  EXPECT_EQ(c.surface_temperature.min_block_voxels, lib.surface_temperature.min_block_voxels);
}

TEST(MapperComponentConfig, SurfaceTemperatureKeysOverrideTheDefaults) {
  const mp::MapperConfig c = read({{"Mapper.SurfaceTemperature", "0"},
                                   {"Mapper.SurfaceNormalTolerance", "0.02"},
                                   {"Mapper.SurfaceTangentialTolerance", "0.01"},
                                   {"Mapper.SurfaceMinBlockVoxels", "7"},
                                   {"Mapper.Deskew", "0"},
                                   {"Mapper.MapVoxel", "0.05"}});
  EXPECT_FALSE(c.surface_temperature.enabled);
  EXPECT_DOUBLE_EQ(c.surface_temperature.normal_tolerance_m, 0.02);
  EXPECT_DOUBLE_EQ(c.surface_temperature.tangential_tolerance_m, 0.01);
  EXPECT_EQ(c.surface_temperature.min_block_voxels, 7);
  EXPECT_FALSE(c.deskew.enabled);
  EXPECT_DOUBLE_EQ(c.map_voxel_m, 0.05);
}

TEST(MapperComponentConfig, BadValuesAreConfigErrorsNamingTheKey) {
  EXPECT_NE(error({{"Mapper.SurfaceMinBlockVoxels", "2"}}).find("SurfaceMinBlockVoxels"), std::string::npos);
  EXPECT_NE(error({{"Mapper.SurfaceMinBlockVoxels", "28"}}).find("min_block_voxels must be in [3, 27]"),
            std::string::npos);
  EXPECT_NE(error({{"Mapper.SurfaceNormalTolerance", "-0.01"}}).find("SurfaceNormalTolerance"), std::string::npos);
  EXPECT_NE(error({{"Mapper.Mode", "sideways"}}).find("Mapper.Mode"), std::string::npos);
  EXPECT_NE(error({{"Mapper.SurfaceTangentialTolerance", "wide"}}), "");
  EXPECT_EQ(error({{"Mapper.SurfaceNormalTolerance", "0"}}), "");  // 0 is valid: same-voxel-plane only
}
