#include "fusion_baseline.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace rc::fusion::baseline {
namespace {

struct Bounds {
  double xmin, xmax, ymin, ymax;
};

// The normalised-coordinate box of the image (as Fuser: border undistorted, 2 % margin).
Bounds bounds(const CameraModel& m) {
  Bounds b{1e30, -1e30, 1e30, -1e30};
  for (int k = 0; k <= 32; ++k) {
    const double a = k / 32.0;
    const Eigen::Vector2d px[4] = {{-0.5 + a * m.width, -0.5},
                                   {-0.5 + a * m.width, m.height - 0.5},
                                   {-0.5, -0.5 + a * m.height},
                                   {m.width - 0.5, -0.5 + a * m.height}};
    for (const auto& p : px) {
      const Eigen::Vector2d xy = m.normalised(p);
      b.xmin = std::min(b.xmin, xy.x());
      b.xmax = std::max(b.xmax, xy.x());
      b.ymin = std::min(b.ymin, xy.y());
      b.ymax = std::max(b.ymax, xy.y());
    }
  }
  const double mx = 0.02 * (b.xmax - b.xmin), my = 0.02 * (b.ymax - b.ymin);
  return {b.xmin - mx, b.xmax + mx, b.ymin - my, b.ymax + my};
}

}  // namespace

void geometry(const SweepData& s, const LaserRig& rig, const FusionConfig& cfg, const PoseBuffer& poses,
              FusedCloud& out, Geometry& g) {
  s.validate();
  out = FusedCloud{};
  out.sweep_id = s.sweep_id;
  out.lines = s.lines;
  out.beams = s.beams;
  g.start_us = g.end_us = 0;
  g.pw.clear();
  g.normal.clear();
  g.stamps_us.clear();
  g.grid_index.clear();
  g.mixed.clear();
  if (s.lines == 0) return;
  g.start_us = s.startUs();
  g.end_us = s.endUs();
  out.start_us = s.startUs();
  out.end_us = s.endUs();
  out.T_world_robot_start = poses.require(out.start_us);
  out.T_world_robot_end = poses.require(out.end_us);
  const int L = s.lines, B = s.beams;
  std::vector<int> grid(size_t(L) * B, -1);
  auto has_return = [&](float r) { return r >= rig.range_min_m && r <= rig.range_max_m && r > 0; };
  // The cloud sized once (its columns grown point by point took a tenth of the time); the image
  // columns are images()'s.
  size_t returns = 0;
  for (float r : s.ranges_m) returns += has_return(r);
  out.xyz_world.resize(3 * returns);
  out.xyz_sensor.resize(3 * returns);
  out.intensity.resize(returns);
  out.stamps_us.resize(returns);
  out.flags.resize(returns);
  out.grid_index.resize(returns);
  std::vector<cv::Point3d>& pw = g.pw;
  std::vector<double> range;
  pw.reserve(returns);
  range.reserve(returns);
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const size_t k = size_t(l) * B + b;
      const float r = s.ranges_m[k];
      if (!has_return(r)) continue;
      const int64_t stamp = s.line_stamps_us[l] + int64_t(std::llround(b * s.beam_time_s * 1e6));
      const Isometry3d T = poses.require(stamp);  // per-point slerp
      const Eigen::Vector3d pr = rig.T_robot_head * rig.chain.point(r, s.angle_min_rad + b * s.angle_step_rad, s.joint_rad[k]);
      const Eigen::Vector3d w = T * pr;
      const size_t p = pw.size();
      for (int a = 0; a < 3; ++a) {
        out.xyz_sensor[3 * p + a] = float(pr[a]);
        out.xyz_world[3 * p + a] = float(w[a]);
      }
      out.stamps_us[p] = stamp;
      out.intensity[p] = s.intensities.empty() ? 0.0f : s.intensities[k];
      out.grid_index[p] = int32_t(k);
      grid[k] = int(p);
      pw.emplace_back(w.x(), w.y(), w.z());
      range.push_back(r);
    }
  const size_t n = out.size();
  // Mixed edges (AnyJump / Isolated as FusionConfig says).
  auto jump = [&](size_t p, int l, int b) -> int {
    if (l < 0 || l >= L || b < 0 || b >= B) return 0;
    const int q = grid[size_t(l) * B + b];
    if (q < 0) return cfg.mixed_no_return_is_jump ? 2 : 0;
    return std::fabs(range[p] - range[q]) > cfg.mixed_jump_m + cfg.mixed_jump_rel * std::min(range[p], range[q]) ? 2 : 1;
  };
  std::vector<Eigen::Vector3d>& normal = g.normal;
  normal.assign(n, Eigen::Vector3d::Constant(NAN));
  double spacing_sum = 0;
  size_t spacing_n = 0;
  for (size_t p = 0; p < n; ++p) {
    const int l = out.grid_index[p] / B, b = out.grid_index[p] % B;
    const int a = jump(p, l, b - 1), c = jump(p, l, b + 1), d = jump(p, l - 1, b), e = jump(p, l + 1, b);
    bool mixed = false;
    if (cfg.mixed_edge_rule == MixedEdgeRule::AnyJump) mixed = a == 2 || c == 2 || d == 2 || e == 2;
    if (cfg.mixed_edge_rule == MixedEdgeRule::Isolated) mixed = (a == 2 && c == 2) || (d == 2 && e == 2);
    if (mixed) out.flags[p] |= FlagMixedEdge;
    auto nb = [&](int ll, int bb) -> int {
      if (ll < 0 || ll >= L || bb < 0 || bb >= B) return -1;
      const int q = grid[size_t(ll) * B + bb];
      if (q < 0) return -1;
      if (std::fabs(range[p] - range[q]) > cfg.mixed_jump_m + cfg.mixed_jump_rel * std::min(range[p], range[q])) return -1;
      return cv::norm(pw[q] - pw[p]) <= cfg.normal_max_neighbour_m ? q : -1;
    };
    const int a0 = nb(l, b - 1), a1 = nb(l, b + 1), c0 = nb(l - 1, b), c1 = nb(l + 1, b);
    if ((a0 < 0 && a1 < 0) || (c0 < 0 && c1 < 0)) continue;
    // Each direction's tangent: the points K either side where both are usable and the angle
    // between the two halves is at most normal_crease_rad (a straight stretch of surface), else
    // the direct neighbours (a missing one replaced by the point itself).
    auto tangent = [&](int q0, int q1, int dl, int db, int K) -> cv::Point3d {
      if (K > 1) {
        const int f0 = nb(l - K * dl, b - K * db), f1 = nb(l + K * dl, b + K * db);
        if (f0 >= 0 && f1 >= 0) {
          const cv::Point3d h0 = pw[p] - pw[f0], h1 = pw[f1] - pw[p];
          const double c = h0.dot(h1) / (cv::norm(h0) * cv::norm(h1));
          if (c >= std::cos(cfg.normal_crease_rad)) return pw[f1] - pw[f0];
        }
      }
      return pw[q1 >= 0 ? q1 : p] - pw[q0 >= 0 ? q0 : p];
    };
    const cv::Point3d u = tangent(a0, a1, 0, 1, cfg.normal_half_beams);
    const cv::Point3d v = tangent(c0, c1, 1, 0, cfg.normal_half_lines);
    const cv::Point3d cr = u.cross(v);
    const double len = cv::norm(cr);
    if (!(len > 0)) continue;
    normal[p] = Eigen::Vector3d(cr.x, cr.y, cr.z) / len;
    if ((p & 63) == 0 && c1 >= 0) {
      spacing_sum += cv::norm(pw[c1] - pw[p]) / std::max(range[p], 0.05);
      ++spacing_n;
    }
  }
  g.spacing = std::max(std::fabs(s.angle_step_rad), spacing_n ? spacing_sum / spacing_n : std::fabs(s.angle_step_rad));
  // What the image pass reads besides the points (images() onto a cloud other than this one).
  g.stamps_us = out.stamps_us;
  g.grid_index = out.grid_index;
  g.mixed.resize(n);
  for (size_t p = 0; p < n; ++p) g.mixed[p] = out.flags[p] & FlagMixedEdge;
}

void images(const Geometry& g, const FusionConfig& cfg, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
            const std::vector<const ThermalImage*>& thermal, Projection projection, FusedCloud& out,
            bool onto_geometry_cloud, int32_t score_lo, int32_t score_hi) {
  const size_t n = g.pw.size();
  const std::vector<cv::Point3d>& pw = g.pw;
  const std::vector<Eigen::Vector3d>& normal = g.normal;
  const double spacing = g.spacing;
  // The image columns, written for every point (geometry() left them empty).
  out.start_us = g.start_us;
  out.end_us = g.end_us;
  if (!onto_geometry_cloud) {
    out.stamps_us = g.stamps_us;
    out.grid_index = g.grid_index;
  }
  out.flags.assign(g.mixed.begin(), g.mixed.end());
  out.rgb.assign(3 * n, 0);
  out.temperature_c.assign(n, NAN);
  out.glancing_rad.assign(n, NAN);
  out.thermal_frame_ids.assign(n, -1);
  if (n == 0) return;
  std::vector<double> best_g_th(n, NAN), best_dt_th(n, 0), best_g_rgb(n, NAN), best_dt_rgb(n, 0), min_g(n, NAN);
  std::vector<uint8_t> st(n, 0);  // 1 th in view, 2 th visible, 4 glancing, 8 far, 16 edge, 32 rgb in view, 64 rgb visible
  const int64_t margin = int64_t(cfg.image_time_margin_s * 1e6);
  // Per image (memory kept from image to image): the points in view, their depths and pixels.
  std::vector<size_t> idx;
  std::vector<double> depth, zb;
  std::vector<cv::Point3d> sel;
  std::vector<cv::Point2d> px, px_all;
  std::vector<char> inimage;

  std::vector<std::pair<CameraModel, Bounds>> bounds_of;
  auto process = [&](bool thermal_img, int64_t stamp, int64_t frame_id, const CameraModel& m, const Isometry3d& T_rc,
                     const std::optional<Isometry3d>& T_wc_opt, const void* pixels) {
    if (stamp < out.start_us - margin || stamp > out.end_us + margin) return;
    Isometry3d T_wc;
    if (T_wc_opt) {
      T_wc = *T_wc_opt;
    } else {
      const auto Tr = poses.at(stamp);
      if (!Tr) return;
      T_wc = *Tr * T_rc;
    }
    const Isometry3d T_cw = T_wc.inverse();
    cv::Mat R(3, 3, CV_64F), rvec, tvec(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R.at<double>(r, c) = T_cw.linear()(r, c);
      tvec.at<double>(r) = T_cw.translation()(r);
    }
    cv::Rodrigues(R, rvec);
    const cv::Mat K = (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
    const cv::Mat D = (cv::Mat_<double>(1, 5) << m.k1, m.k2, m.p1, m.p2, m.k3);
    // The frustum box once per camera model (per call: the chunk's cameras).
    const Bounds* bbp = nullptr;
    for (const auto& c : bounds_of)
      if (c.first == m) bbp = &c.second;
    if (!bbp) {
      bounds_of.emplace_back(m, bounds(m));
      bbp = &bounds_of.back().second;
    }
    const Bounds bb = *bbp;
    // The points in view (depth and the frustum box), then their pixels (Culled: only theirs
    // through cv::projectPoints); the later loops go over these points only.
    idx.clear();
    depth.clear();
    if (projection == Projection::All) cv::projectPoints(pw, rvec, tvec, K, D, px_all);
    sel.clear();
    for (size_t p = 0; p < n; ++p) {
      const Eigen::Vector3d pc = T_cw * Eigen::Vector3d(pw[p].x, pw[p].y, pw[p].z);
      if (!(pc.z() > 0.05)) continue;
      const double xn = pc.x() / pc.z(), yn = pc.y() / pc.z();
      if (xn < bb.xmin || xn > bb.xmax || yn < bb.ymin || yn > bb.ymax) continue;
      idx.push_back(p);
      depth.push_back(pc.z());
      if (projection != Projection::All) sel.push_back(pw[p]);
    }
    if (idx.empty()) return;
    if (projection == Projection::All) {
      px.resize(idx.size());
      for (size_t k = 0; k < idx.size(); ++k) px[k] = px_all[idx[k]];
    } else {
      cv::projectPoints(sel, rvec, tvec, K, D, px);
    }
    const int cell = cfg.zbuffer_cell_px > 0
                         ? cfg.zbuffer_cell_px
                         : std::clamp(int(std::ceil(2.0 * spacing * std::max(m.fx, m.fy))), 2, std::max(2, std::min(m.width, m.height) / 4));
    const int gw = (m.width + cell - 1) / cell + 1, gh = (m.height + cell - 1) / cell + 1;
    zb.assign(size_t(gw) * gh, 1e30);
    inimage.assign(idx.size(), 0);
    for (size_t k = 0; k < idx.size(); ++k) {
      if (!(px[k].x >= -0.5 && px[k].x < m.width - 0.5 && px[k].y >= -0.5 && px[k].y < m.height - 0.5)) continue;
      inimage[k] = 1;
      double& z = zb[size_t(int((px[k].y + 0.5) / cell)) * gw + int((px[k].x + 0.5) / cell)];
      z = std::min(z, depth[k]);
    }
    const double cell_rad = double(cell) / std::max(m.fx, m.fy);
    const double max_g = thermal_img ? cfg.max_glancing_rad : cfg.rgb_max_glancing_rad;
    const double max_d = thermal_img ? cfg.thermal_max_distance_m : cfg.rgb_max_distance_m;
    for (size_t k = 0; k < idx.size(); ++k) {
      const size_t p = idx[k];
      if (!inimage[k] || (out.flags[p] & FlagMixedEdge)) continue;
      if (g.grid_index[p] < score_lo || g.grid_index[p] >= score_hi) continue;  // in the depth buffer only
      st[p] |= thermal_img ? 1 : 32;
      const Eigen::Vector3d ray = Eigen::Vector3d(pw[p].x, pw[p].y, pw[p].z) - T_wc.translation();
      const double dist = ray.norm();
      // No normal: frontal (the glancing rule cannot be checked, the slope term is 0), as Fuser.
      double g = 0, tang = 0;
      if (!std::isnan(normal[p].x())) {
        const double cg = std::min(1.0, std::fabs(ray.dot(normal[p])) / dist);
        g = std::acos(cg);
        tang = std::min(4.0, std::tan(g));
      }
      const double z = depth[k];
      const double zn = zb[size_t(int((px[k].y + 0.5) / cell)) * gw + int((px[k].x + 0.5) / cell)];
      if (z > zn + cfg.occlusion_abs_m + cfg.occlusion_rel * z + z * cell_rad * tang) continue;
      st[p] |= thermal_img ? 2 : 64;
      if (thermal_img) {
        if (std::isnan(min_g[p]) || g < min_g[p]) min_g[p] = g;
        bool rej = false;
        if (g > max_g) st[p] |= 4, rej = true;
        if (dist > max_d) st[p] |= 8, rej = true;
        if (rej) continue;
      } else {
        if (g > max_g) continue;
        if (dist > max_d) continue;
      }
      const double u = px[k].x, v = px[k].y;
      const double uf = std::floor(u), vf = std::floor(v), fu = u - uf, fv = v - vf;
      const int u0 = std::max(0, int(uf)), v0 = std::max(0, int(vf));
      const int u1 = std::min(m.width - 1, int(uf) + 1), v1 = std::min(m.height - 1, int(vf) + 1);
      const double dt = double(std::llabs(stamp - out.stamps_us[p]));
      double& bg = thermal_img ? best_g_th[p] : best_g_rgb[p];
      double& bd = thermal_img ? best_dt_th[p] : best_dt_rgb[p];
      if (!(std::isnan(bg) || g < bg - cfg.frontal_tie_rad || (g <= bg + cfg.frontal_tie_rad && dt < bd))) continue;
      const double w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
      if (thermal_img) {
        const float* T = static_cast<const float*>(pixels);
        const double t00 = T[v0 * m.width + u0], t10 = T[v0 * m.width + u1], t01 = T[v1 * m.width + u0], t11 = T[v1 * m.width + u1];
        if (std::isnan(t00) || std::isnan(t10) || std::isnan(t01) || std::isnan(t11)) continue;
        const double lo = std::min({t00, t10, t01, t11}), hi = std::max({t00, t10, t01, t11});
        double t = w00 * t00 + w10 * t10 + w01 * t01 + w11 * t11;
        if (hi - lo > cfg.thermal_edge_step_c && cfg.thermal_edge_mode != ThermalEdgeMode::Blend) {
          if (cfg.thermal_edge_mode == ThermalEdgeMode::Reject) {
            st[p] |= 16;
            continue;
          }
          t = fu < 0.5 ? (fv < 0.5 ? t00 : t01) : (fv < 0.5 ? t10 : t11);
        }
        out.temperature_c[p] = float(t);
        out.thermal_frame_ids[p] = int32_t(frame_id);
        out.glancing_rad[p] = float(g);
        out.flags[p] |= FlagTemperature;
      } else {
        const uint8_t* I = static_cast<const uint8_t*>(pixels);
        for (int ch = 0; ch < 3; ++ch) {
          const double val = w00 * I[3 * (v0 * m.width + u0) + ch] + w10 * I[3 * (v0 * m.width + u1) + ch] +
                             w01 * I[3 * (v1 * m.width + u0) + ch] + w11 * I[3 * (v1 * m.width + u1) + ch];
          out.rgb[3 * p + 2 - ch] = uint8_t(std::clamp(val + 0.5, 0.0, 255.0));
        }
        out.flags[p] |= FlagRgb;
      }
      bg = g;
      bd = dt;
    }
  };
  for (const ThermalImage* im : thermal)
    process(true, im->stamp_us, im->frame_id, im->model, im->T_robot_camera, im->T_world_camera, im->temperature_c.data());
  for (const RgbImage* im : rgb) process(false, im->stamp_us, -1, im->model, im->T_robot_camera, im->T_world_camera, im->bgr.data());
  for (size_t p = 0; p < n; ++p) {
    uint8_t& f = out.flags[p];
    if (!(f & FlagTemperature)) {
      if ((st[p] & 1) && !(st[p] & 2)) f |= FlagOccluded;
      if (st[p] & 2) {
        if (st[p] & 4) f |= FlagGlancing;
        if (st[p] & 8) f |= FlagTooFar;
        if (st[p] & 16) f |= FlagThermalEdge;
      }
      out.glancing_rad[p] = float(min_g[p]);
    }
    if (!(f & FlagRgb) && (st[p] & 32) && !(st[p] & 64)) f |= FlagOccluded;
  }
}

FusedCloud fuse(const SweepData& s, const LaserRig& rig, const FusionConfig& cfg, const PoseBuffer& poses,
                const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                Projection projection) {
  FusedCloud out;
  Geometry g;
  geometry(s, rig, cfg, poses, out, g);
  images(g, cfg, poses, rgb, thermal, projection, out, true);
  return out;
}

Agreement agreement(const FusedCloud& f, const FusedCloud& b, const Tolerance& tol) {
  Agreement a;
  a.points = f.size();
  a.points_equal = f.size() == b.size() && f.grid_index == b.grid_index && f.stamps_us == b.stamps_us;
  const size_t n = std::min(f.size(), b.size());
  size_t same_flags = 0, same_t = 0, same_rgb = 0, same_frame = 0, close_t = 0, close_rgb = 0;
  for (size_t p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k) {
      const double dw = std::fabs(double(f.xyz_world[3 * p + k]) - b.xyz_world[3 * p + k]);
      const double ds = std::fabs(double(f.xyz_sensor[3 * p + k]) - b.xyz_sensor[3 * p + k]);
      a.max_position_diff_m = std::max(a.max_position_diff_m, std::max(dw, ds));
    }
    const int ff = f.flags[p] & ~FlagHot, bf = b.flags[p] & ~FlagHot;
    same_flags += ff == bf;
    const bool ft = ff & FlagTemperature, bt = bf & FlagTemperature;
    const bool fr = ff & FlagRgb, br = bf & FlagRgb;
    same_t += ft == bt;
    same_rgb += fr == br;
    if (ft && bt) {
      ++a.both_temperature;
      same_frame += f.thermal_frame_ids[p] == b.thermal_frame_ids[p];
      close_t += std::fabs(f.temperature_c[p] - b.temperature_c[p]) < tol.temperature_c;
    }
    if (fr && br) {
      ++a.both_rgb;
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(f.rgb[3 * p + c]) - int(b.rgb[3 * p + c])));
      close_rgb += d <= tol.rgb;
    }
  }
  auto frac = [](size_t k, size_t m) { return m ? double(k) / double(m) : 1.0; };
  a.flags_identical = frac(same_flags, n);
  a.temperature_flag = frac(same_t, n);
  a.rgb_flag = frac(same_rgb, n);
  a.thermal_frame = frac(same_frame, a.both_temperature);
  a.temperature_within = frac(close_t, a.both_temperature);
  a.rgb_within = frac(close_rgb, a.both_rgb);
  return a;
}

bool within(const Agreement& a, const Tolerance& tol, std::string* why) {
  auto fail = [&](const char* what, double value, double limit) {
    if (why) *why = std::string(what) + " = " + std::to_string(value) + " (limit " + std::to_string(limit) + ")";
    return false;
  };
  if (!a.points_equal) return fail("points_equal", 0, 1);
  if (!(a.max_position_diff_m <= tol.position_m))
    return fail("max_position_diff_m", a.max_position_diff_m, tol.position_m);
  if (!(a.flags_identical >= tol.flags)) return fail("flags_identical", a.flags_identical, tol.flags);
  if (!(a.temperature_flag >= tol.flags)) return fail("temperature_flag", a.temperature_flag, tol.flags);
  if (!(a.rgb_flag >= tol.flags)) return fail("rgb_flag", a.rgb_flag, tol.flags);
  if (!(a.thermal_frame >= tol.thermal_frame)) return fail("thermal_frame", a.thermal_frame, tol.thermal_frame);
  if (!(a.temperature_within >= tol.temperature_within))
    return fail("temperature_within", a.temperature_within, tol.temperature_within);
  if (!(a.rgb_within >= tol.rgb_within)) return fail("rgb_within", a.rgb_within, tol.rgb_within);
  return true;
}

}  // namespace rc::fusion::baseline
