#include <rc/calibration/laser_mount.hpp>

#include "lm.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace rc::calibration {

namespace {

using Eigen::Vector3d;
using rc::geometry::Isometry3d;

constexpr double kTwoPi = 2 * M_PI;

double wrapTwoPi(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0 ? a + kTwoPi : a;
}
double wrapPi(double a) {
  a = wrapTwoPi(a + M_PI);
  return a - M_PI;
}

// A beam prepared once: its point in the joint frame before the table's rotation (T_joint_laser *
// [r cos, r sin, 0]), the table's rotation, its half-turn.
struct Prepared {
  std::vector<Vector3d> y;  // joint frame, unrotated
  std::vector<Eigen::Matrix3d> R;
  std::vector<double> q;
  std::vector<int> half;
  std::vector<double> range;
};

struct Cloud {
  std::vector<float> xyz;
  std::vector<uint32_t> index;  // into Prepared
  size_t kdtree_get_point_count() const { return index.size(); }
  float kdtree_get_pt(size_t i, size_t d) const { return xyz[3 * i + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud, float, uint32_t>, Cloud, 3, uint32_t>;

// A sample's patch in its own half-turn (own) and the other half-turn's patch around it
// (neighbours); the residual is the distance of their centroids along the pooled normal.
// The residual of a match is linear in the correction's rotation L and translation t:
// n . (mean_a R_i (L y_i + t) - mean_b ...) = <L, M> + g . t, with M = mean_a (R_i^T n) y_i^T - mean_b
// ... and g = mean_a R_i^T n - mean_b ... (n the pooled normal, held), precomputed once per match.
struct Match {
  int sweep = 0;
  uint32_t a = 0;  // the sample's beam
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  Vector3d g = Vector3d::Zero();
  Vector3d gz = Vector3d::Zero();  // the cone's term: mean_a range_i R_i^T n - mean_b ...
  Vector3d normal;
};

struct Patch {
  Vector3d centroid;
  Eigen::Matrix3d scatter;  // sum of outer products about the centroid
};

// Each beam's range from a straight line fitted to its scan line's neighbours (beams i - h .. i + h
// of the same line, in the laser's own plane: a planar surface cuts the scan plane in a line, so
// the fit is unbiased there, and the range noise is averaged down by about sqrt(2h + 1)); NaN where
// the neighbourhood is not one straight, continuous piece (an edge, a gap, a curved surface) or the
// beam grazes the line. h = 0: the measured ranges (NaN where there is no return).
std::vector<double> smoothedRanges(const std::vector<LaserBeam>& beams, const MountSelfCalibrationOptions& opt) {
  const size_t n = beams.size();
  std::vector<double> out(n, NAN);
  auto valid = [&](size_t i) { return std::isfinite(beams[i].range_m) && beams[i].range_m > 0; };
  const int h = opt.smoothing_beams;
  if (h == 0) {
    for (size_t i = 0; i < n; ++i)
      if (valid(i)) out[i] = beams[i].range_m;
    return out;
  }
  // Neighbours in one scan line: the next beam's angle one small step on, the table all but still.
  auto sameLine = [&](size_t i, size_t j) {  // j = i + 1
    const double db = double(beams[j].beam_rad) - double(beams[i].beam_rad);
    return db > 0 && db < 0.02 && std::abs(beams[j].joint_rad - beams[i].joint_rad) < 0.01;
  };
  std::vector<size_t> line_start(n);
  for (size_t i = 0; i < n; ++i) line_start[i] = (i > 0 && sameLine(i - 1, i)) ? line_start[i - 1] : i;
  std::vector<size_t> line_end(n);  // one past the line's last beam
  for (size_t i = n; i-- > 0;) line_end[i] = (i + 1 < n && line_start[i + 1] == line_start[i]) ? line_end[i + 1] : i + 1;
  std::vector<Eigen::Vector2d> pts;
  for (size_t i = 0; i < n; ++i) {
    if (!valid(i)) continue;
    if (i < line_start[i] + size_t(h) || i + size_t(h) >= line_end[i]) continue;
    const double ri = beams[i].range_m;
    pts.clear();
    bool ok = true;
    for (size_t j = i - size_t(h); j <= i + size_t(h) && ok; ++j) {
      // Continuous: no gap, no jump beyond what a surface at 75 deg incidence gives over the window.
      if (!valid(j) || std::abs(beams[j].range_m - ri) > 0.05 + 4.0 * ri * std::abs(double(beams[j].beam_rad) - beams[i].beam_rad)) {
        ok = false;
        break;
      }
      const double r = beams[j].range_m, a = beams[j].beam_rad;
      pts.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    if (!ok) continue;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : pts) c += p;
    c /= double(pts.size());
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (const auto& p : pts) C += (p - c) * (p - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C / double(pts.size()));
    if (std::sqrt(std::max(0.0, es.eigenvalues()[0])) > opt.smoothing_max_rms_m) continue;  // not straight
    const Eigen::Vector2d m = es.eigenvectors().col(0);  // the line's normal
    const Eigen::Vector2d d(std::cos(double(beams[i].beam_rad)), std::sin(double(beams[i].beam_rad)));
    if (std::abs(m.dot(d)) < 0.26) continue;  // within 75 deg of grazing
    const double r = m.dot(c) / m.dot(d);
    if (r > 0) out[i] = r;
  }
  return out;
}

}  // namespace

void MountSelfCalibrationOptions::validate() const {
  auto bad = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("MountSelfCalibrationOptions.") + f + " " + why);
  };
  if (!(std::isfinite(min_range_m) && min_range_m >= 0)) bad("min_range_m", "must be finite and >= 0");
  if (!(std::isfinite(max_range_m) && max_range_m > min_range_m)) bad("max_range_m", "must be > min_range_m");
  if (samples_per_half < 10) bad("samples_per_half", "must be >= 10");
  if (neighbours < 4) bad("neighbours", "must be >= 4");
  if (!(neighbour_radius_rel > 0 && neighbour_radius_rel < 1)) bad("neighbour_radius_rel", "must lie in (0, 1)");
  if (!(min_patch_radius_m > 0 && min_patch_radius_m < 1)) bad("min_patch_radius_m", "must lie in (0, 1) m");
  if (!(min_separation_rad >= 0 && min_separation_rad < M_PI)) bad("min_separation_rad", "must lie in [0, pi)");
  if (!(max_thickness_m > 0)) bad("max_thickness_m", "must be > 0");
  if (!(min_spread_rel >= 0 && min_spread_rel <= 1)) bad("min_spread_rel", "must lie in [0, 1]");
  if (!(huber_m > 0)) bad("huber_m", "must be > 0");
  if (!(min_incidence_cos >= 0 && min_incidence_cos < 1)) bad("min_incidence_cos", "must lie in [0, 1)");
  if (max_iterations < 1) bad("max_iterations", "must be >= 1");
  if (!(tolerance > 0)) bad("tolerance", "must be > 0");
  if (min_matches < 4) bad("min_matches", "must be >= 4");
  if (smoothing_beams < 0 || smoothing_beams > 50) bad("smoothing_beams", "must lie in [0, 50]");
  if (!(smoothing_max_rms_m > 0)) bad("smoothing_max_rms_m", "must be > 0");
}

Isometry3d mountCorrection(const Eigen::Vector4d& c, const Vector3d& u, const Vector3d& v) {
  Isometry3d E = Isometry3d::Identity();
  E.linear() = (Eigen::AngleAxisd(c[0], u) * Eigen::AngleAxisd(c[1], v)).toRotationMatrix();
  E.translation() = c[2] * u + c[3] * v;
  return E;
}

MountSelfCalibrationResult selfCalibrateLaserMount(const std::vector<std::vector<LaserBeam>>& sweeps,
                                                  const rc::geometry::KinematicChain& chain,
                                                  const MountSelfCalibrationOptions& opt) {
  opt.validate();
  try {
    chain.validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(CalibrationError::Kind::InvalidInput, std::string("selfCalibrateLaserMount: ") + e.what());
  }
  if (sweeps.empty()) throw CalibrationError(CalibrationError::Kind::TooFewPoints, "selfCalibrateLaserMount: no sweep");
  const Vector3d axis = chain.axis;
  // (u, v, axis) right-handed: u the unit vector across the axis nearest the joint frame's x.
  Vector3d u = Vector3d::UnitX() - axis * axis.x();
  if (u.norm() < 0.5) u = Vector3d::UnitY() - axis * axis.y();
  u.normalize();
  const Vector3d v = axis.cross(u);

  // Prepare the beams.
  std::vector<Prepared> prep(sweeps.size());
  for (size_t s = 0; s < sweeps.size(); ++s) {
    double qmin = INFINITY, qmax = -INFINITY;
    for (const auto& b : sweeps[s]) {
      if (!std::isfinite(b.joint_rad) || !std::isfinite(b.beam_rad))
        throw CalibrationError(CalibrationError::Kind::InvalidInput, "selfCalibrateLaserMount: non-finite beam angle");
      qmin = std::min(qmin, b.joint_rad);
      qmax = std::max(qmax, b.joint_rad);
    }
    const std::vector<double> ranges = smoothedRanges(sweeps[s], opt);
    for (size_t i = 0; i < sweeps[s].size(); ++i) {
      const LaserBeam& b = sweeps[s][i];
      const double r = ranges[i];
      if (!(std::isfinite(r) && r >= opt.min_range_m && r <= opt.max_range_m)) continue;
      prep[s].y.push_back(chain.T_joint_laser * Vector3d(r * std::cos(b.beam_rad), r * std::sin(b.beam_rad), 0));
      prep[s].R.push_back(Eigen::AngleAxisd(b.joint_rad, axis).toRotationMatrix());
      prep[s].q.push_back(b.joint_rad);
      prep[s].half.push_back(wrapTwoPi(b.joint_rad) < M_PI ? 0 : 1);
      prep[s].range.push_back(r);
    }
    if (!(qmax - qmin >= kTwoPi * 0.98))
      throw CalibrationError(CalibrationError::Kind::InvalidInput,
                             "selfCalibrateLaserMount: sweep " + std::to_string(s) + " covers " +
                                 std::to_string((qmax - qmin) * 180 / M_PI) + " deg of the table, not a full turn");
  }

  // The beam's point at correction E and beam elevation `cone` (rad: the beams leave the scan plane
  // by this angle, all alike: the scan plane a flat cone).
  const Vector3d z_jl = chain.T_joint_laser.linear().col(2);  // the scan plane's normal in the joint frame
  double cone = 0;
  auto pointAt = [&](const Prepared& p, uint32_t i, const Isometry3d& E) -> Vector3d {
    return p.R[i] * (E * (p.y[i] + (cone * p.range[i]) * z_jl));
  };
  // A planar patch: thin (max_thickness_m) and spread in two directions (not one scan line).
  auto patchOf = [&](const Prepared& p, const std::vector<uint32_t>& ids, const Isometry3d& E, Patch& out) {
    std::vector<Vector3d> pts;
    pts.reserve(ids.size());
    Vector3d c = Vector3d::Zero();
    for (uint32_t b : ids) {
      pts.push_back(pointAt(p, b, E));
      c += pts.back();
    }
    c /= double(pts.size());
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto& q : pts) C += (q - c) * (q - c).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C / double(pts.size()));
    const Vector3d ev = es.eigenvalues().cwiseMax(0.0);  // ascending
    if (std::sqrt(ev[0]) > opt.max_thickness_m) return false;
    if (std::sqrt(ev[1]) < opt.min_spread_rel * std::sqrt(ev[2])) return false;
    out.centroid = c;
    out.scatter = C;
    return true;
  };

  const Vector3d t_jl = chain.T_joint_laser.translation();  // the laser's origin in the joint frame
  MountSelfCalibrationResult out;
  out.chain = chain;
  out.u_joint = u;
  out.v_joint = v;
  const int n_par = opt.estimate_beam_elevation ? 5 : 4;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n_par);  // rx, ry, tx, ty [, cone]
  std::vector<Match> matches;

  // Matches at correction x: per sweep, per half, a sample against the other half's points.
  auto findMatches = [&](const Eigen::VectorXd& xc) {
    matches.clear();
    std::mt19937_64 rng(opt.seed);  // the same samples every iteration
    const Isometry3d E = mountCorrection(Eigen::Vector4d(xc.head<4>()), u, v);
    cone = n_par == 5 ? xc[4] : 0.0;
    std::vector<std::pair<uint32_t, float>> found;
    std::vector<std::pair<double, uint32_t>> cand;
    std::vector<uint32_t> own, other;
    for (size_t s = 0; s < prep.size(); ++s) {
      const Prepared& p = prep[s];
      Cloud halves[2];
      for (uint32_t i = 0; i < p.y.size(); ++i) {
        const Vector3d q = pointAt(p, i, E);
        Cloud& c = halves[p.half[i]];
        c.index.push_back(i);
        c.xyz.insert(c.xyz.end(), {float(q.x()), float(q.y()), float(q.z())});
      }
      if (halves[0].index.size() < 10 || halves[1].index.size() < 10) continue;
      Tree trees[2] = {Tree(3, halves[0], nanoflann::KDTreeSingleIndexAdaptorParams(16)),
                       Tree(3, halves[1], nanoflann::KDTreeSingleIndexAdaptorParams(16))};
      trees[0].buildIndex();
      trees[1].buildIndex();
      const size_t min_points = size_t(opt.neighbours);
      for (int h = 0; h < 2; ++h) {
        const Cloud& mine = halves[h];
        const Cloud& theirs = halves[1 - h];
        const size_t n = mine.index.size();
        const size_t want = std::min(n, size_t(opt.samples_per_half));
        std::uniform_int_distribution<size_t> pick(0, n - 1);
        for (size_t k = 0; k < want; ++k) {
          const size_t j = want == n ? k : pick(rng);
          const uint32_t a = mine.index[j];
          // A patch is every point of the half-turn within the radius, not the k nearest: where
          // the beams are dense (the floor at 1 m) the k nearest span a centimetre, about the range
          // noise, and their normal is noise (biased by it across the beams: such matches held the
          // correction near its start).
          const double radius = std::max(opt.min_patch_radius_m, opt.neighbour_radius_rel * p.range[a]);
          found.clear();
          trees[h].radiusSearch(&mine.xyz[3 * j], float(radius * radius), found, nanoflann::SearchParams(32, 0, false));
          if (found.size() < min_points) continue;
          own.clear();
          for (const auto& f : found) own.push_back(mine.index[f.first]);
          Patch pa;
          if (!patchOf(p, own, E, pa)) continue;
          const float qa[3] = {float(pa.centroid.x()), float(pa.centroid.y()), float(pa.centroid.z())};
          // The other half-turn's points near it ACROSS the patch's normal (not in 3D: that would
          // lean towards the query's side of the plane and pull every correction back towards the
          // current one), seen from a table angle at least min_separation_rad away.
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> esa(pa.scatter);
          const Vector3d na = esa.eigenvectors().col(0);
          const double band = 3 * opt.max_thickness_m;
          found.clear();
          trees[1 - h].radiusSearch(qa, float(radius * radius + band * band), found, nanoflann::SearchParams(32, 0, false));
          other.clear();
          double best = INFINITY;
          uint32_t b0 = 0;
          for (const auto& f : found) {
            const uint32_t b = theirs.index[f.first];
            if (std::abs(wrapPi(p.q[b] - p.q[a])) < opt.min_separation_rad) continue;
            const Vector3d d = pointAt(p, b, E) - pa.centroid;
            const double off = na.dot(d);
            if (std::abs(off) > band) continue;
            const double tang2 = d.squaredNorm() - off * off;
            if (tang2 > radius * radius) continue;
            other.push_back(b);
            if (tang2 < best) best = tang2, b0 = b;
          }
          if (other.size() < min_points) continue;
          Patch pb;
          if (!patchOf(p, other, E, pb)) continue;
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Eigen::Matrix3d(pa.scatter + pb.scatter));
          Match m;
          m.sweep = int(s);
          m.a = a;
          m.normal = es.eigenvectors().col(0);
          // Grazing views bias the match (the range noise, along the beam, smears the patch
          // along the surface): both beams within acos(min_incidence_cos) of the normal.
          const Vector3d ba = (pointAt(p, a, E) - p.R[a] * E.translation() - p.R[a] * (E.linear() * t_jl)).normalized();
          const Vector3d bb = (pointAt(p, b0, E) - p.R[b0] * E.translation() - p.R[b0] * (E.linear() * t_jl)).normalized();
          if (std::abs(ba.dot(m.normal)) < opt.min_incidence_cos || std::abs(bb.dot(m.normal)) < opt.min_incidence_cos) continue;
          for (uint32_t i : own) {
            const Vector3d rn = p.R[i].transpose() * m.normal;
            m.M += rn * p.y[i].transpose() / double(own.size());
            m.g += rn / double(own.size());
            m.gz += rn * (p.range[i] / double(own.size()));
          }
          for (uint32_t i : other) {
            const Vector3d rn = p.R[i].transpose() * m.normal;
            m.M -= rn * p.y[i].transpose() / double(other.size());
            m.g -= rn / double(other.size());
            m.gz -= rn * (p.range[i] / double(other.size()));
          }
          matches.push_back(std::move(m));
        }
      }
    }
  };
  auto residuals = [&](const Eigen::VectorXd& xv, Eigen::VectorXd& r) {
    const Isometry3d E = mountCorrection(Eigen::Vector4d(xv.head<4>()), u, v);
    const Eigen::Matrix3d L = E.linear();
    const Vector3d t = E.translation();
    const Vector3d Lz = L * z_jl * (n_par == 5 ? xv[4] : 0.0);
    r.resize(Eigen::Index(matches.size()));
    for (size_t i = 0; i < matches.size(); ++i) {
      const Match& m = matches[i];
      r[Eigen::Index(i)] = (L.array() * m.M.array()).sum() + m.g.dot(t) + m.gz.dot(Lz);
    }
  };
  auto inlierRms = [&](const Eigen::VectorXd& r) {
    double s = 0;
    int n = 0;
    for (Eigen::Index i = 0; i < r.size(); ++i)
      if (std::abs(r[i]) < 3 * opt.huber_m) s += r[i] * r[i], ++n;
    return n ? std::sqrt(s / n) : 0.0;
  };

  Eigen::MatrixXd JtJ;
  Eigen::VectorXd r;
  for (int it = 0; it < opt.max_iterations; ++it) {
    out.iterations = it + 1;
    findMatches(x);
    if (int(matches.size()) < opt.min_matches)
      throw CalibrationError(CalibrationError::Kind::TooFewPoints,
                             "selfCalibrateLaserMount: " + std::to_string(matches.size()) +
                                 " planar matches between the half-turns (need " + std::to_string(opt.min_matches) + ")");
    if (it == 0) {
      residuals(x, r);
      out.rms_before_m = inlierRms(r);
    }
    const Eigen::VectorXd step = Eigen::VectorXd::Constant(n_par, 1e-5);
    const auto lm = detail::levenbergMarquardt(residuals, x, step, opt.huber_m, 30);
    const Eigen::VectorXd dx = lm.x - x;
    x = lm.x;
    JtJ = lm.JtJ;
    if (dx.norm() < opt.tolerance) break;
  }
  residuals(x, r);
  out.rms_after_m = inlierRms(r);
  out.matches = int(matches.size());
  // Observability: the four directions must all be constrained (a lone plane leaves some free).
  // The parameters are scaled to metres at the matches' typical range so that the eigenvalues compare.
  double mean_range = 0;
  for (const auto& m : matches) mean_range += prep[size_t(m.sweep)].range[m.a];
  mean_range /= double(std::max<size_t>(1, matches.size()));
  Eigen::VectorXd scale = Eigen::VectorXd::Ones(n_par);  // rotations (and the cone) in metres at that range
  scale[0] = scale[1] = 1 / mean_range;
  if (n_par == 5) scale[4] = 1 / mean_range;
  const Eigen::MatrixXd Js = scale.asDiagonal() * JtJ * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Js);
  if (!(es.eigenvalues()[0] > 1e-6 * es.eigenvalues()[n_par - 1]))
    throw CalibrationError(CalibrationError::Kind::Degenerate,
                           "selfCalibrateLaserMount: the scene does not constrain the mount (JtJ eigenvalue ratio " +
                               std::to_string(es.eigenvalues()[0] / es.eigenvalues()[n_par - 1]) + ")");
  const double s2 = std::pow(out.rms_after_m, 2);
  const Eigen::MatrixXd cov = JtJ.inverse() * s2;
  for (int i = 0; i < 4; ++i) out.sigma[i] = std::sqrt(std::max(0.0, cov(i, i)));
  out.correction = x.head<4>();
  if (n_par == 5) {
    out.beam_elevation_rad = x[4];
    out.beam_elevation_sigma_rad = std::sqrt(std::max(0.0, cov(4, 4)));
  }
  out.chain.T_joint_laser = mountCorrection(out.correction, u, v) * chain.T_joint_laser;
  return out;
}

MountSelfCalibrationResult selfCalibrateLaserMount(const std::vector<LaserBeam>& beams,
                                                  const rc::geometry::KinematicChain& chain,
                                                  const MountSelfCalibrationOptions& options) {
  return selfCalibrateLaserMount(std::vector<std::vector<LaserBeam>>{beams}, chain, options);
}

ChainShapeError chainShapeError(const rc::geometry::KinematicChain& estimate,
                                const rc::geometry::KinematicChain& truth, double range_step_m) {
  if (!(range_step_m > 0)) throw CalibrationError(CalibrationError::Kind::InvalidInput, "chain shape error: range_step_m must be > 0");
  constexpr double kDeg = M_PI / 180;
  std::vector<Vector3d> a, b;
  for (double q = 0; q < 2 * M_PI; q += 5 * kDeg)
    for (double th = -135 * kDeg; th <= 135 * kDeg; th += 5 * kDeg)
      for (double r = 1; r <= 5; r += range_step_m) {
        a.push_back(estimate.point(r, th, q));
        b.push_back(truth.point(r, th, q));
      }
  const Isometry3d T = rigidFit(a, b);
  ChainShapeError e;
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = (T * a[i] - b[i]).norm();
    s += d * d;
    e.max_m = std::max(e.max_m, d);
  }
  e.rms_m = std::sqrt(s / double(a.size()));
  return e;
}

}  // namespace rc::calibration
