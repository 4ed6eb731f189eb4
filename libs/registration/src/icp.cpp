// Point-to-point, point-to-plane, GICP and Thermo-ICP with an adaptive correspondence gate (see
// docs/registration.md for the cost terms).
#include <rc/registration/registration.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <cstdio>
#include <cstdlib>

#include "parallel.hpp"

namespace rc::reg {

namespace {

using Clock = std::chrono::steady_clock;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// Twist about the origin -> twist about c, and back: points move by w x (x - c) + v_c.
Matrix6d twistFromCentre(const Eigen::Vector3d& c) {  // d_origin = A d_c
  Matrix6d A = Matrix6d::Identity();
  A.block<3, 3>(3, 0) = skew(c);
  return A;
}

// Accumulators of one chunk (deterministic reduction in chunk order).
struct Acc {
  Matrix6d H = Matrix6d::Zero();   // point-to-plane (geometric)
  Vector6d b = Vector6d::Zero();
  Matrix6d Hg = Matrix6d::Zero();  // GICP's plane-to-plane
  Vector6d bg = Vector6d::Zero();
  Matrix6d Hp = Matrix6d::Zero();  // point-to-point
  Vector6d bp = Vector6d::Zero();
  Matrix6d Ht = Matrix6d::Zero();  // temperature gradient
  Vector6d bt = Vector6d::Zero();
  // Umeyama sums (relative to the centre).
  double W = 0;
  Eigen::Vector3d sp = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  Eigen::Matrix3d spq = Eigen::Matrix3d::Zero();
  size_t inliers = 0;
  double sq_sum = 0;
  void add(const Acc& o) {
    H += o.H, b += o.b, Hg += o.Hg, bg += o.bg, Hp += o.Hp, bp += o.bp, Ht += o.Ht, bt += o.bt;
    W += o.W, sp += o.sp, sq += o.sq, spq += o.spq;
    inliers += o.inliers, sq_sum += o.sq_sum;
  }
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(m), v.end());
  return v[m];
}

}  // namespace

struct Registration::Impl {
  Params params;
  PointCloud target;
  bool has_target = false;
  std::unique_ptr<KdTree> tree3;
  bool normals_ready = false;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 1;
  // Thermo-ICP state.
  bool thermo_ready = false;
  double sigma_geom = 0, sigma_temp = 0, K = 0;
  std::unique_ptr<KdTree> tree4;
  std::vector<uint32_t> tree4_index;
  std::vector<Eigen::Vector3f> grad;
  std::vector<uint8_t> grad_ok;
  std::vector<float> salience;  // 0..1: how well the temperature pins a target point along its surface
  double spacing = 0;            // median nearest-neighbour distance in the target
  bool spacing_ready = false;
  bool covariances_ready = false;
  bool covariances_estimated = true;  // the target's covariances are ours (not given with it)

  void ensureTree() {
    if (!tree3) tree3 = std::make_unique<KdTree>(target.points);
  }
  // Neighbours for normals: the given count, else the method's own (see Params::normal_k).
  int normalK() const { return normalNeighbours(params); }
  int normals_k = 0;  // the k our target normals were estimated with (0: given with the cloud)
  void ensureNormals() {
    if (normals_ready && (normals_k == 0 || normals_k == normalK())) return;
    ensureTree();
    if (!target.hasNormals() || normals_k > 0) {
      estimateNormals(target, normalK(), params.threads, centre.cast<float>(), nullptr, tree3.get());
      normals_k = normalK();
      thermo_ready = false;  // its gradients use the normals
    }
    normals_ready = true;
  }
  // GICP: covariances (and normals, when missing) from one pass over the shared tree.
  void ensureCovariances() {
    if (covariances_ready) return;
    ensureTree();
    if (!target.hasCovariances()) {
      const bool had_normals = target.hasNormals();
      estimateCovariances(target, params.gicp.k, params.threads, params.gicp.epsilon, tree3.get(), centre.cast<float>());
      if (!had_normals) normals_k = params.gicp.k;  // normals from the same pass
    }
    covariances_ready = true;
    normals_ready = target.hasNormals();
    ensureNormals();  // covariances given without normals
  }
  // Median nearest-neighbour distance (a subsample of about 2000 points): the adaptive gate's floor.
  void ensureSpacing() {
    if (spacing_ready) return;
    ensureTree();
    const size_t n = target.size(), step = std::max<size_t>(1, n / 2000);
    std::vector<double> nn;
    int idx[2];
    float d2[2];
    for (size_t i = 0; i < n; i += step)
      if (tree3->knn(target.points[i], 2, idx, d2) == 2) nn.push_back(std::sqrt(double(d2[1])));
    spacing = std::max(1e-4, median(nn));
    spacing_ready = true;
  }
  void ensureThermo();
  Result align(const PointCloud& source, const Eigen::Matrix4d& init);
};

void Registration::Impl::ensureThermo() {
  if (thermo_ready) return;
  ensureTree();
  ensureNormals();
  const ThermoParams& tp = params.thermo;
  const size_t n = target.size();
  const size_t step = std::max<size_t>(1, n / 3000);
  const int k = std::max(4, tp.gradient_k);
  std::vector<int> idx(static_cast<size_t>(k));
  std::vector<float> d2(static_cast<size_t>(k));
  // Noise estimates on a subsample: geometric spread off the local plane, temperature spread
  // between neighbours (robust: medians).
  std::vector<double> geo, dtemp, nn1;
  for (size_t i = 0; i < n; i += step) {
    const int m = tree3->knn(target.points[i], k, idx.data(), d2.data());
    if (m < 5) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j = 0; j < m; ++j) mean += target.points[size_t(idx[j])].cast<double>();
    mean /= m;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (int j = 0; j < m; ++j) {
      const Eigen::Vector3d d = target.points[size_t(idx[j])].cast<double>() - mean;
      C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(C / m);
    geo.push_back(std::sqrt(std::max(0.0, es.eigenvalues()(0))));
    nn1.push_back(std::sqrt(double(d2[1])));
    if (target.temperatureValid(i))
      for (int j = 1; j < m; ++j)
        if (target.temperatureValid(size_t(idx[j]))) dtemp.push_back(std::abs(target.temperature[size_t(idx[j])] - target.temperature[i]));
  }
  sigma_geom = tp.sigma_geom > 0 ? tp.sigma_geom : std::max(0.002, median(geo));
  sigma_temp = tp.sigma_temp > 0 ? tp.sigma_temp : std::max(0.05, 1.4826 * median(dtemp) / std::sqrt(2.0));
  spacing = std::max(1e-4, median(nn1));
  spacing_ready = true;
  K = tp.K > 0 ? tp.K : tp.k_scale * (sigma_geom / sigma_temp) * (sigma_geom / sigma_temp);
  // 4-D tree over the target points with valid temperatures.
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> w;
  tree4_index.clear();
  const float sk = float(std::sqrt(K));
  for (size_t i = 0; i < n; ++i)
    if (target.temperatureValid(i)) {
      pts.push_back(target.points[i]);
      w.push_back(sk * target.temperature[i]);
      tree4_index.push_back(uint32_t(i));
    }
  tree4 = pts.empty() ? nullptr : std::make_unique<KdTree>(pts, w);
  // Temperature gradients in each target point's tangent plane (least squares over neighbours).
  grad.assign(n, Eigen::Vector3f::Zero());
  grad_ok.assign(n, 0);
  {  // gradients: for the gradient term and the salience below
    detail::parallelChunks(n, params.threads, [&](size_t b, size_t e, int) {
      std::vector<int> id(static_cast<size_t>(k));
      std::vector<float> dd(static_cast<size_t>(k));
      for (size_t i = b; i < e; ++i) {
        if (!target.temperatureValid(i)) continue;
        const int m = tree3->knn(target.points[i], k, id.data(), dd.data());
        const Eigen::Vector3d nn = target.normals[i].cast<double>();
        Eigen::Vector3d u = nn.unitOrthogonal(), v = nn.cross(u);
        Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
        Eigen::Vector2d r = Eigen::Vector2d::Zero();
        int used = 0;
        for (int j = 0; j < m; ++j) {
          const size_t q = size_t(id[j]);
          if (q == i || !target.temperatureValid(q)) continue;
          const Eigen::Vector3d d = (target.points[q] - target.points[i]).cast<double>();
          const Eigen::Vector2d a(d.dot(u), d.dot(v));
          A += a * a.transpose();
          r += a * double(target.temperature[q] - target.temperature[i]);
          ++used;
        }
        if (used < 4 || A.determinant() < 1e-12 * std::pow(A.trace(), 2) || A.trace() <= 0) continue;
        const Eigen::Vector2d g = A.ldlt().solve(r);
        grad[i] = (g.x() * u + g.y() * v).cast<float>();
        grad_ok[i] = grad[i].allFinite();
      }
    });
  }
  // Salience: the temperature changes by |g| * spacing from one sample to the next; compared
  // with the noise (3 sigma) that says whether a pair's temperature fixes its tangential position.
  salience.assign(n, 0.0f);
  for (size_t i = 0; i < n; ++i)
    if (grad_ok[i]) salience[i] = float(std::clamp(std::pow(grad[i].norm() * spacing / (3 * sigma_temp), 2) - 1.0, 0.0, 1.0));
  thermo_ready = true;
}

Result Registration::Impl::align(const PointCloud& source, const Eigen::Matrix4d& init) {
  const auto t0 = Clock::now();
  if (!has_target) throw RegistrationError("registration: no target set");
  source.validate();
  if (source.empty()) throw RegistrationError("registration: the source cloud is empty");
  if (!init.allFinite()) throw RegistrationError("registration: the initial transform is not finite");
  const Params& P = params;
  if (!(P.rejection.max_distance > 0)) throw RegistrationError("registration: max_distance must be > 0");
  if (P.rejection.adaptive && !(P.rejection.sigma_factor > 0)) throw RegistrationError("registration: sigma_factor must be > 0");
  if (P.method == Method::Gicp && (P.gicp.k < 3 || !(P.gicp.epsilon > 0) || !(P.gicp.epsilon <= 1)))
    throw RegistrationError("registration: gicp.k must be >= 3 and gicp.epsilon in (0, 1]");
  if (P.convergence.max_iterations < 1) throw RegistrationError("registration: max_iterations must be >= 1");
  if (P.rejection.trim_fraction < 0 || P.rejection.trim_fraction > 0.9) throw RegistrationError("registration: trim_fraction must be in [0, 0.9]");
  const Method method = P.method;
  const bool thermo = method == Method::Thermo;
  const bool gicp = method == Method::Gicp;
  ensureTree();
  if (gicp) ensureCovariances();
  const bool need_normals = method != Method::PointToPoint || P.report_degeneracy;
  if (need_normals) ensureNormals();
  if (thermo) ensureThermo();
  const bool use_temp = thermo && tree4 && source.hasTemperature();
  const float sk = float(std::sqrt(std::max(K, 0.0)));
  const int threads = std::max(1, P.threads);
  const size_t n = source.size();
  // Source covariances for GICP: the cloud's own, else estimated here (its own tree).
  std::vector<Eigen::Matrix3f> src_cov_own;
  const std::vector<Eigen::Matrix3f>* src_cov = nullptr;
  if (gicp) {
    if (source.hasCovariances()) {
      src_cov = &source.covariances;
    } else {
      PointCloud tmp;
      tmp.points = source.points;
      if (source.hasNormals()) tmp.normals = source.normals;  // not needed: kept so none are estimated
      estimateCovariances(tmp, P.gicp.k, threads, P.gicp.epsilon);
      src_cov_own = std::move(tmp.covariances);
      src_cov = &src_cov_own;
    }
  }
  // Point-to-plane weighted by normal agreement: source normals, the cloud's own or estimated here
  // (its own tree, the target's k).
  const double agree_eps = method == Method::PointToPlane ? P.plane.agreement_epsilon : 0;
  const bool agreement = agree_eps > 0;
  std::vector<Eigen::Vector3f> src_nrm_own;
  const std::vector<Eigen::Vector3f>* src_nrm = nullptr;
  if (agreement) {
    if (source.hasNormals()) {
      src_nrm = &source.normals;
    } else {
      PointCloud tmp;
      tmp.points = source.points;
      estimateNormals(tmp, normalK(), threads);
      src_nrm_own = std::move(tmp.normals);
      src_nrm = &src_nrm_own;
    }
  }
  // The epsilon in use: agreement_epsilon, or the pairs' median sin^2(a/2) when larger (far from
  // the pose every pair's normals differ by about the rotation error, and weighing by agreement
  // then would favour the wrong pairs that happen to agree).
  double agree_now = agree_eps;
  std::vector<double> agree_scratch;
  // GICP's gate floor and kernel scale also for point-to-plane weighted by normal agreement
  // (usesPlaneMetric, defaultGateFloor, adaptiveKernelScale).
  // The correspondence gate (adaptive: shrinks from max_distance to the residuals' spread).
  double gate = P.rejection.max_distance;
  double gate_floor = P.rejection.min_distance;
  if (P.rejection.adaptive && !(gate_floor > 0)) {
    ensureSpacing();
    gate_floor = defaultGateFloor(P, spacing);  // 3 x spacing; GICP / p2plane with agreement: at least 1 m
  }
  gate_floor = std::min(gate_floor, gate);
  float maxd2 = float(gate * gate);
  // 4-D search radius: the 3-D limit plus the temperature difference of sigma_temp * 10.
  float max4 = float(gate * gate + K * std::pow(10 * sigma_temp, 2));
  const bool normal_check = P.rejection.max_normal_angle_rad > 0 && source.hasNormals() && normals_ready;
  const float cos_max = float(std::cos(P.rejection.max_normal_angle_rad));
  const double lambda_t = thermo ? P.thermo.gradient_weight * K : 0;
  const Matrix6d A = twistFromCentre(centre), Ainv = twistFromCentre(-centre);
  Vector6d s;  // scaling into metres: rotations times the radius
  s << 1 / radius, 1 / radius, 1 / radius, 1, 1, 1;

  Eigen::Isometry3d T(init);
  std::vector<int> corr(n, -1), nn_prev(n, -1);
  std::vector<float> gate_scratch;
  gate_scratch.reserve(n);
  std::vector<float> cd2(n, 0);
  Result res;
  res.K = thermo ? K : 0;
  double prev_rmse = -1;
  const int chunks = detail::chunkCount(n, threads);
  std::vector<Acc> accs(static_cast<size_t>(chunks));

  // One pass: correspondences for [b, e) at pose T (and the 3-D-only variant for the report).
  auto correspond = [&](const Eigen::Isometry3d& Tc, bool temp) {
    const Eigen::Matrix3f R = Tc.linear().cast<float>();
    const Eigen::Vector3f t = Tc.translation().cast<float>();
    detail::parallelChunks(n, threads, [&](size_t b, size_t e, int) {
      for (size_t i = b; i < e; ++i) {
        const Eigen::Vector3f p = R * source.points[i] + t;
        float d2 = 0;
        int j = -1;
        if (temp && source.temperatureValid(i)) {
          float d4 = 0;
          const int j4 = tree4->nearest4(p, sk * source.temperature[i], max4, &d4);
          if (j4 >= 0) {
            j = int(tree4_index[size_t(j4)]);
            d2 = (target.points[size_t(j)] - p).squaredNorm();
            if (d2 > maxd2) j = -1;
          }
        }
        if (j < 0) {
          // Warm start: last iteration's partner bounds the search radius (exact: the nearest
          // point is at most that far), which prunes most of the tree.
          const int jp = nn_prev[i];
          float bound = maxd2;
          if (jp >= 0) bound = std::min(bound, (target.points[size_t(jp)] - p).squaredNorm() * (1 + 1e-6f) + 1e-12f);
          j = tree3->nearest(p, bound, &d2);
          if (j < 0 && jp >= 0 && bound < maxd2) j = jp, d2 = (target.points[size_t(jp)] - p).squaredNorm();
          nn_prev[i] = j;
        }
        if (j >= 0 && normal_check && (R * source.normals[i]).dot(target.normals[size_t(j)]) < cos_max) j = -1;
        corr[i] = j;
        cd2[i] = d2;
      }
    });
  };
  // Trimming threshold on squared distances.
  auto trimThreshold = [&]() -> float {
    if (P.rejection.trim_fraction <= 0) return INFINITY;
    std::vector<float> d;
    d.reserve(n);
    for (size_t i = 0; i < n; ++i)
      if (corr[i] >= 0) d.push_back(cd2[i]);
    if (d.empty()) return INFINITY;
    const size_t keep = size_t(std::ceil((1 - P.rejection.trim_fraction) * double(d.size())));
    if (keep == 0 || keep >= d.size()) return INFINITY;
    std::nth_element(d.begin(), d.begin() + long(keep - 1), d.end());
    return d[keep - 1];
  };
  // Accumulate the terms at pose Tc over the current correspondences.
  auto accumulate = [&](const Eigen::Isometry3d& Tc, float trim2, bool p2p_sums, bool plane, bool point, bool temp, bool robust,
                        bool plane2plane = false, bool agree = false) {
    const Eigen::Matrix3d R = Tc.linear();
    const Eigen::Vector3d t = Tc.translation();
    // GICP: the adaptive scale is the gate itself (its residual already discounts offsets along the
    // planes; at a third of the gate the kernel drops the far, sparse pairs of a LiDAR scan that
    // fix its rotation: 0.14 deg instead of 0.05 on the real pair, docs/registration.md).
    const RobustKernel kernel =
        P.kernel.scale > 0 ? P.kernel : RobustKernel{P.kernel.type, adaptiveKernelScale(P, gate)};
    const double eps2 = 2 * P.gicp.epsilon;
    detail::parallelChunks(n, threads, [&](size_t b, size_t e, int c) {
      Acc a;
      for (size_t i = b; i < e; ++i) {
        const int j = corr[i];
        if (j < 0 || cd2[i] > trim2) continue;
        const Eigen::Vector3d p = R * source.points[i].cast<double>() + t - centre;
        const Eigen::Vector3d q = target.points[size_t(j)].cast<double>() - centre;
        const Eigen::Vector3d e3 = p - q;
        a.inliers++;
        a.sq_sum += e3.squaredNorm();
        if (p2p_sums) {
          const double w = robust ? kernel.weight(e3.norm()) : 1.0;
          a.W += w, a.sp += w * p, a.sq += w * q, a.spq += w * p * q.transpose();
        }
        if (plane) {
          const Eigen::Vector3d nn = target.normals[size_t(j)].cast<double>();
          const double r = nn.dot(e3);
          double w = robust ? kernel.weight(r) : 1.0;
          if (agree) {
            // GICP's weight along the normal: sin^2(a/2) = (1 - |cos a|) / 2.
            const double c = std::min(1.0, std::abs((R * (*src_nrm)[i].cast<double>()).dot(nn)));
            const double s2 = 0.5 * (1 - c);
            w *= agree_now / (agree_now * (1 - s2) + s2);
          }
          Vector6d J;
          J << p.cross(nn), nn;
          a.H.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
          a.b += w * r * J;
        }
        if (point && source.temperatureValid(i) && salience[size_t(j)] > 0) {
          // Point-to-point along the target's temperature gradient: the direction in which the
          // pair's temperatures (the 4-D match) fix its position.
          const Eigen::Vector3d gd = grad[size_t(j)].cast<double>().normalized();
          const double r = gd.dot(e3);
          const double w = (robust ? kernel.weight(r) : 1.0) * salience[size_t(j)];
          Vector6d J;
          J << p.cross(gd), gd;
          a.Hp.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
          a.bp += w * r * J;
        }
        if (plane2plane) {
          // GICP: e^T M e, M = (C_q + R C_p R^T)^-1; the kernel sees sqrt(2 eps e^T M e), which is
          // the distance across the planes (in m) when both are flat.
          const Eigen::Matrix3d Cp = (*src_cov)[i].cast<double>();
          const Eigen::Matrix3d M = (target.covariances[size_t(j)].cast<double>() + R * Cp * R.transpose()).inverse();
          const Eigen::Vector3d Me = M * e3;
          const double w = robust ? kernel.weight(std::sqrt(std::max(0.0, eps2 * e3.dot(Me)))) : 1.0;
          Eigen::Matrix<double, 3, 6> J;
          J.leftCols<3>() = -skew(p);
          J.rightCols<3>().setIdentity();
          const Eigen::Matrix<double, 6, 3> JtM = J.transpose() * M;
          a.Hg.noalias() += w * JtM * J;
          a.bg.noalias() += w * J.transpose() * Me;
        }
        if (temp && grad_ok[size_t(j)] && source.temperatureValid(i)) {
          const Eigen::Vector3d g = grad[size_t(j)].cast<double>();
          const double r = double(target.temperature[size_t(j)]) - double(source.temperature[i]) + g.dot(e3);
          const double w = lambda_t;
          Vector6d J;
          J << p.cross(g), g;
          a.Ht.selfadjointView<Eigen::Upper>().rankUpdate(J, w);
          a.bt += w * r * J;
        }
      }
      a.H = a.H.selfadjointView<Eigen::Upper>();
      a.Ht = a.Ht.selfadjointView<Eigen::Upper>();
      a.Hp = a.Hp.selfadjointView<Eigen::Upper>();
      accs[size_t(c)] = a;
    });
    Acc total;
    for (int c = 0; c < detail::chunkCount(n, threads); ++c) total.add(accs[size_t(c)]);
    return total;
  };

  res.stop_reason = "iteration cap";
  int it = 0;
  for (; it < P.convergence.max_iterations; ++it) {
    correspond(T, use_temp);
    const float trim2 = trimThreshold();
    if (agreement) {
      const Eigen::Matrix3d Rc = T.linear();
      agree_scratch.clear();
      for (size_t i = 0; i < n; ++i)
        if (corr[i] >= 0)
          agree_scratch.push_back(0.5 * (1 - std::min(1.0, std::abs((Rc * (*src_nrm)[i].cast<double>()).dot(target.normals[size_t(corr[i])].cast<double>())))));
      agree_now = std::max(agree_eps, median(agree_scratch));
    }
    // GICP also sums the point-to-plane Hessian: the degeneracy test below is the same for all.
    const bool plane = method != Method::PointToPoint;
    Acc acc = accumulate(T, trim2, method == Method::PointToPoint, plane, thermo, use_temp && lambda_t > 0, true, gicp, agreement);
    if (acc.inliers < 6) {
      res.stop_reason = "too few correspondences";
      break;
    }
    // Next gate from these pairs' distances: sigma_factor robust sigmas, never below the floor,
    // never above the current gate. It takes effect once the pose has settled at the current gate
    // (coarse to fine): shrinking it earlier would lock in the pairs that happen to be close (a
    // yaw error leaves the far walls out of a tight gate for good).
    double next_gate = gate;
    if (P.rejection.adaptive && gate > gate_floor) {
      std::vector<float>& d = gate_scratch;
      d.clear();
      for (size_t i = 0; i < n; ++i)
        if (corr[i] >= 0) d.push_back(cd2[i]);
      if (!d.empty()) {
        const size_t m = d.size() / 2;
        std::nth_element(d.begin(), d.begin() + long(m), d.end());
        next_gate = std::clamp(P.rejection.sigma_factor * 1.4826 * std::sqrt(double(d[m])), gate_floor, gate);
      }
    }
    Eigen::Isometry3d inc = Eigen::Isometry3d::Identity();
    if (method == Method::PointToPoint) {
      const Eigen::Vector3d mp = acc.sp / acc.W, mq = acc.sq / acc.W;
      const Eigen::Matrix3d C = acc.spq - acc.W * mp * mq.transpose();  // sum w (p - mp)(q - mq)^T
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(C.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
      const Eigen::Matrix3d Ri = svd.matrixU() * S * svd.matrixV().transpose();
      Eigen::Isometry3d Tc = Eigen::Isometry3d::Identity();  // in centred coordinates
      Tc.linear() = Ri;
      Tc.translation() = mq - Ri * mp;
      inc = Eigen::Translation3d(centre) * Tc * Eigen::Translation3d(-centre);
      // (The closed form has no place for a prior: PosePrior is used by p2plane and thermo.)
    } else {
      // Scaled, centred Gauss-Newton: Hs ds = -bs, d = s .* ds (twist about the centre).
      Matrix6d Hs = s.asDiagonal() * acc.H * s.asDiagonal();
      Vector6d bs = s.asDiagonal() * acc.b;
      const Matrix6d Hgeo = Hs;
      Eigen::SelfAdjointEigenSolver<Matrix6d> es(Hgeo);
      const double top = std::max(es.eigenvalues()(5), 1e-30);
      Matrix6d Pfree = Matrix6d::Zero();
      for (int k = 0; k < 6; ++k)
        if (es.eigenvalues()(k) < P.degeneracy.relative_threshold * top)
          Pfree += es.eigenvectors().col(k) * es.eigenvectors().col(k).transpose();
      if (gicp) {
        // Plane-to-plane: its own Hessian (the degenerate directions above come from the planes).
        Hs = s.asDiagonal() * acc.Hg * s.asDiagonal();
        bs = s.asDiagonal() * acc.bg;
      }
      if (thermo) {
        // Point-to-point term only where the planes leave the pose free; temperature gradient
        // term everywhere.
        const Matrix6d Hp = s.asDiagonal() * acc.Hp * s.asDiagonal();
        const Vector6d bp = s.asDiagonal() * acc.bp;
        // Along the free directions the planes' own (weak) pull is dropped: it comes from the
        // cloud's boundary (range limit, occlusions) that moves with the sensor, not from the scene.
        const Matrix6d Q = Matrix6d::Identity() - Pfree;
        Hs = Q * Hs * Q;
        bs = Q * bs;
        Hs += P.thermo.point_weight * Pfree * Hp * Pfree;
        bs += P.thermo.point_weight * Pfree * bp;
        Hs += s.asDiagonal() * acc.Ht * s.asDiagonal();
        bs += s.asDiagonal() * acc.bt;
      }
      if (P.prior.enabled) {
        // Prior twist (origin frame) from T to the prior pose, moved to the centre frame.
        const Eigen::Isometry3d D = P.prior.T_target_source * T.inverse();
        Eigen::AngleAxisd aa(D.linear());
        Vector6d dp;
        dp << aa.angle() * aa.axis(), D.translation();
        const Vector6d dpc = Ainv * dp;
        const Matrix6d Lc = A.transpose() * P.prior.information * A;
        Vector6d sinv;
        sinv << radius, radius, radius, 1, 1, 1;
        Hs += s.asDiagonal() * Lc * s.asDiagonal();
        bs -= s.asDiagonal() * Lc * dpc;
        (void)sinv;
      }
      // Solve in the eigenbasis of the total; directions still (numerically) free do not move.
      Eigen::SelfAdjointEigenSolver<Matrix6d> et(0.5 * (Hs + Hs.transpose()));
      const double ttop = std::max(et.eigenvalues()(5), 1e-30);
      Vector6d ds = Vector6d::Zero();
      for (int k = 0; k < 6; ++k) {
        const double lam = et.eigenvalues()(k);
        const Vector6d v = et.eigenvectors().col(k);
        bool freeze = lam < 1e-9 * ttop;
        // Point-to-plane without a prior: the flagged directions keep the initial guess.
        if (!thermo && !P.prior.enabled && (Pfree * v).norm() > 0.7) freeze = true;
        if (!freeze) ds -= v * (v.dot(bs) / lam);
      }
      const Vector6d dc = s.asDiagonal() * ds;
      inc = Eigen::Translation3d(centre) * expTwist(dc) * Eigen::Translation3d(-centre);
    }
    T = inc * T;
    T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
    const double dr = Eigen::AngleAxisd(inc.linear()).angle();
    const double dt = (inc.translation() + (inc.linear() - Eigen::Matrix3d::Identity()) * Eigen::Vector3d::Zero()).norm();
    const double rmse = std::sqrt(acc.sq_sum / double(acc.inliers));
    bool done = dr < P.convergence.rotation_eps && dt < P.convergence.translation_eps;
    if (!done && P.convergence.relative_rmse_eps > 0 && prev_rmse > 0 &&
        std::abs(rmse - prev_rmse) / prev_rmse < P.convergence.relative_rmse_eps)
      done = true;
    // Settled at this gate (steps within 10 x the final thresholds): the next, tighter one.
    bool gate_shrunk = false;
    if (next_gate < 0.99 * gate && (done || (dr < 10 * P.convergence.rotation_eps && dt < 10 * P.convergence.translation_eps))) {
      gate = next_gate;
      maxd2 = float(gate * gate);
      max4 = float(gate * gate + K * std::pow(10 * sigma_temp, 2));
      gate_shrunk = true;
      done = false;
    }
    if (gate_shrunk) prev_rmse = -1;  // another cost: its RMSE is not comparable
    else prev_rmse = rmse;
    if (done) {
      res.converged = true;
      res.stop_reason = "converged";
      ++it;
      break;
    }
  }
  res.iterations = it;
  // Final report at the final pose: 3-D correspondences within the inlier distance. When the last
  // iteration already used exactly those (converged: its update is below the thresholds; 3-D
  // pairs, no trimming, no kernel, no normal test), its pairs are reused instead of a new search.
  // (The kernel only weighs pairs; it does not change which they are.)
  res.final_gate_m = gate;
  const double ind = P.inlier_distance > 0 ? P.inlier_distance : gate;
  const bool reuse = res.converged && !thermo && ind == gate && P.rejection.trim_fraction <= 0 && !normal_check;
  if (!reuse) {
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    const float ind2 = float(ind * ind);
    detail::parallelChunks(n, threads, [&](size_t b, size_t e, int) {
      for (size_t i = b; i < e; ++i) corr[i] = tree3->nearest(R * source.points[i] + t, ind2, &cd2[i]);
    });
  }
  Acc fin = accumulate(T, INFINITY, false, normals_ready, false, false, false);
  res.inliers = fin.inliers;
  res.fitness = double(fin.inliers) / double(n);
  res.inlier_rmse = fin.inliers ? std::sqrt(fin.sq_sum / double(fin.inliers)) : 0;
  if (normals_ready) {
    res.degeneracy = analyseDegeneracy(fin.H, radius, P.degeneracy);
    res.hessian = Ainv.transpose() * fin.H * Ainv;  // about the target origin
  }
  res.T_target_source = T.matrix();
  res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

Registration::Registration(Params p) : impl_(std::make_unique<Impl>()) { impl_->params = std::move(p); }
Registration::~Registration() = default;
Registration::Registration(Registration&&) noexcept = default;
Registration& Registration::operator=(Registration&&) noexcept = default;
const Params& Registration::params() const { return impl_->params; }

void Registration::setParams(const Params& p) {
  const bool thermo_changed = p.thermo.K != impl_->params.thermo.K || p.thermo.sigma_geom != impl_->params.thermo.sigma_geom ||
                              p.thermo.sigma_temp != impl_->params.thermo.sigma_temp || p.thermo.k_scale != impl_->params.thermo.k_scale ||
                              p.thermo.gradient_k != impl_->params.thermo.gradient_k;
  const bool gicp_changed = p.gicp.k != impl_->params.gicp.k || p.gicp.epsilon != impl_->params.gicp.epsilon;
  impl_->params = p;
  if (thermo_changed) impl_->thermo_ready = false;
  if (gicp_changed && impl_->covariances_estimated && impl_->covariances_ready) {
    impl_->target.covariances.clear();  // ours, made with the old k / epsilon
    impl_->covariances_ready = false;
  }
}

void Registration::setTarget(const PointCloud& target) {
  target.validate();
  if (target.size() < 6) throw RegistrationError("registration: the target cloud has fewer than 6 points");
  Impl& m = *impl_;
  m.target = target;
  m.has_target = true;
  m.tree3.reset();
  m.tree4.reset();
  m.normals_ready = false;
  m.thermo_ready = false;
  m.spacing_ready = false;
  m.covariances_ready = false;
  m.covariances_estimated = !target.hasCovariances();
  m.normals_k = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (auto& p : target.points) c += p.cast<double>();
  c /= double(target.size());
  double r2 = 0;
  for (auto& p : target.points) r2 += (p.cast<double>() - c).squaredNorm();
  m.centre = c;
  m.radius = std::max(1e-3, std::sqrt(r2 / double(target.size())));
}

Result Registration::align(const PointCloud& source, const Eigen::Matrix4d& init) { return impl_->align(source, init); }

Result registerClouds(const PointCloud& source, const PointCloud& target, const Params& params, const Eigen::Matrix4d& init) {
  Registration r(params);
  r.setTarget(target);
  return r.align(source, init);
}

}  // namespace rc::reg
