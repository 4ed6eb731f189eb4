#include <rc/fusion/thermal_time_blend.hpp>

#include "thermal_sampling.hpp"

#include <algorithm>
#include <cmath>

namespace rc::fusion {

void TimeBlendConfig::validate() const {
  if (!(max_gap_s > 0) || !std::isfinite(max_gap_s)) throw InvalidInput("time blend: max_gap_s must be > 0");
  if (!(mixed_band >= 0 && mixed_band < 0.5)) throw InvalidInput("time blend: mixed_band must be in [0, 0.5)");
  if (!(edge_step_c > 0) || !std::isfinite(edge_step_c)) throw InvalidInput("time blend: edge_step_c must be > 0");
  if (!(ambiguity_sigma_px >= 0) || !std::isfinite(ambiguity_sigma_px))
    throw InvalidInput("time blend: ambiguity_sigma_px must be >= 0");
  if (!(ambiguity_pan_sigma_rad >= 0) || !std::isfinite(ambiguity_pan_sigma_rad))
    throw InvalidInput("time blend: ambiguity_pan_sigma_rad must be >= 0");
  if (!(std::fabs(pan_axis_camera.norm() - 1) < 1e-6)) throw InvalidInput("time blend: pan_axis_camera must be a unit vector");
}

namespace {

struct Frame {
  const ThermalImage* im;
  Isometry3d T_camera_world;
};

// Bilinear sample (pixel centres at integer coordinates, as the fuser), the 3 x 3 range and the
// bilinear surface's gradient at the sample (degC per px).
bool sample(const Frame& f, const Eigen::Vector3d& p_world, float& value, float& lo, float& hi, Eigen::Vector2d& grad,
            const Eigen::Vector3d* pan_axis = nullptr, Eigen::Vector2d* pan_motion = nullptr) {
  const auto& m = f.im->model;
  const Eigen::Vector3d pc = f.T_camera_world * p_world;
  const auto uv = m.project(pc);
  const int W = m.width, H = m.height;
  if (!uv || !(uv->x() >= 0 && uv->x() <= W - 1 && uv->y() >= 0 && uv->y() <= H - 1)) return false;
  const float u = float(uv->x()), v = float(uv->y());
  const float* T = f.im->temperature_c.data();
  const detail::Corners k = detail::corners(T, W, H, u, v);
  value = k.bilinear();
  if (!(value == value)) return false;
  grad = Eigen::Vector2d((1 - k.fv) * (k.t10 - k.t00) + k.fv * (k.t11 - k.t01),
                         (1 - k.fu) * (k.t01 - k.t00) + k.fu * (k.t11 - k.t10));
  detail::widenBy3x3(T, W, H, u, v, lo, hi);
  if (pan_axis && pan_motion) {
    // The sample's image motion when the camera turns by a small angle h about the pan axis (its
    // own frame: the point moves by the inverse turn).
    const double h = 1e-6;
    const auto uh = m.project(Eigen::AngleAxisd(-h, *pan_axis).toRotationMatrix() * pc);
    *pan_motion = uh ? Eigen::Vector2d((*uh - *uv) / h) : Eigen::Vector2d::Zero();
  }
  return true;
}

}  // namespace

TimeBlendStats blendThermalInTime(FusedCloud& c, const PoseBuffer& poses, const std::vector<const ThermalImage*>& thermal,
                                  const TimeBlendConfig& cfg) {
  cfg.validate();
  c.validate();
  TimeBlendStats st;
  std::vector<Frame> frames;
  for (const ThermalImage* im : thermal) {
    if (!im) throw InvalidInput("time blend: null thermal image");
    if (im->temperature_c.size() != size_t(im->model.width) * size_t(im->model.height))
      throw InvalidInput("time blend: thermal image " + std::to_string(im->frame_id) + " has the wrong pixel count");
    if (im->T_world_camera) {
      frames.push_back({im, (*im->T_world_camera * cfg.camera_correction).inverse()});
    } else if (auto T = poses.at(im->stamp_us)) {
      frames.push_back({im, (*T * im->T_robot_camera * cfg.camera_correction).inverse()});
    }
  }
  std::stable_sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) { return a.im->stamp_us < b.im->stamp_us; });
  const int64_t max_gap_us = int64_t(std::llround(cfg.max_gap_s * 1e6));
  const float band = float(cfg.mixed_band), step = float(cfg.edge_step_c);
  for (size_t i = 0; i < c.size(); ++i) {
    uint8_t& f = c.flags[i];
    if (!(f & (FlagTemperature | FlagThermalEdge)) || (f & FlagMixedEdge)) continue;
    const int64_t t = c.stamps_us[i];
    // The last frame at or before t, and the next one.
    const auto it = std::upper_bound(frames.begin(), frames.end(), t,
                                     [](int64_t x, const Frame& fr) { return x < fr.im->stamp_us; });
    if (it == frames.begin() || it == frames.end()) {
      ++st.no_pair;
      continue;
    }
    const Frame &A = *(it - 1), &B = *it;
    const int64_t ta = A.im->stamp_us, tb = B.im->stamp_us;
    if (tb - ta > max_gap_us || tb == ta) {
      ++st.no_pair;
      continue;
    }
    const Eigen::Vector3d p(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]);
    float va, vb, lo = INFINITY, hi = -INFINITY;
    Eigen::Vector2d ga, gb, ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
    const bool pan_term = cfg.ambiguity_pan_sigma_rad > 0;
    const Eigen::Vector3d* axis = pan_term ? &cfg.pan_axis_camera : nullptr;
    if (!sample(A, p, va, lo, hi, ga, axis, &ma) || !sample(B, p, vb, lo, hi, gb, axis, &mb)) {
      ++st.no_pair;
      continue;
    }
    const double w = double(t - ta) / double(tb - ta);
    const float v = float((1 - w) * va + w * vb);
    const Eigen::Vector2d g = (1 - w) * ga + w * gb;
    const double gp = pan_term ? g.dot((1 - w) * ma + w * mb) * cfg.ambiguity_pan_sigma_rad : 0.0;
    const double s2 = cfg.ambiguity_sigma_px * cfg.ambiguity_sigma_px * g.squaredNorm() + gp * gp;
    const bool ambiguous = (cfg.ambiguity_sigma_px > 0 || pan_term) && std::isfinite(c.hot_threshold_c) &&
                           std::fabs(double(v) - double(c.hot_threshold_c)) < std::sqrt(s2);
    const bool mixed = ambiguous || (cfg.mixed_test && detail::isMixedSample(v, lo, hi, step, band));
    if (ambiguous) ++st.ambiguous;
    const bool had_temperature = f & FlagTemperature;
    if (mixed) {
      f = uint8_t((f | FlagThermalEdge) & ~(FlagTemperature | FlagHot));
      c.temperature_c[i] = NAN;
      c.thermal_frame_ids[i] = -1;
      if (had_temperature) ++st.became_edge;
    } else {
      f = uint8_t((f | FlagTemperature) & ~(FlagThermalEdge | FlagGlancing | FlagTooFar));
      c.temperature_c[i] = v;
      c.thermal_frame_ids[i] = int32_t((w < 0.5 ? A : B).im->frame_id);
      if (v >= c.hot_threshold_c)
        f |= FlagHot;
      else
        f = uint8_t(f & ~FlagHot);
      if (!had_temperature) ++st.edge_cleared;
      ++st.blended;
    }
  }
  return st;
}

}  // namespace rc::fusion
