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
struct Match {
  int sweep = 0;
  std::vector<uint32_t> own, neighbours;
  Vector3d normal;
};

struct Patch {
  Vector3d centroid;
  Eigen::Matrix3d scatter;  // sum of outer products about the centroid
};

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
  if (!(min_separation_rad >= 0 && min_separation_rad < M_PI)) bad("min_separation_rad", "must lie in [0, pi)");
  if (!(max_thickness_m > 0)) bad("max_thickness_m", "must be > 0");
  if (!(min_spread_rel >= 0 && min_spread_rel <= 1)) bad("min_spread_rel", "must lie in [0, 1]");
  if (!(huber_m > 0)) bad("huber_m", "must be > 0");
  if (!(min_incidence_cos >= 0 && min_incidence_cos < 1)) bad("min_incidence_cos", "must lie in [0, 1)");
  if (max_iterations < 1) bad("max_iterations", "must be >= 1");
  if (!(tolerance > 0)) bad("tolerance", "must be > 0");
  if (min_matches < 4) bad("min_matches", "must be >= 4");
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
      if (!(std::isfinite(b.range_m) && b.range_m >= opt.min_range_m && b.range_m <= opt.max_range_m)) continue;
      const double r = b.range_m;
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

  auto pointAt = [&](const Prepared& p, uint32_t i, const Isometry3d& E) -> Vector3d { return p.R[i] * (E * p.y[i]); };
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
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  std::vector<Match> matches;

  // Matches at correction x: per sweep, per half, a sample against the other half's points.
  auto findMatches = [&](const Eigen::Vector4d& xc) {
    matches.clear();
    std::mt19937_64 rng(opt.seed);  // the same samples every iteration
    const Isometry3d E = mountCorrection(xc, u, v);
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
      const size_t kq = size_t(4 * opt.neighbours);
      std::vector<std::pair<double, uint32_t>> cand;
      std::vector<uint32_t> idx(kq);
      std::vector<float> d2(kq);
      for (int h = 0; h < 2; ++h) {
        const Cloud& mine = halves[h];
        const Cloud& other = halves[1 - h];
        const size_t n = mine.index.size();
        const size_t want = std::min(n, size_t(opt.samples_per_half));
        std::uniform_int_distribution<size_t> pick(0, n - 1);
        for (size_t k = 0; k < want; ++k) {
          const size_t j = want == n ? k : pick(rng);
          const uint32_t a = mine.index[j];
          const double radius = std::max(0.04, opt.neighbour_radius_rel * p.range[a]);
          Match m;
          m.sweep = int(s);
          // The sample's own patch (its half-turn): its centroid is the query, with the range noise
          // averaged down (a noisy single point would pick neighbours on its own side of the plane).
          size_t got = trees[h].knnSearch(&mine.xyz[3 * j], size_t(opt.neighbours), idx.data(), d2.data());
          for (size_t t = 0; t < got; ++t) {
            if (d2[t] > radius * radius) break;
            m.own.push_back(mine.index[idx[t]]);
          }
          if (int(m.own.size()) < std::max(4, opt.neighbours / 2)) continue;
          Patch pa;
          if (!patchOf(p, m.own, E, pa)) continue;
          const float qa[3] = {float(pa.centroid.x()), float(pa.centroid.y()), float(pa.centroid.z())};
          // The other half-turn's points nearest to it ACROSS the patch's normal: ranked by 3D
          // distance, the neighbours would lean towards the query's side of the plane and pull
          // every correction back towards the current one.
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> esa(pa.scatter);
          const Vector3d na = esa.eigenvectors().col(0);
          got = trees[1 - h].knnSearch(qa, kq, idx.data(), d2.data());
          cand.clear();
          for (size_t t = 0; t < got; ++t) {
            if (d2[t] > 4 * radius * radius) break;
            const uint32_t b = other.index[idx[t]];
            if (std::abs(wrapPi(p.q[b] - p.q[a])) < opt.min_separation_rad) continue;
            const Vector3d d = pointAt(p, b, E) - pa.centroid;
            const double off = na.dot(d);
            if (std::abs(off) > 3 * opt.max_thickness_m) continue;
            const double tang2 = d.squaredNorm() - off * off;
            if (tang2 > radius * radius) continue;
            cand.emplace_back(tang2, b);
          }
          std::sort(cand.begin(), cand.end());
          for (size_t t = 0; t < cand.size() && int(m.neighbours.size()) < opt.neighbours; ++t)
            m.neighbours.push_back(cand[t].second);
          if (int(m.neighbours.size()) < std::max(4, opt.neighbours / 2)) continue;
          Patch pb;
          if (!patchOf(p, m.neighbours, E, pb)) continue;
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Eigen::Matrix3d(pa.scatter + pb.scatter));
          m.normal = es.eigenvectors().col(0);
          // Grazing views bias the match (the range noise, along the beam, smears the patch
          // along the surface): both beams within acos(min_incidence_cos) of the normal.
          const Vector3d ba = (pointAt(p, a, E) - p.R[a] * E.translation() - p.R[a] * (E.linear() * t_jl)).normalized();
          const uint32_t b0 = m.neighbours.front();
          const Vector3d bb = (pointAt(p, b0, E) - p.R[b0] * E.translation() - p.R[b0] * (E.linear() * t_jl)).normalized();
          if (std::abs(ba.dot(m.normal)) < opt.min_incidence_cos || std::abs(bb.dot(m.normal)) < opt.min_incidence_cos) continue;
          matches.push_back(std::move(m));
        }
      }
    }
  };
  auto residuals = [&](const Eigen::VectorXd& xv, Eigen::VectorXd& r) {
    const Isometry3d E = mountCorrection(Eigen::Vector4d(xv), u, v);
    r.resize(Eigen::Index(matches.size()));
    for (size_t i = 0; i < matches.size(); ++i) {
      const Match& m = matches[i];
      const Prepared& p = prep[size_t(m.sweep)];
      Vector3d ca = Vector3d::Zero(), cb = Vector3d::Zero();
      for (uint32_t b : m.own) ca += pointAt(p, b, E);
      for (uint32_t b : m.neighbours) cb += pointAt(p, b, E);
      r[Eigen::Index(i)] = m.normal.dot(ca / double(m.own.size()) - cb / double(m.neighbours.size()));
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
      residuals(Eigen::VectorXd(x), r);
      out.rms_before_m = inlierRms(r);
    }
    const Eigen::VectorXd step = Eigen::VectorXd::Constant(4, 1e-5);
    const auto lm = detail::levenbergMarquardt(residuals, Eigen::VectorXd(x), step, opt.huber_m, 30);
    const Eigen::Vector4d dx = Eigen::Vector4d(lm.x) - x;
    x = lm.x;
    JtJ = lm.JtJ;
    if (dx.norm() < opt.tolerance) break;
  }
  residuals(Eigen::VectorXd(x), r);
  out.rms_after_m = inlierRms(r);
  out.matches = int(matches.size());
  // Observability: the four directions must all be constrained (a lone plane leaves some free).
  // The parameters are scaled to metres at the matches' typical range so that the eigenvalues compare.
  double mean_range = 0;
  for (const auto& m : matches) mean_range += prep[size_t(m.sweep)].range[m.own.front()];
  mean_range /= double(std::max<size_t>(1, matches.size()));
  Eigen::Vector4d scale(1 / mean_range, 1 / mean_range, 1, 1);
  const Eigen::Matrix4d Js = scale.asDiagonal() * Eigen::Matrix4d(JtJ) * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(Js);
  if (!(es.eigenvalues()[0] > 1e-6 * es.eigenvalues()[3]))
    throw CalibrationError(CalibrationError::Kind::Degenerate,
                           "selfCalibrateLaserMount: the scene does not constrain the mount (JtJ eigenvalue ratio " +
                               std::to_string(es.eigenvalues()[0] / es.eigenvalues()[3]) + ")");
  const double s2 = std::pow(out.rms_after_m, 2);
  const Eigen::Matrix4d cov = Eigen::Matrix4d(JtJ).inverse() * s2;
  for (int i = 0; i < 4; ++i) out.sigma[i] = std::sqrt(std::max(0.0, cov(i, i)));
  out.correction = x;
  out.chain.T_joint_laser = mountCorrection(x, u, v) * chain.T_joint_laser;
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
