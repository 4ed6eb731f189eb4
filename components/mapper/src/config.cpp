// The mapper component's Mapper.* keys read into the library's config (config.hpp).
#include "config.hpp"

#include <stdexcept>
#include <string>

namespace rt = rc::runtime;
namespace mp = rc::mapping;

namespace rc::mappercomp {

mp::MapperConfig readMapperConfig(rt::Config& cfg) {
  mp::MapperConfig c;
  try {
    c.mode = mp::parseMode(cfg.str("Mapper.Mode", mp::modeName(c.mode)));
  } catch (const std::invalid_argument& e) {
    throw rt::ConfigError(std::string("Mapper.Mode in ") + cfg.source() + ": " + e.what());
  }
  auto& r = c.registration;
  r.method = cfg.str("Mapper.Method", r.method);
  r.voxel_m = cfg.number("Mapper.RegistrationVoxel", r.voxel_m);
  r.adaptive_gate = cfg.flag("Mapper.AdaptiveGate", r.adaptive_gate);
  r.max_correspondence_m = cfg.number("Mapper.MaxCorrespondence", r.max_correspondence_m);
  r.coarse_correspondence_m = cfg.number("Mapper.CoarseCorrespondence", r.coarse_correspondence_m);
  r.inlier_distance_m = cfg.number("Mapper.InlierDistance", r.inlier_distance_m);
  r.max_iterations = cfg.integer("Mapper.MaxIterations", r.max_iterations);
  r.threads = cfg.integer("Mapper.Threads", r.threads);
  c.map_voxel_m = cfg.number("Mapper.MapVoxel", c.map_voxel_m);
  c.max_range_m = cfg.number("Mapper.MaxRange", c.max_range_m);
  c.submap_keyframes = cfg.integer("Mapper.SubmapKeyframes", c.submap_keyframes);
  c.keyframes.distance_m = cfg.number("Mapper.KeyframeDistance", c.keyframes.distance_m);
  c.keyframes.angle_rad = cfg.number("Mapper.KeyframeAngle", c.keyframes.angle_rad);
  c.min_fitness = cfg.number("Mapper.MinFitness", c.min_fitness);
  c.max_rmse_m = cfg.number("Mapper.MaxRmse", c.max_rmse_m);
  c.loop_radius_m = cfg.number("Mapper.LoopRadius", c.loop_radius_m);
  c.loop_min_gap = cfg.integer("Mapper.LoopMinGap", c.loop_min_gap);
  c.loop_min_fitness = cfg.number("Mapper.LoopMinFitness", c.loop_min_fitness);
  c.loop_max_rmse_m = cfg.number("Mapper.LoopMaxRmse", c.loop_max_rmse_m);
  c.deskew.enabled = cfg.flag("Mapper.Deskew", c.deskew.enabled);
  c.deskew.slice_s = cfg.number("Mapper.DeskewSlice", c.deskew.slice_s);
  auto& st = c.surface_temperature;
  st.enabled = cfg.flag("Mapper.SurfaceTemperature", st.enabled);
  st.normal_tolerance_m = cfg.number("Mapper.SurfaceNormalTolerance", st.normal_tolerance_m);
  st.tangential_tolerance_m = cfg.number("Mapper.SurfaceTangentialTolerance", st.tangential_tolerance_m);
  st.min_block_voxels = cfg.integer("Mapper.SurfaceMinBlockVoxels", st.min_block_voxels);
  try {
    st.validate();
  } catch (const std::invalid_argument& e) {
    throw rt::ConfigError(std::string("Mapper.SurfaceNormalTolerance / SurfaceTangentialTolerance / "
                                      "SurfaceMinBlockVoxels in ") +
                          cfg.source() + ": " + e.what());
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw rt::ConfigError(std::string("Mapper.* keys in ") + cfg.source() + ": " + e.what());
  }
  return c;
}

}  // namespace rc::mappercomp
