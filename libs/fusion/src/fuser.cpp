// The fuser's public API (rc/fusion/fusion.hpp) and fuse(): the input checks, the geometry pass
// (fuser_geometry.cpp), the image pass (fuser_images.cpp) and the binarised map. The per-point
// loops are the kernels of fuser_kernels*.cpp, chosen once per Fuser (FuserKernels).
#include "fuser_impl.hpp"

#include <algorithm>
#include <ctime>
#include <string>

namespace rc::fusion {

using namespace detail;

namespace {

double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

void Fuser::Impl::checkImages(const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal) {
  // Images: the model is validated once per distinct model (cached), the rest every time.
  auto posesOk = [](const Isometry3d& T, const std::optional<Isometry3d>& W) {
    return T.matrix().allFinite() && (!W || W->matrix().allFinite());
  };
  for (const RgbImage* im : rgb) {
    if (!im) throw InvalidInput("Fuser::fuse: null RGB image");
    models.get(im->model, "RgbImage");
    if (im->bgr.size() != size_t(im->model.width) * im->model.height * 3 || !posesOk(im->T_robot_camera, im->T_world_camera))
      im->validate();
  }
  for (const ThermalImage* im : thermal) {
    if (!im) throw InvalidInput("Fuser::fuse: null thermal image");
    models.get(im->model, "ThermalImage");
    if (im->temperature_c.size() != size_t(im->model.width) * im->model.height ||
        !posesOk(im->T_robot_camera, im->T_world_camera))
      im->validate();
  }
}

void Fuser::Impl::passes(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                         const std::vector<const ThermalImage*>& thermal, FusedCloud& out, bool hot) {
  const double t0 = cpuSeconds();
  geometry(sweep, poses, out);
  const double t1 = cpuSeconds();
  stats.seconds_geometry = t1 - t0;
  stats.rgb_images = rgb.size();
  stats.thermal_images = thermal.size();
  const size_t n = out.size() - ob;
  if (n > 0) {
    images(poses, rgb, thermal, out);  // writes every point's temperature, colour and glancing angle
    if (hot && (!std::isnan(cfg.hot_threshold_c) || stats.with_temperature >= 10)) binarise(out, cfg.hot_threshold_c);
  }
  const double t2 = cpuSeconds();
  stats.seconds_images = t2 - t1;
  stats.seconds_total = t2 - t0;
}

void Fuser::Impl::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
  last_append.valid = false;
  checkImages(rgb, thermal);
  ob = 0;
  passes(sweep, poses, rgb, thermal, out, true);
}

// Every column of two clouds, with its values per point: f(column of a, column of b, k).
template <class F>
void eachColumn(FusedCloud& a, FusedCloud& b, F&& f) {
  f(a.xyz_world, b.xyz_world, 3), f(a.xyz_sensor, b.xyz_sensor, 3), f(a.rgb, b.rgb, 3);
  f(a.temperature_c, b.temperature_c, 1), f(a.intensity, b.intensity, 1), f(a.glancing_rad, b.glancing_rad, 1);
  f(a.stamps_us, b.stamps_us, 1), f(a.flags, b.flags, 1), f(a.thermal_frame_ids, b.thermal_frame_ids, 1);
  f(a.grid_index, b.grid_index, 1);
}

// The chunks of fuseChunked follow each other: out then ends with the points of the sweep's lines
// before first_line (the previous chunks' points), which the sweep's own points of those lines
// (its context) overwrite. Those few are kept aside and put back, so the passes write the
// sweep's points straight into out, and the points appended are not copied.
size_t Fuser::Impl::fuseAppend(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                               const std::vector<const ThermalImage*>& thermal, int first_line, int end_line,
                               int32_t grid_offset, FusedCloud& out) {
  last_append.valid = false;
  sweep.validate();
  out.validate();
  if (first_line < 0 || end_line < first_line || end_line > sweep.lines)
    throw InvalidInput("Fuser::fuseAppend: lines [" + std::to_string(first_line) + ", " + std::to_string(end_line) +
                       ") outside the sweep's " + std::to_string(sweep.lines));
  checkImages(rgb, thermal);
  const size_t B = size_t(sweep.beams);
  const size_t at = out.size();
  const size_t before = returns(sweep, 0, size_t(first_line) * B);
  const size_t kept = returns(sweep, size_t(first_line) * B, size_t(end_line) * B);
  // Over out's last `before` points (put back afterwards), or where out holds fewer: after them,
  // the points kept moved down.
  const bool in_place = before <= at;
  ob = in_place ? at - before : at;
  if (in_place)
    eachColumn(out, saved, [&](auto& o, auto& sv, size_t k) { sv.assign(o.begin() + long(k * ob), o.begin() + long(k * at)); });
  try {
    passes(sweep, poses, rgb, thermal, out, false);
  } catch (...) {
    ob = 0;
    out.resize(at);
    if (in_place) eachColumn(out, saved, [&](auto& o, auto& sv, size_t k) { std::copy(sv.begin(), sv.end(), o.begin() + long(k * (at - before))); });
    throw;
  }
  if (in_place) {
    eachColumn(out, saved, [&](auto& o, auto& sv, size_t k) { std::copy(sv.begin(), sv.end(), o.begin() + long(k * ob)); });
  } else {
    eachColumn(out, out, [&](auto& o, auto&, size_t k) {
      std::copy(o.begin() + long(k * (at + before)), o.begin() + long(k * (at + before + kept)), o.begin() + long(k * at));
    });
  }
  int32_t* gi = out.grid_index.data();
  for (size_t p = at; p < at + kept; ++p) gi[p] += grid_offset;
  out.resize(at + kept);
  ob = 0;
  last_append.valid = true;
  last_append.at = at;
  last_append.before = before;
  last_append.kept = kept;
  return kept;
}

// The image pass of fuse(sweep, poses, {}, thermal) over the last fuseAppend's geometry, into a
// cloud of the image columns only (part: every point of that sweep, flags as the geometry pass
// leaves them; the depth buffers from all of them, only the appended ones scored and sampled),
// then its temperatures for out's appended points that have none. The geometry pass is
// deterministic and a point's scoring depends only on the depth buffers, so this is what the
// second full fusion gave those points, without computing the points, normals and culling
// spheres again.
size_t Fuser::Impl::fuseThermalFallback(const PoseBuffer& poses, const std::vector<const ThermalImage*>& thermal,
                                        FusedCloud& out) {
  LastAppend& la = last_append;
  if (!la.valid)
    throw InvalidInput("Fuser::fuseThermalFallback: the last call was not a fuseAppend (no geometry to reuse)");
  if (out.size() != la.at + la.kept || out.flags.size() != out.size() || out.temperature_c.size() != out.size() ||
      out.thermal_frame_ids.size() != out.size())
    throw InvalidInput("Fuser::fuseThermalFallback: `out` has " + std::to_string(out.size()) +
                       " points, not the " + std::to_string(la.at + la.kept) + " the last fuseAppend left");
  const std::vector<const RgbImage*> no_rgb;
  checkImages(no_rgb, thermal);
  const double t0 = cpuSeconds();
  const size_t n = pts.x.size();
  FusedCloud& part = la.part;
  // The header the geometry pass gave the sweep (fuseAppend wrote it into out).
  part.sweep_id = out.sweep_id;
  part.start_us = out.start_us;
  part.end_us = out.end_us;
  part.T_world_robot_start = out.T_world_robot_start;
  part.T_world_robot_end = out.T_world_robot_end;
  // The columns the image pass writes for every point (rgb, temperature, glancing, frame ids)
  // only resized; the flags as the geometry pass leaves them: FlagMixedEdge where pid < 0.
  part.rgb.resize(3 * n);
  part.temperature_c.resize(n);
  part.glancing_rad.resize(n);
  part.thermal_frame_ids.resize(n);
  part.flags.resize(n);
  {
    const int32_t* __restrict pid = pts.pid.data();
    uint8_t* __restrict fl = part.flags.data();
    for (size_t q = 0; q < n; ++q) fl[q] = uint8_t(pid[q] < 0 ? FlagMixedEdge : 0);
  }
  const size_t beams = stats.beams, points = stats.points, mixed = stats.mixed, by_echo = stats.mixed_by_echo;
  stats = FusionStats{};
  stats.beams = beams, stats.points = points, stats.mixed = mixed, stats.mixed_by_echo = by_echo;
  stats.thermal_images = thermal.size();
  ob = 0;
  // Only the appended points are read below: the others are in the depth buffers, not scored.
  if (n > 0) images(poses, no_rgb, thermal, part, la.before, la.before + la.kept);
  // The appended points [at, at + kept) are the sweep's points [before, before + kept).
  constexpr uint8_t kThermal = FlagTemperature | FlagGlancing | FlagTooFar | FlagThermalEdge | FlagOccluded;
  const uint8_t* __restrict pf = part.flags.data() + la.before;
  const float* __restrict pt = part.temperature_c.data() + la.before;
  const int32_t* __restrict pi = part.thermal_frame_ids.data() + la.before;
  uint8_t* __restrict of = out.flags.data() + la.at;
  float* __restrict ot = out.temperature_c.data() + la.at;
  int32_t* __restrict oi = out.thermal_frame_ids.data() + la.at;
  size_t filled = 0;
  for (size_t i = 0; i < la.kept; ++i) {
    if ((of[i] & (FlagTemperature | FlagMixedEdge)) || !(pf[i] & FlagTemperature)) continue;
    ot[i] = pt[i];
    oi[i] = pi[i];
    of[i] = uint8_t((of[i] & ~kThermal) | (pf[i] & kThermal));
    ++filled;
  }
  stats.seconds_images = stats.seconds_total = cpuSeconds() - t0;
  return filled;
}

// ------------------------------------------------------------------------------------------

Fuser::Fuser(LaserRig rig, FusionConfig config, FuserKernels kernels) : impl_(std::make_unique<Impl>()) {
  rig.validate();
  config.validate();
  impl_->kernels = &selectKernels(kernels);
  impl_->rig = std::move(rig);
  impl_->cfg = config;
}
Fuser::~Fuser() = default;
Fuser::Fuser(Fuser&&) noexcept = default;
Fuser& Fuser::operator=(Fuser&&) noexcept = default;

const LaserRig& Fuser::rig() const { return impl_->rig; }
const FusionConfig& Fuser::config() const { return impl_->cfg; }
void Fuser::setConfig(const FusionConfig& c) {
  c.validate();
  impl_->cfg = c;
  impl_->last_append.valid = false;  // the last geometry was made with the former config
}
FuserKernels Fuser::kernels() const { return impl_->kernels->kind; }

const std::vector<float>& Fuser::normals() const {
  PointScratch& p = impl_->pts;
  if (!p.normals3_ready) {
    const size_t n = p.nx.size();
    p.normals3.resize(3 * n);
    for (size_t k = 0; k < n; ++k) {
      p.normals3[3 * k] = p.nx[k];
      p.normals3[3 * k + 1] = p.ny[k];
      p.normals3[3 * k + 2] = p.nz[k];
    }
    p.normals3_ready = true;
  }
  return p.normals3;
}
const FusionStats& Fuser::lastStats() const { return impl_->stats; }

FusedCloud Fuser::geometry(const SweepData& sweep, const PoseBuffer& poses) {
  const double t0 = cpuSeconds();
  impl_->last_append.valid = false;
  FusedCloud out;
  impl_->geometry(sweep, poses, out);
  std::fill(out.rgb.begin(), out.rgb.end(), uint8_t(0));
  std::fill(out.temperature_c.begin(), out.temperature_c.end(), kNaN);
  std::fill(out.glancing_rad.begin(), out.glancing_rad.end(), kNaN);
  std::fill(out.thermal_frame_ids.begin(), out.thermal_frame_ids.end(), -1);
  impl_->stats.seconds_geometry = impl_->stats.seconds_total = cpuSeconds() - t0;
  return out;
}

FusedCloud Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal) {
  FusedCloud out;
  impl_->fuse(sweep, poses, rgb, thermal, out);
  return out;
}

void Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                 const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
  impl_->fuse(sweep, poses, rgb, thermal, out);
}

size_t Fuser::fuseAppend(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                         const std::vector<const ThermalImage*>& thermal, int first_line, int end_line,
                         int32_t grid_offset, FusedCloud& out) {
  return impl_->fuseAppend(sweep, poses, rgb, thermal, first_line, end_line, grid_offset, out);
}

size_t Fuser::fuseThermalFallback(const PoseBuffer& poses, const std::vector<const ThermalImage*>& thermal,
                                  FusedCloud& out) {
  return impl_->fuseThermalFallback(poses, thermal, out);
}

FusedCloud Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<RgbImage>& rgb,
                       const std::vector<ThermalImage>& thermal) {
  std::vector<const RgbImage*> r;
  std::vector<const ThermalImage*> t;
  for (const auto& im : rgb) r.push_back(&im);
  for (const auto& im : thermal) t.push_back(&im);
  return fuse(sweep, poses, r, t);
}

}  // namespace rc::fusion
