// The fuser's public API (rc/fusion/fusion.hpp) and fuse(): the input checks, the geometry pass
// (fuser_geometry.cpp), the image pass (fuser_images.cpp) and the binarised map. The per-point
// loops are the kernels of fuser_kernels*.cpp, chosen once per Fuser (FuserKernels).
#include "fuser_impl.hpp"

#include <algorithm>
#include <ctime>

namespace rc::fusion {

using namespace detail;

namespace {

double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace

void Fuser::Impl::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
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
  const double t0 = cpuSeconds();
  geometry(sweep, poses, out);
  const double t1 = cpuSeconds();
  stats.seconds_geometry = t1 - t0;
  stats.rgb_images = rgb.size();
  stats.thermal_images = thermal.size();
  const size_t n = out.size();
  if (n > 0) {
    images(poses, rgb, thermal, out);  // writes every point's temperature, colour and glancing angle
    if (!std::isnan(cfg.hot_threshold_c) || stats.with_temperature >= 10) binarise(out, cfg.hot_threshold_c);
  }
  const double t2 = cpuSeconds();
  stats.seconds_images = t2 - t1;
  stats.seconds_total = t2 - t0;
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

FusedCloud Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<RgbImage>& rgb,
                       const std::vector<ThermalImage>& thermal) {
  std::vector<const RgbImage*> r;
  std::vector<const ThermalImage*> t;
  for (const auto& im : rgb) r.push_back(&im);
  for (const auto& im : thermal) t.push_back(&im);
  return fuse(sweep, poses, r, t);
}

}  // namespace rc::fusion
