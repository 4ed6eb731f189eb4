#include <rc/fusion/thermal_alignment.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace rc::fusion {

void ThermalAlignmentConfig::validate() const {
  auto pos = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InvalidInput(std::string("thermal alignment: ") + name + " must be > 0");
  };
  auto nonneg = [](double v, const char* name) {
    if (!(v >= 0) || !std::isfinite(v)) throw InvalidInput(std::string("thermal alignment: ") + name + " must be >= 0");
  };
  pos(depth_jump_m, "depth_jump_m");
  nonneg(depth_jump_rel, "depth_jump_rel");
  pos(same_surface_m, "same_surface_m");
  nonneg(same_surface_rel, "same_surface_rel");
  pos(max_frame_gap_s, "max_frame_gap_s");
  pos(search_px, "search_px");
  pos(plateau_px, "plateau_px");
  if (!(plateau_px < search_px)) throw InvalidInput("thermal alignment: plateau_px must be < search_px");
  pos(min_step_c, "min_step_c");
  if (!(max_plateau_spread > 0 && max_plateau_spread < 0.5))
    throw InvalidInput("thermal alignment: max_plateau_spread must be in (0, 0.5)");
  if (!(min_normal_cos >= 0 && min_normal_cos < 1)) throw InvalidInput("thermal alignment: min_normal_cos must be in [0, 1)");
  if (min_profiles < 6) throw InvalidInput("thermal alignment: min_profiles must be >= 6");
  pos(max_sigma_px, "max_sigma_px");
  pos(max_shift_px, "max_shift_px");
  if (iterations < 1 || iterations > 20) throw InvalidInput("thermal alignment: iterations must be in [1, 20]");
  if (!(min_fraction > 0 && min_fraction < 1)) throw InvalidInput("thermal alignment: min_fraction must be in (0, 1)");
  if (!(max_fraction > min_fraction && max_fraction <= 1))
    throw InvalidInput("thermal alignment: max_fraction must be in (min_fraction, 1]");
  pos(intensity_sigma_px, "intensity_sigma_px");
  if (!(max_incidence_rad > 0 && max_incidence_rad <= M_PI / 2))
    throw InvalidInput("thermal alignment: max_incidence_rad must be in (0, pi/2]");
}

double discChordOffset(double f) {
  if (!(f >= 0 && f <= 1)) throw InvalidInput("discChordOffset: the fraction must be in [0, 1]");
  // The fraction of a unit disc on the near side of a chord at signed distance x from its centre
  // (x > 0: the centre is inside): 1 - (acos x - x sqrt(1 - x^2)) / pi, increasing in x.
  double lo = -1, hi = 1;
  for (int i = 0; i < 60; ++i) {
    const double x = 0.5 * (lo + hi);
    const double fx = 1 - (std::acos(x) - x * std::sqrt(std::max(0.0, 1 - x * x))) / M_PI;
    (fx < f ? lo : hi) = x;
  }
  return 0.5 * (lo + hi);
}

BeamFrames beamFrames(const SweepData& sweep, const PoseBuffer& poses, const LaserRig& rig) {
  const size_t n = size_t(sweep.lines) * size_t(std::max(0, sweep.beams));
  if (sweep.lines < 0 || sweep.beams <= 0 || sweep.joint_rad.size() != n || sweep.line_stamps_us.size() != size_t(sweep.lines))
    throw InvalidInput("beamFrames: the sweep's grid does not match its joints or stamps");
  BeamFrames f;
  f.origin_world.assign(3 * n, NAN);
  f.normal_world.assign(3 * n, NAN);
  for (int l = 0; l < sweep.lines; ++l)
    for (int b = 0; b < sweep.beams; ++b) {
      const size_t g = size_t(l) * size_t(sweep.beams) + size_t(b);
      const int64_t t = sweep.line_stamps_us[size_t(l)] + int64_t(std::llround(b * sweep.beam_time_s * 1e6));
      const auto T = poses.at(t);
      if (!T) continue;
      const Isometry3d W = *T * rig.T_robot_head * rig.chain.T_head_laser(sweep.joint_rad[g]);
      const Eigen::Vector3d o = W.translation(), z = W.linear().col(2);
      for (int k = 0; k < 3; ++k) f.origin_world[3 * g + size_t(k)] = float(o[k]), f.normal_world[3 * g + size_t(k)] = float(z[k]);
    }
  return f;
}

Isometry3d ThermalAlignment::correction() const {
  Isometry3d C = Isometry3d::Identity();
  if (applied && rotation_rad.norm() > 0)
    C.linear() = Eigen::AngleAxisd(rotation_rad.norm(), rotation_rad.normalized()).toRotationMatrix();
  return C;
}

namespace {

struct Frame {
  const ThermalImage* im;
  Isometry3d T_camera_world;
};

struct Edge {
  Eigen::Vector3d p_edge, p_inner;  // world
  int64_t stamp_us;
  int axis;  // 0: the occluded neighbour is on the same line (beam +-1); 1: on the next/previous line
  int frame = -1;
  int frame_b = -1;     // blend_frames: the frame after the beam (frame: the one before) ...
  double weight_b = 0;  // ... and its time weight
  int grid = -1;  // the edge point's grid index
  double incidence = NAN;  // the inner neighbour's glancing_rad
  double frac = NAN;  // outline_from_intensity: the fraction of the spot on the surface (p_edge = the beam's point)
  // fit_beam_offset: the edge beam's transverse axes (world; t = z x beam, z the scan plane's
  // normal) and its range from the laser (m); NaN without the beams' frames.
  Eigen::Vector3d ax_t{NAN, NAN, NAN}, ax_z{NAN, NAN, NAN};
  double range = NAN;
};

// Bilinear sample, pixel centres at integer coordinates; NaN outside [0, W-1] x [0, H-1] or on NaN pixels.
float bilinear(const ThermalImage& im, double u, double v) {
  const int W = im.model.width, H = im.model.height;
  if (!(u >= 0 && u <= W - 1 && v >= 0 && v <= H - 1)) return NAN;
  const int u0 = std::min(int(u), W - 2 < 0 ? 0 : W - 2), v0 = std::min(int(v), H - 2 < 0 ? 0 : H - 2);
  const int u1 = std::min(u0 + 1, W - 1), v1 = std::min(v0 + 1, H - 1);
  const float fu = float(u - u0), fv = float(v - v0);
  const float* T = im.temperature_c.data();
  return (1 - fu) * (1 - fv) * T[v0 * W + u0] + fu * (1 - fv) * T[v0 * W + u1] + (1 - fu) * fv * T[v1 * W + u0] +
         fu * fv * T[v1 * W + u1];
}

struct Measurement {
  double offset;        // along n, px
  double sigma;         // its a-priori 1 sigma (px): the laser grid's step across the edge, quantised
  Eigen::RowVector3d a;  // n . J
  Eigen::Matrix<double, 2, 3> J;
  Eigen::Vector2d uv;
  Eigen::Vector3d d;  // the dilation's columns: n_u^2, n_v^2, 2 n_u n_v
  Eigen::VectorXd cols;  // the columns of the outline's own parameters: -d, or (x(f), 1) from the intensity,
                         // then with fit_beam_offset n . g_t, n . g_z (px per rad)
  Eigen::Vector2d n;
  int axis;
  int grid;
  double incidence;
  int frame_id = -1;
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(m), v.end());
  return v[m];
}

// One profile across the image edge at the edge point's projection (camera pose T_cw).
bool measure(const Edge& e, const Frame& f, const Isometry3d& T_cw, const ThermalAlignmentConfig& cfg, Measurement& m) {
  const auto& model = f.im->model;
  const Eigen::Vector3d pc = T_cw * e.p_edge, pk = T_cw * e.p_inner;
  const auto u0 = model.project(pc), uk = model.project(pk);
  if (!u0 || !uk) return false;
  const double R = cfg.search_px;
  if (!(u0->x() >= R + 2 && u0->x() <= model.width - 3 - R && u0->y() >= R + 2 && u0->y() <= model.height - 3 - R))
    return false;
  Eigen::Vector2d g = *u0 - *uk;
  if (!(g.norm() > 1e-6)) return false;
  g.normalize();
  const ThermalImage& im = *f.im;
  // The image gradient around the projection (central differences at three places along g).
  Eigen::Vector2d G = Eigen::Vector2d::Zero();
  for (int t = -1; t <= 1; ++t) {
    const Eigen::Vector2d q = *u0 + double(t) * g;
    const float gx = bilinear(im, q.x() + 1, q.y()) - bilinear(im, q.x() - 1, q.y());
    const float gy = bilinear(im, q.x(), q.y() + 1) - bilinear(im, q.x(), q.y() - 1);
    if (!(gx == gx) || !(gy == gy)) return false;
    G += Eigen::Vector2d(gx, gy);
  }
  if (!(G.norm() > 1e-6)) return false;
  Eigen::Vector2d n = G.normalized();
  if (n.dot(g) < 0) n = -n;
  if (n.dot(g) < cfg.min_normal_cos) return false;
  // The profile along n.
  const double dt = 0.25;
  const int N = int(std::lround(2 * R / dt)) + 1;
  std::vector<double> s(static_cast<size_t>(N)), lo, hi;
  for (int j = 0; j < N; ++j) {
    const double t = -R + j * dt;
    const float x = bilinear(im, u0->x() + t * n.x(), u0->y() + t * n.y());
    if (!(x == x)) return false;
    s[size_t(j)] = x;
    if (t <= -R + cfg.plateau_px + 1e-9) lo.push_back(x);
    if (t >= R - cfg.plateau_px - 1e-9) hi.push_back(x);
  }
  const double in = median(lo), out = median(hi), step = out - in;
  if (!(std::fabs(step) >= cfg.min_step_c)) return false;
  const auto spread = [](const std::vector<double>& v) {
    return *std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end());
  };
  if (spread(lo) > cfg.max_plateau_spread * std::fabs(step) || spread(hi) > cfg.max_plateau_spread * std::fabs(step))
    return false;
  const double mid = 0.5 * (in + out), sg = step > 0 ? 1.0 : -1.0;
  int crossings = 0;
  double tc = NAN;
  for (int j = 0; j + 1 < N; ++j) {
    const double a = (s[size_t(j)] - mid) * sg, b = (s[size_t(j + 1)] - mid) * sg;
    if ((a < 0) != (b < 0)) {
      ++crossings;
      tc = -R + j * dt + dt * (-a) / (b - a);
    }
  }
  if (crossings != 1) return false;
  // The projection's derivative with respect to a small rotation of the camera (its own frame).
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    w[k] = h;
    const Eigen::Matrix3d Rk = Eigen::AngleAxisd(h, w / h).toRotationMatrix();
    const auto uk2 = model.project(Rk.transpose() * pc);
    if (!uk2) return false;
    m.J.col(k) = (*uk2 - *u0) / h;
  }
  m.offset = tc;
  m.a = n.transpose() * m.J;
  if (!cfg.fit_roll) m.a[2] = 0;
  m.uv = *u0;
  m.d = Eigen::Vector3d(n.x() * n.x(), n.y() * n.y(), 2 * n.x() * n.y());
  if (std::isfinite(e.frac)) {
    // The outline at rho x(f) from the beam's centre (u0) along n; rho and the constant fitted.
    m.sigma = cfg.intensity_sigma_px;
    if (cfg.fit_edge_bias)
      m.cols = Eigen::Vector2d(discChordOffset(e.frac), 1.0);
    else
      m.cols = Eigen::VectorXd::Constant(1, discChordOffset(e.frac));
  } else {
    // The last hit lies anywhere within one grid step of the outline: uniform over the step's
    // component across the edge (std step / sqrt(12)), plus the image's own 0.1 px.
    // p_edge is half a step beyond the last hit and uk its inner neighbour one step inside it, so
    // u0 - uk is 1.5 grid steps.
    const double step_px = std::fabs(n.dot(*u0 - *uk)) / 1.5;
    m.sigma = std::sqrt(step_px * step_px / 12 + 0.01);
    if (std::isfinite(e.range)) {
      // The image displacement of the outline point when its beam turns by a small angle across
      // t and across z (the spot displaced from the axis): n . g (px per rad).
      Eigen::Vector2d ng;
      const double hb = 1e-5;
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector3d ax = T_cw.linear() * (k == 0 ? e.ax_t : e.ax_z);
        const auto ub = model.project(pc + e.range * hb * ax);
        if (!ub) return false;
        ng[k] = n.dot(*ub - *u0) / hb;
      }
      m.cols.resize(5);
      m.cols << -m.d, ng;
    } else {
      m.cols = -m.d;
    }
  }
  m.n = n;
  m.incidence = e.incidence;
  m.axis = e.axis;
  m.grid = e.grid;
  m.frame_id = f.im->frame_id;
  return true;
}

}  // namespace

ThermalAlignment alignThermalToDepthEdges(const FusedCloud& c, const SweepData& sweep, const PoseBuffer& poses,
                                          const std::vector<const ThermalImage*>& thermal,
                                          const ThermalAlignmentConfig& cfg, const BeamFrames* beams) {
  cfg.validate();
  c.validate();
  ThermalAlignment out;
  if (!cfg.enabled) return out;
  const int L = sweep.lines, B = sweep.beams;
  if (L <= 0 || B <= 0 || sweep.ranges_m.size() != size_t(L) * size_t(B))
    throw InvalidInput("thermal alignment: the sweep's grid does not match its ranges");

  // 1. The laser's occlusion edges.
  std::vector<int> point_of(size_t(L) * size_t(B), -1);
  for (size_t i = 0; i < c.size(); ++i) {
    const int g = c.grid_index[i];
    if (g < 0) continue;  // not from the grid
    if (size_t(g) >= point_of.size())
      throw InvalidInput("thermal alignment: the cloud's grid_index does not fit the sweep");
    point_of[size_t(g)] = int(i);
  }
  std::vector<Frame> frames;
  for (const ThermalImage* im : thermal) {
    if (!im) throw InvalidInput("thermal alignment: null thermal image");
    if (im->temperature_c.size() != size_t(im->model.width) * size_t(im->model.height))
      throw InvalidInput("thermal alignment: thermal image " + std::to_string(im->frame_id) + " has the wrong pixel count");
    if (im->T_world_camera) {
      frames.push_back({im, im->T_world_camera->inverse()});
    } else if (auto T = poses.at(im->stamp_us)) {
      frames.push_back({im, (*T * im->T_robot_camera).inverse()});
    }
  }
  if (frames.empty()) {
    out.status = "no_frames";
    return out;
  }
  std::stable_sort(frames.begin(), frames.end(), [](const Frame& a, const Frame& b) { return a.im->stamp_us < b.im->stamp_us; });
  const auto& r = sweep.ranges_m;
  auto valid = [&](int g) { return r[size_t(g)] > 0 && std::isfinite(r[size_t(g)]); };
  auto pointAt = [&](int i) { return Eigen::Vector3d(c.xyz_world[3 * i], c.xyz_world[3 * i + 1], c.xyz_world[3 * i + 2]); };
  const int64_t max_gap_us = int64_t(std::llround(cfg.max_frame_gap_s * 1e6));
  // The intensities are used if the laser gives them (most points with a positive one).
  bool by_intensity = false;
  if (cfg.outline_from_intensity && c.intensity.size() == c.size() && c.size() > 0) {
    size_t positive = 0;
    for (float v : c.intensity) positive += v > 0 ? 1 : 0;
    by_intensity = positive * 2 > c.size();
  }
  out.outline = by_intensity ? "intensity" : "grid";
  const bool beam_fit = cfg.fit_beam_offset && beams && !by_intensity;
  if (beam_fit && (beams->origin_world.size() != 3 * size_t(L) * size_t(B) || beams->normal_world.size() != 3 * size_t(L) * size_t(B)))
    throw InvalidInput("thermal alignment: the beams' frames do not match the sweep's grid");
  std::vector<Edge> edges;
  const int dl[4] = {0, 0, 1, -1}, db[4] = {1, -1, 0, 0};
  for (int l = 0; l < L; ++l)
    for (int b = 0; b < B; ++b) {
      const int g = l * B + b, i = point_of[size_t(g)];
      if (i < 0 || !valid(g)) continue;
      const double ri = r[size_t(g)];
      for (int d = 0; d < 4; ++d) {
        const int lo = l + dl[d], bo = b + db[d], lk = l - dl[d], bk = b - db[d];
        if (lo < 0 || lo >= L || bo < 0 || bo >= B || lk < 0 || lk >= L || bk < 0 || bk >= B) continue;
        const int go = lo * B + bo, gk = lk * B + bk;
        const bool occluded = !valid(go) || r[size_t(go)] > ri + cfg.depth_jump_m + cfg.depth_jump_rel * ri;
        if (!occluded) continue;
        const int k = point_of[size_t(gk)];
        if (k < 0 || !valid(gk) || std::fabs(r[size_t(gk)] - ri) > cfg.same_surface_m + cfg.same_surface_rel * ri)
          continue;
        Edge e;
        if (c.glancing_rad.size() == c.size()) e.incidence = c.glancing_rad[size_t(k)];
        if (e.incidence > cfg.max_incidence_rad) continue;  // NaN (unknown) kept
        const Eigen::Vector3d pi = pointAt(i), pk = pointAt(k);
        if (by_intensity) {
          // The spot's full intensity on this surface: the larger of the two inner neighbours'
          // (the nearer one's spot may still touch the outline).
          double full = c.intensity[size_t(k)];
          const int lk2 = lk - dl[d], bk2 = bk - db[d];
          if (lk2 >= 0 && lk2 < L && bk2 >= 0 && bk2 < B) {
            const int gk2 = lk2 * B + bk2, k2 = point_of[size_t(gk2)];
            if (k2 >= 0 && valid(gk2) && std::fabs(r[size_t(gk2)] - ri) <= 2 * (cfg.same_surface_m + cfg.same_surface_rel * ri))
              full = std::max(full, double(c.intensity[size_t(k2)]));
          }
          if (!(full > 0)) continue;
          e.frac = c.intensity[size_t(i)] / full;
          if (!(e.frac >= cfg.min_fraction && e.frac <= cfg.max_fraction)) continue;
          e.p_edge = pi;
        } else {
          e.p_edge = pi + 0.5 * (pi - pk);
        }
        e.p_inner = pk;
        if (beam_fit) {
          const float* o = &beams->origin_world[3 * size_t(g)];
          const float* z = &beams->normal_world[3 * size_t(g)];
          const Eigen::Vector3d O(o[0], o[1], o[2]), Z(z[0], z[1], z[2]);
          if (!O.allFinite() || !Z.allFinite()) continue;
          const Eigen::Vector3d bd = (pi - O).normalized();
          e.ax_z = (Z - Z.dot(bd) * bd).normalized();
          e.ax_t = e.ax_z.cross(bd);
          e.range = (pi - O).norm();
          if (!e.ax_z.allFinite() || !(e.range > 0)) continue;
        }
        e.stamp_us = c.stamps_us[size_t(i)];
        e.axis = dl[d] == 0 ? 0 : 1;
        e.grid = g;
        // The frame nearest in time.
        const auto it = std::lower_bound(frames.begin(), frames.end(), e.stamp_us,
                                         [](const Frame& f, int64_t t) { return f.im->stamp_us < t; });
        int best = -1;
        int64_t best_dt = std::numeric_limits<int64_t>::max();
        for (auto jt : {it - (it == frames.begin() ? 0 : 1), it}) {
          if (jt == frames.end()) continue;
          const int64_t dt = std::llabs(jt->im->stamp_us - e.stamp_us);
          if (dt < best_dt) best_dt = dt, best = int(jt - frames.begin());
        }
        if (best < 0 || best_dt > max_gap_us) continue;
        e.frame = best;
        if (cfg.blend_frames) {
          // The frames before and after the beam, weighted by time as the time blend samples them.
          // Without such a pair (the sweep's ends, a frame at the beam's very stamp, one frame):
          // the nearest frame alone.
          const int a = int(it - frames.begin()) - 1, b = a + 1;
          if (a >= 0 && b < int(frames.size())) {
            const int64_t ta = frames[size_t(a)].im->stamp_us, tb = frames[size_t(b)].im->stamp_us;
            if (tb > ta && tb - ta <= 2 * max_gap_us && e.stamp_us > ta) {
              e.frame = a;
              e.frame_b = b;
              e.weight_b = double(e.stamp_us - ta) / double(tb - ta);
            }
          }
        }
        edges.push_back(e);
      }
    }
  out.edge_points = int(edges.size());

  // 2-3. Profiles and the re-weighted fit, re-measured around the corrected projection.
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 5, 5> cov = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 2, 3> Jmean = Eigen::Matrix<double, 2, 3>::Zero();
  double scale = NAN, D[2] = {NAN, NAN};
  bool by_intensity_fit = false;
  int used = 0;
  bool ok = false;
  for (int it = 0; it < cfg.iterations; ++it) {
    Eigen::Matrix3d Rw = Eigen::Matrix3d::Identity();
    if (w.norm() > 0) Rw = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    std::vector<Measurement> ms;
    ms.reserve(edges.size());
    for (const Edge& e : edges) {
      Measurement m;
      const Frame& f = frames[size_t(e.frame)];
      Isometry3d T_cw = f.T_camera_world;
      T_cw.linear() = Rw.transpose() * T_cw.linear();
      T_cw.translation() = Rw.transpose() * T_cw.translation();
      if (!measure(e, f, T_cw, cfg, m)) continue;
      if (e.frame_b >= 0) {
        // The same profile in the frame after the beam: the time-weighted mean of the two
        // crossings (an error linear in time, such as the odometry's speed error, cancels).
        const Frame& fb = frames[size_t(e.frame_b)];
        Isometry3d T_cwb = fb.T_camera_world;
        T_cwb.linear() = Rw.transpose() * T_cwb.linear();
        T_cwb.translation() = Rw.transpose() * T_cwb.translation();
        Measurement mb;
        if (!measure(e, fb, T_cwb, cfg, mb) || mb.n.dot(m.n) < 0.9) continue;
        const double wb = e.weight_b;
        m.offset = (1 - wb) * m.offset + wb * mb.offset;
        m.J = (1 - wb) * m.J + wb * mb.J;
        if (m.cols.size() == 5 && mb.cols.size() == 5) m.cols.tail<2>() = (1 - wb) * m.cols.tail<2>() + wb * mb.cols.tail<2>();
        m.a = m.n.transpose() * m.J;
        if (!cfg.fit_roll) m.a[2] = 0;
      }
      ms.push_back(m);
    }
    used = int(ms.size());
    if (used < cfg.min_profiles) {
      ok = false;
      break;
    }
    // Columns: w (3), then the outline's own: the dilation tensor (3: the outline dilated by n' M n
    // along its normal n), or the spot's radius and the constant (2, outline_from_intensity).
    const int nextra = int(ms.front().cols.size()), ncol = 3 + nextra;
    std::vector<double> wt(ms.size(), 1.0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(ncol);
    Eigen::MatrixXd N(ncol, ncol);
    for (int irls = 0; irls < 5; ++irls) {
      N.setZero();
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(ncol);
      for (size_t i = 0; i < ms.size(); ++i) {
        Eigen::VectorXd a = Eigen::VectorXd::Zero(ncol);
        a.head<3>() = ms[i].a.transpose();
        a.tail(nextra) = ms[i].cols;
        const double wi = wt[i] / (ms[i].sigma * ms[i].sigma);
        N += wi * a * a.transpose();
        rhs += wi * a * ms[i].offset;
      }
      // Roll not fitted: its row and column are 0 (a[2] = 0) and rhs 0, so it stays 0; its
      // diagonal at the scale of the others keeps N invertible and the eigenvalue test fair.
      if (!cfg.fit_roll) N(2, 2) = std::max({N(0, 0), N(1, 1), 1.0});
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(N);
      if (es.eigenvalues().minCoeff() <= 1e-9 * std::max(1e-300, es.eigenvalues().maxCoeff())) {
        x.setConstant(NAN);
        break;
      }
      x = N.ldlt().solve(rhs);
      std::vector<double> res(ms.size()), absres(ms.size());
      for (size_t i = 0; i < ms.size(); ++i) {
        res[i] = (ms[i].offset - (ms[i].a.dot(x.head<3>()) + ms[i].cols.dot(x.tail(nextra)))) / ms[i].sigma;
        absres[i] = std::fabs(res[i]);
      }
      scale = std::max(1e-3, 1.4826 * median(absres));
      const double k = 1.345 * scale;
      for (size_t i = 0; i < ms.size(); ++i) wt[i] = absres[i] <= k ? 1.0 : k / absres[i];
    }
    if (!x.allFinite()) {
      ok = false;
      used = -used;  // marks an unconstrained fit
      break;
    }
    w += x.head<3>();
    D[0] = x[3];
    D[1] = nextra >= 2 ? x[4] : 0.0;
    by_intensity_fit = nextra <= 2;
    if (nextra == 5) out.beam_offset_rad = x.tail<2>();
    // The fit's covariance (the residual scale through the weighted normal equations).
    const Eigen::MatrixXd C = scale * scale * N.inverse();
    cov.setZero();
    cov.topLeftCorner(3, 3) = C.topLeftCorner(3, 3);
    if (!cfg.fit_roll) cov.row(2).setZero(), cov.col(2).setZero();  // held at 0, not estimated
    Jmean.setZero();
    for (const auto& m : ms) Jmean += m.J;
    Jmean /= double(ms.size());
    {
      std::vector<double> rp;
      for (const auto& m : ms)
        rp.push_back(std::fabs(m.offset - (m.a.dot(x.head<3>()) + m.cols.dot(x.tail(nextra)))));
      out.residual_px = 1.4826 * median(rp);
      out.profile_list.clear();
      for (const auto& m : ms)
        out.profile_list.push_back({m.grid, m.axis, m.n, m.offset, m.offset - (m.a.dot(x.head<3>()) + m.cols.dot(x.tail(nextra))),
                                    m.incidence, (m.n.transpose() * m.J).transpose(), m.sigma, m.uv, m.frame_id});
    }
    ok = true;
    if (x.head<3>().norm() < 1e-6) break;  // converged (below 0.001 px at f = 300 px)
  }
  if (used < 0) {
    out.profiles = -used;
    out.status = "unconstrained";
    return out;
  }
  out.profiles = used;
  if (!ok) {
    out.status = "too_few_edges";
    return out;
  }
  out.rotation_rad = w;
  if (by_intensity_fit) {
    out.spot_radius_px = D[0];
    out.edge_bias_px = D[1];
  } else {
    out.dilation_px[0] = D[0];
    out.dilation_px[1] = D[1];
  }
  out.shift_px = Jmean * w;
  const Eigen::Matrix2d Cs = Jmean * cov.topLeftCorner<3, 3>() * Jmean.transpose();
  out.sigma_px = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(Cs).eigenvalues().maxCoeff()));
  if (!(out.sigma_px <= cfg.max_sigma_px)) {
    out.status = "unconstrained";
    return out;
  }
  if (!(out.shift_px.norm() <= cfg.max_shift_px)) {
    out.status = "too_large";
    return out;
  }
  out.status = "applied";
  out.applied = true;
  return out;
}

}  // namespace rc::fusion
