#include <rc/novelty/detector.hpp>

#include <nanoflann.hpp>
#include "parallel.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>

namespace rc::novelty {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct CloudAdaptor {
  const std::vector<Eigen::Vector3d>& pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return pts[i][d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree3 = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                                    CloudAdaptor, 3, uint32_t>;

// Nearest neighbour with an upper bound on its squared distance: the search prunes every branch
// beyond it, and finds the same point as an unbounded search whenever that point is within it
// (ties aside: the first point found at the minimum wins in both).
struct BoundedNearest {
  double best;
  uint32_t index = std::numeric_limits<uint32_t>::max();
  explicit BoundedNearest(double bound2) : best(bound2) {}
  double worstDist() const { return best; }
  bool addPoint(double d2, uint32_t i) {
    if (d2 < best) best = d2, index = i;
    return true;
  }
  bool full() const { return index != std::numeric_limits<uint32_t>::max(); }
};

// RMS thickness (sqrt of the smallest eigenvalue) of the planar level-0 voxels: the noise.
double measureNoise(const VoxelLevel& L) {
  std::vector<double> t;
  for (size_t v = 0; v < L.size(); ++v) {
    if (L.count[v] < 6) continue;
    const Eigen::Vector3d& ev = L.eigenvalues[v];
    if (ev(1) <= 0) continue;
    if (ev(0) < 0.25 * ev(1)) t.push_back(std::sqrt(std::max(0.0, ev(0))));
  }
  if (t.size() < 10) return 0.25 * L.voxel_m;
  // RMS, not the median: the thickness varies with the incidence angle, and the variance of a
  // point is what the Mahalanobis test needs.
  double s2 = 0;
  for (double v : t) s2 += v * v;
  return std::sqrt(s2 / double(t.size()));
}

// Robust point-to-plane alignment of the current level-1 voxels onto the reference level-0 voxels
// (normals from their covariances). Returns T_reference_current (identity when it does not trust
// the result).
Eigen::Isometry3d refineAlignment(const VoxelPyramid& ref, const VoxelPyramid& cur, int iterations,
                                  double sigma) {
  const VoxelLevel& T = ref.levels[0];
  const VoxelLevel& S = cur.levels.size() > 1 ? cur.levels[1] : cur.levels[0];
  std::vector<Eigen::Vector3d> tp;
  std::vector<Eigen::Vector3d> tn;
  for (size_t v = 0; v < T.size(); ++v) {
    if (T.count[v] < 4) continue;
    if (T.eigenvalues[v](0) > 0.3 * T.eigenvalues[v](1)) continue;  // not planar
    tp.push_back(T.centroid[v]);
    tn.push_back(T.normal[v]);
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (tp.size() < 50 || S.size() < 50) return X;
  CloudAdaptor ad{tp};
  KdTree3 tree(3, ad, nanoflann::KDTreeSingleIndexAdaptorParams(12));
  tree.buildIndex();
  const double h = T.voxel_m;
  const size_t ns = S.size();
  double max_d = 4 * h;
  const double huber = std::max(2 * sigma, 0.3 * h);
  int inliers = 0;
  // Each source voxel's previous match: the transform changes little between iterations, so the
  // distance to it bounds the new nearest neighbour's (and max_d bounds it anyway: beyond, the
  // pair is rejected).
  std::vector<uint32_t> prev(ns, std::numeric_limits<uint32_t>::max());
  for (int it = 0; it < iterations; ++it) {
    constexpr size_t kB = 512;
    const size_t nb = (ns + kB - 1) / kB;
    std::vector<Eigen::Matrix<double, 6, 6>> Hs(nb);
    std::vector<Eigen::Matrix<double, 6, 1>> gs(nb);
    std::vector<int> cnt(nb);
    par::forEach(size_t(0), nb, [&](size_t b) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      int c = 0;
      for (size_t i = b * kB; i < std::min(ns, (b + 1) * kB); ++i) {
        const Eigen::Vector3d p = X * S.centroid[i];
        double bound = max_d * max_d;
        if (prev[i] != std::numeric_limits<uint32_t>::max()) bound = std::min(bound, (p - tp[prev[i]]).squaredNorm());
        // Slightly inflated, so that a neighbour exactly at the bound is still found.
        BoundedNearest rs(bound * (1 + 1e-9) + 1e-300);
        tree.findNeighbors(rs, p.data(), nanoflann::SearchParams(10));
        if (!rs.full()) continue;
        const uint32_t idx = rs.index;
        const double d2 = rs.best;
        prev[i] = idx;
        if (d2 > max_d * max_d) continue;
        const Eigen::Vector3d& n = tn[idx];
        const double r = n.dot(p - tp[idx]);
        const double w = S.mass[i] * (std::abs(r) <= huber ? 1.0 : huber / std::abs(r));
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = p.cross(n);
        J.tail<3>() = n;
        H += w * J * J.transpose();
        g += w * J * r;
        ++c;
      }
      Hs[b] = H, gs[b] = g, cnt[b] = c;
    });
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    inliers = 0;
    for (size_t b = 0; b < nb; ++b) H += Hs[b], g += gs[b], inliers += cnt[b];
    if (inliers < 30) return Eigen::Isometry3d::Identity();
    const Eigen::Matrix<double, 6, 1> d = -H.ldlt().solve(g);
    if (!d.allFinite()) return Eigen::Isometry3d::Identity();
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    const double ang = d.head<3>().norm();
    if (ang > 1e-12) D.linear() = Eigen::AngleAxisd(ang, d.head<3>() / ang).toRotationMatrix();
    D.translation() = d.tail<3>();
    X = D * X;
    max_d = std::max(1.5 * h, max_d * 0.7);
    if (d.norm() < 1e-6) break;
  }
  // Trust only a plausible residual correction with enough support.
  const double angle = Eigen::AngleAxisd(X.linear()).angle();
  if (inliers < int(0.3 * ns) || angle > 5.0 * M_PI / 180 || X.translation().norm() > 0.3)
    return Eigen::Isometry3d::Identity();
  return X;
}

// Components widened by s^2 I, prepared for Mahalanobis distances.
struct Widened {
  std::vector<Eigen::Matrix3d> Linv;
  std::vector<Eigen::Vector3d> mean;
};
Widened widen(const Mixture& m, double s2) {
  Widened w;
  for (const auto& g : m.components) {
    Eigen::Matrix3d S = g.cov;
    S.diagonal().array() += s2;
    Eigen::LLT<Eigen::Matrix3d> llt(S);
    w.Linv.push_back(Eigen::Matrix3d(llt.matrixL()).triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity()));
    w.mean.push_back(g.mean);
  }
  return w;
}
double minMahalanobis2(const Widened& w, const Eigen::Vector3d& x) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < w.mean.size(); ++j) best = std::min(best, (w.Linv[j] * (x - w.mean[j])).squaredNorm());
  return best;
}

// Euclidean clustering of voxels: centroids closer than `radius` join one cluster.
std::vector<std::vector<int>> clusterVoxels(const VoxelLevel& L, const std::vector<int>& voxels, double radius) {
  std::vector<int> parent(voxels.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  auto cell = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(int(std::floor(p.x() / radius)), int(std::floor(p.y() / radius)), int(std::floor(p.z() / radius)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (int64_t(c.x() + (1 << 20)) << 42) | (int64_t(c.y() + (1 << 20)) << 21) | int64_t(c.z() + (1 << 20));
  };
  std::unordered_map<int64_t, std::vector<int>> grid;
  for (size_t i = 0; i < voxels.size(); ++i) grid[key(cell(L.centroid[voxels[i]]))].push_back(int(i));
  for (size_t i = 0; i < voxels.size(); ++i) {
    const Eigen::Vector3d& p = L.centroid[voxels[i]];
    const Eigen::Vector3i c = cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid.end()) continue;
          for (int j : it->second)
            if (j > int(i) && (L.centroid[voxels[j]] - p).norm() <= radius) parent[find(j)] = find(int(i));
        }
  }
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < voxels.size(); ++i) groups[find(int(i))].push_back(voxels[i]);
  std::vector<std::vector<int>> out;
  for (auto& [r, g] : groups) out.push_back(std::move(g));
  return out;
}


// Level-0 voxels of one map as local planes: nearest-voxel point-to-plane distances with the
// voxel's own thickness as its noise (Euclidean distance for non-planar voxels).
struct PlaneIndex {
  std::vector<Eigen::Vector3d> c, n;
  std::vector<double> var;  // thickness^2 (planar) or -1 (not planar)
  std::unique_ptr<CloudAdaptor> ad;
  std::unique_ptr<KdTree3> tree;
  double h = 0;
  explicit PlaneIndex(const VoxelLevel& L) : c(L.centroid), h(L.voxel_m) {
    n.resize(c.size());
    var.resize(c.size());
    for (size_t v = 0; v < c.size(); ++v) {
      var[v] = -1;
      if (L.count[v] < 4) continue;
      if (L.eigenvalues[v](0) > 0.3 * L.eigenvalues[v](1)) continue;
      n[v] = L.normal[v];
      var[v] = std::max(0.0, L.eigenvalues[v](0));
    }
    ad = std::make_unique<CloudAdaptor>(CloudAdaptor{c});
    tree = std::make_unique<KdTree3>(3, *ad, nanoflann::KDTreeSingleIndexAdaptorParams(12));
    tree->buildIndex();
  }
  // Squared distance in noise units (sigma2: the other map's noise variance).
  double score2(const Eigen::Vector3d& p, double sigma2) const {
    uint32_t idx;
    double d2;
    nanoflann::KNNResultSet<double, uint32_t> rs(1);
    rs.init(&idx, &d2);
    tree->findNeighbors(rs, p.data(), nanoflann::SearchParams(10));
    if (rs.size() == 0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d d = p - c[idx];
    if (var[idx] >= 0) {
      const double dn = n[idx].dot(d);
      const double lat = std::sqrt(std::max(0.0, d.squaredNorm() - dn * dn));
      if (lat <= h) return dn * dn / (var[idx] + sigma2);
    }
    const double e = std::max(0.0, d.norm() - 0.5 * h);
    return e * e / sigma2;
  }
};

// What appeared in B relative to A. The mixture of A (K by BIC); B explained by A's components
// (frozen) plus new ones seeded where A explains B worst; partial EMD; the points of B owned by
// unexplained new components that lie beyond k sigma of both A's mixture and A's local planes.
struct OneWay {
  Mixture a_mix, b_mix;
  int frozen = 0;
  std::vector<double> unexplained_a, unexplained_b;
  double emd = 0, lambda = 0;
  int seeds = 0;
  std::vector<uint8_t> changed;   // per B point
  std::vector<int> changed_voxels;  // B level-0
  std::vector<std::pair<int, double>> bic_curve;
};

// b_points are taken to the common frame by Tb (the residual alignment; identity for the reference).
OneWay oneWay(const VoxelPyramid& A, const VoxelPyramid& B, const Points& b_points, const Eigen::Isometry3f* Tb,
              const PlaneIndex& a_planes, const DetectorConfig& cfg, double sigma, const PyramidFitSettings& gs) {
  OneWay ow;
  const double s2 = 2 * sigma * sigma;
  const double k = cfg.mahalanobis_k;
  const PyramidFit rf = fitPyramid(A, gs);
  ow.a_mix = rf.mixture;
  ow.bic_curve = rf.bic_curve;
  ow.frozen = int(rf.mixture.size());
  // Seeds: B's BIC-level voxels beyond 3 sigma of A's mixture, grouped by Euclidean clustering;
  // one Gaussian per group of at least 3 voxels (its mean and covariance), at most 24.
  const int lv = std::min<int>(bicLevel(B, gs), int(B.levels.size()) - 1);
  Mixture seeds;
  {
    const auto& L = B.levels[lv];
    const Widened w = widen(rf.mixture, s2 + std::pow(L.voxel_m, 2) / 12.0);
    std::vector<int> bad;
    // A fixed 3 sigma here, not the knob: seeding only proposes candidates (the per-point tests
    // decide), so it must not miss an object when the knob is raised.
    for (size_t v = 0; v < L.size(); ++v)
      if (minMahalanobis2(w, L.centroid[v]) > 9.0) bad.push_back(int(v));
    auto groups = clusterVoxels(L, bad, 1.8 * L.voxel_m);
    std::sort(groups.begin(), groups.end(), [](const auto& x, const auto& y) { return x.size() > y.size(); });
    double total = 0;
    for (double m : L.mass) total += m;
    for (const auto& g : groups) {
      if (g.size() < 3 || seeds.size() >= 24) continue;
      Gaussian G;
      double m = 0;
      Eigen::Vector3d s1 = Eigen::Vector3d::Zero();
      for (int v : g) m += L.mass[v], s1 += L.mass[v] * L.centroid[v];
      G.mean = s1 / m;
      G.cov = Eigen::Matrix3d::Zero();
      for (int v : g) G.cov += L.mass[v] * (L.centroid[v] - G.mean) * (L.centroid[v] - G.mean).transpose();
      G.cov /= m;
      G.cov.diagonal().array() += std::pow(L.voxel_m, 2) / 12.0;
      G.weight = m / total;
      seeds.components.push_back(G);
    }
  }
  ow.seeds = int(seeds.size());
  ow.b_mix = fitPyramidFrom(B, rf.mixture, seeds, gs).mixture;
  const Eigen::MatrixXd D = groundDistances(ow.a_mix, ow.b_mix, GroundDistance::Wasserstein2);
  {
    std::vector<double> wa, wb;
    for (const auto& g : ow.a_mix.components) wa.push_back(g.weight);
    for (const auto& g : ow.b_mix.components) wb.push_back(g.weight);
    ow.emd = emd(wa, wb, D);
  }
  // Masses: the weights times one common total (the voxel count of a surface depends on how the
  // grid cuts it, so the two maps' counts are not comparable; the weights are). Lambda: the
  // BIC level's voxel edge, so a pair is matched within two voxels (2-Wasserstein).
  const double mass = 0.5 * (A.totalMass() + B.totalMass());
  ow.a_mix.mass = ow.b_mix.mass = mass;
  ow.lambda = B.levels[lv].voxel_m;
  std::vector<double> ma, mb;
  for (const auto& g : ow.a_mix.components) ma.push_back(g.weight * mass);
  for (const auto& g : ow.b_mix.components) mb.push_back(g.weight * mass);
  const UnexplainedMass um = partialTransport(ma, mb, D, ow.lambda);
  ow.unexplained_a = um.a;
  ow.unexplained_b = um.b;
  // Segmentation.
  std::vector<bool> novel(ow.b_mix.size(), false);
  bool any = false;
  for (size_t j = ow.frozen; j < ow.b_mix.size(); ++j) {
    novel[j] = um.b[j] > 0.5 * mb[j] && um.b[j] > 2.0;
    any = any || novel[j];
  }
  ow.changed.assign(b_points.size(), 0);
  if (!any) return ow;
  const VoxelLevel& L0 = B.levels[0];
  const auto owner = assign(ow.b_mix, L0.centroid);
  const Widened wa = widen(ow.a_mix, s2);
  const auto& vstart = L0.point_start;
  const auto& vitems = L0.point_items;
  const double k2 = k * k;
  std::vector<uint8_t> vox_changed(L0.size(), 0);
  par::forRange(0, L0.size(), 64, [&](const auto& r) {
    for (size_t v = r.begin(); v != r.end(); ++v) {
      if (!novel[owner[v]]) continue;
      for (int q = vstart[v]; q < vstart[v + 1]; ++q) {
        const int i = vitems[q];
        const Eigen::Vector3d p = (Tb ? Eigen::Vector3f(*Tb * b_points[i]) : b_points[i]).cast<double>();
        if (minMahalanobis2(wa, p) > k2 && a_planes.score2(p, sigma * sigma) > k2) {
          ow.changed[i] = 1;
          vox_changed[v] = 1;
        }
      }
    }
  });
  for (size_t v = 0; v < L0.size(); ++v)
    if (vox_changed[v]) ow.changed_voxels.push_back(int(v));
  return ow;
}
}  // namespace

void DetectorConfig::validate() const {
  if (!(voxel_m > 0.001 && voxel_m < 10)) throw NoveltyError("config: voxel_m must be in (0.001, 10) m");
  if (levels < 2 || levels > 8) throw NoveltyError("config: levels must be in 2..8");
  if (!(mahalanobis_k > 0.5 && mahalanobis_k < 50)) throw NoveltyError("config: mahalanobis_k must be in (0.5, 50)");
  if (align_iterations < 0 || align_iterations > 100) throw NoveltyError("config: align_iterations must be in 0..100");
  support.validate();
}

void SupportSettings::validate() const {
  if (!(ring_m > 0 && ring_m < 10)) throw NoveltyError("support: ring_m must be in (0, 10) m");
  if (!(max_gap_m > 0 && max_gap_m < 10)) throw NoveltyError("support: max_gap_m must be in (0, 10) m");
  if (!(sigma_m > 0 && sigma_m < 1)) throw NoveltyError("support: sigma_m must be in (0, 1) m");
}

std::optional<SupportPlane> findSupportPlane(const Points& map, const std::vector<Eigen::Vector3d>& obj,
                                             const SupportSettings& s, const Eigen::Isometry3f* T_map) {
  s.validate();
  std::vector<Eigen::Vector3d> o;
  for (const auto& q : obj)
    if (q.allFinite()) o.push_back(q);
  if (o.empty()) throw NoveltyError("support: the object has no finite points");
  // The footprint: horizontal centre and radius (98 %), the lowest points (2 % height quantile).
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& q : o) c += q.head<2>();
  c /= double(o.size());
  std::vector<double> rad, z;
  for (const auto& q : o) rad.push_back((q.head<2>() - c).norm()), z.push_back(q.z());
  std::sort(rad.begin(), rad.end());
  std::sort(z.begin(), z.end());
  const double r_obj = rad[size_t(0.98 * double(rad.size() - 1))];
  const double z_low = z[size_t(0.02 * double(z.size() - 1))];
  const double reach = r_obj + s.ring_m;
  const double band = 3 * s.sigma_m;
  // Candidates: below the object's lowest points (and a band above them: the floor's own noise).
  std::vector<Eigen::Vector3d> cand;
  for (const auto& q0 : map) {
    if (!q0.allFinite()) continue;
    const Eigen::Vector3d q = (T_map ? Eigen::Vector3f(*T_map * q0) : q0).cast<double>();
    if (q.z() > z_low + band || q.z() < z_low - s.max_gap_m - band) continue;
    if ((q.head<2>() - c).norm() > reach) continue;
    cand.push_back(q);
  }
  if (cand.size() < 30) return std::nullopt;
  // The densest 1 cm height bin starts a horizontal plane.
  const double z0 = z_low - s.max_gap_m - band;
  const int nb = int(std::ceil((s.max_gap_m + 2 * band) / 0.01)) + 1;
  std::vector<int> hist(size_t(nb), 0);
  for (const auto& q : cand) ++hist[size_t(std::clamp(int((q.z() - z0) / 0.01), 0, nb - 1))];
  const int peak = int(std::max_element(hist.begin(), hist.end()) - hist.begin());
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = z0 + 0.01 * (peak + 0.5);
  size_t support = 0;
  for (int round = 0; round < 3; ++round) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    std::vector<const Eigen::Vector3d*> in;
    const double tol = round == 0 ? std::max(band, 0.01) : band;
    for (const auto& q : cand)
      if (std::abs(n.dot(q) - d) <= tol) in.push_back(&q), m += q;
    support = in.size();
    if (support < 30) return std::nullopt;
    m /= double(support);
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (const auto* q : in) C += (*q - m) * (*q - m).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    n = es.eigenvectors().col(0);
    if (n.z() < 0) n = -n;
    d = n.dot(m);
  }
  if (n.z() < std::cos(20.0 * M_PI / 180)) return std::nullopt;
  // The object's lowest points above the plane, under the footprint's centre.
  const double plane_z = (d - n.x() * c.x() - n.y() * c.y()) / n.z();
  const double gap = (z_low - plane_z) * n.z();
  if (gap > s.max_gap_m || gap < -band) return std::nullopt;
  SupportPlane pl;
  pl.normal = n;
  pl.offset_m = d;
  return pl;
}

namespace {

// Range images of a map from its viewpoints: per viewpoint and direction bin (azimuth x
// elevation), the farthest return of the map in that bin.
class SeenThrough {
 public:
  SeenThrough(const Points& map, const Eigen::Isometry3f* T_map, const Points& origins, const Eigen::Isometry3f* T_origins,
              double bin_deg)
      : bin_(bin_deg * M_PI / 180), naz_(int(std::ceil(2 * M_PI / bin_))), nel_(int(std::ceil(M_PI / bin_)) + 1) {
    for (const auto& o : origins) origins_.push_back(T_origins ? Eigen::Vector3f(*T_origins * o) : o);
    far_.assign(origins_.size() * size_t(naz_) * size_t(nel_), 0.0f);
    par::forEach(size_t(0), origins_.size(), [&](size_t k) {
      float* img = &far_[k * size_t(naz_) * size_t(nel_)];
      for (const auto& q0 : map) {
        if (!q0.allFinite()) continue;
        const Eigen::Vector3f q = T_map ? Eigen::Vector3f(*T_map * q0) : q0;
        const Eigen::Vector3f d = q - origins_[k];
        const float r = d.norm();
        if (!(r > 1e-3f)) continue;
        float& cell = img[index(d, r)];
        cell = std::max(cell, r);
      }
    });
  }
  // Some viewpoint has a return beyond p (by margin) within one bin of p's direction.
  bool seenThrough(const Eigen::Vector3f& p, double margin) const {
    for (size_t k = 0; k < origins_.size(); ++k) {
      const Eigen::Vector3f d = p - origins_[k];
      const float r = d.norm();
      if (!(r > 1e-3f)) continue;
      const int az = azBin(d), el = elBin(d, r);
      const float* img = &far_[k * size_t(naz_) * size_t(nel_)];
      for (int de = -1; de <= 1; ++de) {
        const int e = el + de;
        if (e < 0 || e >= nel_) continue;
        for (int da = -1; da <= 1; ++da)
          if (img[size_t(e) * naz_ + size_t((az + da + naz_) % naz_)] > r + margin) return true;
      }
    }
    return false;
  }

 private:
  int azBin(const Eigen::Vector3f& d) const {
    const double a = std::atan2(double(d.y()), double(d.x())) + M_PI;
    return std::min(naz_ - 1, int(a / bin_));
  }
  int elBin(const Eigen::Vector3f& d, float r) const {
    const double e = std::asin(std::clamp(double(d.z()) / r, -1.0, 1.0)) + M_PI / 2;
    return std::min(nel_ - 1, int(e / bin_));
  }
  size_t index(const Eigen::Vector3f& d, float r) const { return size_t(elBin(d, r)) * naz_ + size_t(azBin(d)); }
  double bin_;
  int naz_, nel_;
  Points origins_;
  std::vector<float> far_;
};

DetectionResult detectImpl(const Points& reference, const Points& current_in, const DetectorConfig& cfg,
                           const Viewpoints* views);

}  // namespace

DetectionResult detectNovelty(const Points& reference, const Points& current_in, const DetectorConfig& cfg) {
  return detectImpl(reference, current_in, cfg, nullptr);
}

DetectionResult detectNovelty(const Points& reference, const Points& current_in, const DetectorConfig& cfg,
                              const Viewpoints& views) {
  if (!(views.bin_deg > 0.05 && views.bin_deg <= 10)) throw NoveltyError("viewpoints: bin_deg must be in (0.05, 10]");
  if (!(views.margin_m >= 0 && views.margin_m < 10)) throw NoveltyError("viewpoints: margin_m must be in [0, 10) m");
  for (const auto* side : {&views.reference, &views.current})
    for (const auto& o : *side)
      if (!o.allFinite()) throw NoveltyError("viewpoints: a viewpoint is not finite");
  return detectImpl(reference, current_in, cfg, &views);
}

namespace {

DetectionResult detectImpl(const Points& reference, const Points& current_in, const DetectorConfig& cfg,
                           const Viewpoints* views) {
  const auto t0 = Clock::now();
  cfg.validate();
  auto finite = [](const Points& p) {
    size_t n = 0;
    for (const auto& q : p) n += q.allFinite();
    return n;
  };
  if (finite(reference) < 50) throw NoveltyError("reference: fewer than 50 finite points");
  if (finite(current_in) < 50) throw NoveltyError("current: fewer than 50 finite points");
  DetectionResult res;
  VoxelPyramid ref, cur;
  par::invoke([&] { ref = buildPyramid(reference, cfg.voxel_m, cfg.levels); },
                       [&] { cur = buildPyramid(current_in, cfg.voxel_m, cfg.levels); });
  const double t_pyr = since(t0);
  const double sig_r = measureNoise(ref.levels[0]), sig_c = measureNoise(cur.levels[0]);
  res.noise_sigma_m = std::max(sig_r, sig_c);
  const double sigma = res.noise_sigma_m;
  // Residual alignment; the current side is moved (voxels now, points where they are used) into
  // the reference frame. The reference's plane index does not depend on it: built meanwhile.
  std::unique_ptr<PlaneIndex> ref_planes;
  std::optional<Eigen::Isometry3f> Tcur;
  par::invoke([&] { ref_planes = std::make_unique<PlaneIndex>(ref.levels[0]); },
                       [&] {
                         if (cfg.refine_alignment && cfg.align_iterations > 0)
                           res.T_reference_current = refineAlignment(ref, cur, cfg.align_iterations, sigma);
                       });
  if (!res.T_reference_current.isApprox(Eigen::Isometry3d::Identity(), 1e-12)) {
    Tcur = res.T_reference_current.cast<float>();
    const Eigen::Matrix3d R = res.T_reference_current.linear();
    for (auto& L : cur.levels) {
      for (auto& c : L.centroid) c = res.T_reference_current * c;
      for (auto& C : L.covariance) C = R * C * R.transpose();
    }
    // The normals turn with the voxels (the eigenvalues do not change).
    for (auto& n : cur.levels[0].normal) n = R * n;
  }
  const double t_align = since(t0);
  const auto tm = Clock::now();
  PyramidFitSettings gs = cfg.gmm;
  gs.em.seed = cfg.seed;
  // The two directions are independent: appeared (current against the reference) and
  // disappeared (reference against the current).
  OneWay ap, dis;
  par::invoke(
      [&] { ap = oneWay(ref, cur, current_in, Tcur ? &*Tcur : nullptr, *ref_planes, cfg, sigma, gs); },
      [&] {
        if (!cfg.detect_disappeared) return;
        const PlaneIndex cur_planes(cur.levels[0]);
        dis = oneWay(cur, ref, reference, nullptr, cur_planes, cfg, sigma, gs);
      });
  res.reference_mixture = ap.a_mix;
  res.current_mixture = ap.b_mix;
  res.unexplained_reference = ap.unexplained_a;
  res.unexplained_current = ap.unexplained_b;
  res.emd = ap.emd;
  res.lambda_m = ap.lambda;
  res.changed_current = std::move(ap.changed);
  if (cfg.detect_disappeared) res.changed_reference = std::move(dis.changed);
  else res.changed_reference.assign(reference.size(), 0);
  // Visibility: changed only where the other map saw through the point.
  auto visible = [&](std::vector<uint8_t>& changed, std::vector<int>& changed_voxels, const VoxelPyramid& pyr, const Points& pts,
                     const Eigen::Isometry3f* T_pts, const Points& other, const Eigen::Isometry3f* T_other,
                     const Points& other_views) {
    if (other_views.empty()) return;
    const SeenThrough st(other, T_other, other_views, T_other, views->bin_deg);
    const double margin = std::max(views->margin_m, 3 * sigma);
    par::forEach(size_t(0), changed.size(), [&](size_t i) {
      if (changed[i] && !st.seenThrough(T_pts ? Eigen::Vector3f(*T_pts * pts[i]) : pts[i], margin)) changed[i] = 0;
    });
    const VoxelLevel& L = pyr.levels[0];
    std::vector<int> kept;
    for (int v : changed_voxels) {
      bool any = false;
      for (int q = L.point_start[v]; q < L.point_start[v + 1] && !any; ++q) any = changed[L.point_items[q]] != 0;
      if (any) kept.push_back(v);
    }
    changed_voxels = std::move(kept);
  };
  if (views) {
    visible(res.changed_current, ap.changed_voxels, cur, current_in, Tcur ? &*Tcur : nullptr, reference, nullptr, views->reference);
    if (cfg.detect_disappeared)
      visible(res.changed_reference, dis.changed_voxels, ref, reference, nullptr, current_in, Tcur ? &*Tcur : nullptr,
              views->current);
  }
  res.seconds_mixtures = since(tm);
  res.seconds_pyramids = t_pyr;
  res.seconds_alignment = t_align - t_pyr;
  // Objects: Euclidean clustering of the changed voxels (neighbours within two voxel edges);
  // groups smaller than (3 h0)^2 of surface are dropped (the sampling scale, not a knob).
  const double min_voxels = 9.0;
  auto objects = [&](const VoxelPyramid& pyr, const Points& pts, const Eigen::Isometry3f* T, const std::vector<int>& vox,
                     bool appeared, std::vector<uint8_t>& changed) {
    const VoxelLevel& L = pyr.levels[0];
    const auto& vstart = L.point_start;
    const auto& vitems = L.point_items;
    for (auto& cl : clusterVoxels(L, vox, 2.01 * cfg.voxel_m)) {
      if (double(cl.size()) < min_voxels) {
        for (int v : cl)
          for (int q = vstart[v]; q < vstart[v + 1]; ++q) changed[vitems[q]] = 0;
        continue;
      }
      NoveltyObject o;
      o.appeared = appeared;
      for (int v : cl)
        for (int q = vstart[v]; q < vstart[v + 1]; ++q) {
          const int i = vitems[q];
          if (!changed[i]) continue;
          o.indices.push_back(i);
          o.points.push_back(T ? Eigen::Vector3f(*T * pts[i]) : pts[i]);
          o.centroid += o.points.back().cast<double>();
        }
      if (o.points.empty()) continue;
      o.centroid /= double(o.points.size());
      std::sort(o.indices.begin(), o.indices.end());
      res.objects.push_back(std::move(o));
    }
  };
  objects(cur, current_in, Tcur ? &*Tcur : nullptr, ap.changed_voxels, true, res.changed_current);
  if (cfg.detect_disappeared) objects(ref, reference, nullptr, dis.changed_voxels, false, res.changed_reference);
  if (cfg.fit_superquadrics) {
    SuperquadricSettings ss;
    ss.noise_sigma_m = std::max(0.003, res.noise_sigma_m);
    SupportSettings sup = cfg.support;
    sup.sigma_m = std::max(0.003, res.noise_sigma_m);
    par::forEach(size_t(0), res.objects.size(), [&](size_t i) {
      auto& o = res.objects[i];
      if (o.points.size() < 30) return;
      std::vector<Eigen::Vector3d> p(o.points.size());
      for (size_t j = 0; j < p.size(); ++j) p[j] = o.points[j].cast<double>();
      // The plane it stands on, from its own map (the current one, moved into the reference frame,
      // for what appeared).
      std::optional<SupportPlane> plane;
      if (cfg.fit_on_support)
        plane = o.appeared ? findSupportPlane(current_in, p, sup, Tcur ? &*Tcur : nullptr) : findSupportPlane(reference, p, sup);
      o.shape = plane ? fitObjectShape(p, &*plane, ss) : fitObjectShape(p, nullptr, ss);
      o.has_shape = true;
    });
  }
  res.seconds = since(t0);
  return res;
}

}  // namespace

}  // namespace rc::novelty
