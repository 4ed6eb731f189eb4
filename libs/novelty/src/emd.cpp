#include <rc/novelty/emd.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace rc::novelty {
namespace {

struct Dsu {
  std::vector<int> p;
  explicit Dsu(int n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  int find(int x) { return p[x] == x ? x : p[x] = find(p[x]); }
  bool unite(int a, int b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    p[a] = b;
    return true;
  }
};

Eigen::Matrix3d sqrtPsd(const Eigen::Matrix3d& S) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

TransportResult solveTransport(const std::vector<double>& supply, const std::vector<double>& demand,
                               const Eigen::MatrixXd& cost) {
  const int m = int(supply.size()), n = int(demand.size());
  if (m == 0 || n == 0) throw NoveltyError("transport: empty supply or demand");
  if (cost.rows() != m || cost.cols() != n) throw NoveltyError("transport: cost matrix is not m x n");
  double sa = 0, sb = 0;
  for (double v : supply) {
    if (!(v >= 0) || !std::isfinite(v)) throw NoveltyError("transport: supplies must be finite and >= 0");
    sa += v;
  }
  for (double v : demand) {
    if (!(v >= 0) || !std::isfinite(v)) throw NoveltyError("transport: demands must be finite and >= 0");
    sb += v;
  }
  if (!cost.allFinite()) throw NoveltyError("transport: costs must be finite");
  if (std::abs(sa - sb) > 1e-9 * std::max({1.0, sa, sb}))
    throw NoveltyError("transport: unbalanced (supply " + std::to_string(sa) + ", demand " + std::to_string(sb) + ")");

  TransportResult res;
  res.flow = Eigen::MatrixXd::Zero(m, n);
  // Basis: cells (i, j); nodes 0..m-1 rows, m..m+n-1 columns.
  std::vector<std::pair<int, int>> basis;
  Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic> is_basic =
      Eigen::Matrix<bool, Eigen::Dynamic, Eigen::Dynamic>::Constant(m, n, false);
  {
    // Least-cost start: allocate along cells by increasing cost; each allocation exhausts a
    // row or a column, so the allocated cells form a forest.
    std::vector<int> order(size_t(m) * n);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](int x, int y) { return cost(x / n, x % n) < cost(y / n, y % n); });
    std::vector<double> a = supply, b = demand;
    // Scale-aware zero for the remaining amounts.
    const double eps = 1e-12 * std::max(1.0, sa);
    std::vector<bool> row_done(m, false), col_done(n, false);
    Dsu dsu(m + n);
    for (int c : order) {
      const int i = c / n, j = c % n;
      if (row_done[i] || col_done[j]) continue;
      const double f = std::min(a[i], b[j]);
      res.flow(i, j) = f;
      a[i] -= f, b[j] -= f;
      basis.push_back({i, j});
      is_basic(i, j) = true;
      dsu.unite(i, m + j);
      // Close exactly one line (the row when both run out), so the basis stays a forest that
      // the completion below can span.
      if (a[i] <= eps) row_done[i] = true;
      else col_done[j] = true;
      if (int(basis.size()) == m + n - 1) break;
    }
    // Complete to a spanning tree with zero-flow cells (Kruskal on cost).
    for (int c : order) {
      if (int(basis.size()) == m + n - 1) break;
      const int i = c / n, j = c % n;
      if (is_basic(i, j)) continue;
      if (dsu.unite(i, m + j)) {
        basis.push_back({i, j});
        is_basic(i, j) = true;
      }
    }
  }
  const int N = m + n;
  std::vector<double> u(m), v(n);
  std::vector<std::vector<int>> adj(N);  // node -> basis indices
  auto rebuildAdj = [&]() {
    for (auto& a : adj) a.clear();
    for (int e = 0; e < int(basis.size()); ++e) {
      adj[basis[e].first].push_back(e);
      adj[m + basis[e].second].push_back(e);
    }
  };
  const double scale = std::max(1.0, cost.cwiseAbs().maxCoeff());
  const double rc_tol = 1e-11 * scale;
  int degenerate_run = 0;
  std::vector<int> parent_edge(N), stack;
  std::vector<char> seen(N);
  const long max_pivots = 50L * (long(m) + n) * (long(m) + n) + 1000;  // safety net, never reached
  for (;;) {
    rebuildAdj();
    // Potentials from the tree: u_0 = 0.
    std::fill(seen.begin(), seen.end(), 0);
    stack.assign(1, 0);
    seen[0] = 1;
    u[0] = 0;
    while (!stack.empty()) {
      const int x = stack.back();
      stack.pop_back();
      for (int e : adj[x]) {
        const auto [i, j] = basis[e];
        const int y = x < m ? m + j : i;
        if (seen[y]) continue;
        seen[y] = 1;
        if (x < m) v[j] = cost(i, j) - u[i];
        else u[i] = cost(i, j) - v[j];
        stack.push_back(y);
      }
    }
    // Entering cell: most negative reduced cost (Dantzig), or the first negative one (Bland)
    // after a run of degenerate pivots.
    const bool bland = degenerate_run > 2 * N;
    int p = -1, q = -1;
    double best = -rc_tol;
    for (int i = 0; i < m && !(bland && p >= 0); ++i)
      for (int j = 0; j < n; ++j) {
        if (is_basic(i, j)) continue;
        const double r = cost(i, j) - u[i] - v[j];
        if (r < best) {
          best = r, p = i, q = j;
          if (bland) break;
        }
      }
    if (p < 0) {
      res.optimal = true;
      break;
    }
    if (res.pivots > max_pivots) throw NoveltyError("transport: pivot limit exceeded (cycling?)");
    // Tree path from row p to column q.
    std::fill(seen.begin(), seen.end(), 0);
    stack.assign(1, p);
    seen[p] = 1;
    parent_edge[p] = -1;
    while (!stack.empty()) {
      const int x = stack.back();
      stack.pop_back();
      if (x == m + q) break;
      for (int e : adj[x]) {
        const auto [i, j] = basis[e];
        const int y = x < m ? m + j : i;
        if (seen[y]) continue;
        seen[y] = 1;
        parent_edge[y] = e;
        stack.push_back(y);
      }
    }
    // Walk back from column q: the edges alternate -, +, - ... (the first and last are '-').
    std::vector<int> path;
    for (int x = m + q; x != p;) {
      const int e = parent_edge[x];
      path.push_back(e);
      x = (x >= m) ? basis[e].first : m + basis[e].second;
    }
    double theta = std::numeric_limits<double>::infinity();
    int leave = -1;
    for (size_t k = 0; k < path.size(); k += 2) {
      const auto [i, j] = basis[path[k]];
      const double f = res.flow(i, j);
      // Ties: the smallest cell index (Bland).
      if (f < theta || (f == theta && leave >= 0 &&
                        basis[path[k]].first * n + basis[path[k]].second <
                            basis[leave].first * n + basis[leave].second)) {
        theta = f, leave = path[k];
      }
    }
    for (size_t k = 0; k < path.size(); ++k) {
      const auto [i, j] = basis[path[k]];
      res.flow(i, j) += (k % 2 == 0) ? -theta : theta;
    }
    res.flow(p, q) = theta;
    const auto [li, lj] = basis[leave];
    res.flow(li, lj) = 0;
    is_basic(li, lj) = false;
    basis[leave] = {p, q};
    is_basic(p, q) = true;
    degenerate_run = theta <= 0 ? degenerate_run + 1 : 0;
    ++res.pivots;
  }
  res.flow = res.flow.cwiseMax(0.0);
  res.cost = (res.flow.array() * cost.array()).sum();
  return res;
}

double emd(const std::vector<double>& a, const std::vector<double>& b, const Eigen::MatrixXd& cost,
           Eigen::MatrixXd* flow) {
  const double sa = std::accumulate(a.begin(), a.end(), 0.0), sb = std::accumulate(b.begin(), b.end(), 0.0);
  const double tot = std::min(sa, sb);
  if (!(tot > 0)) throw NoveltyError("emd: a side has no mass");
  std::vector<double> aa = a, bb = b;
  Eigen::MatrixXd c = cost;
  const bool pad_b = sa > sb * (1 + 1e-12), pad_a = sb > sa * (1 + 1e-12);
  if (pad_b) {
    bb.push_back(sa - sb);
    c.conservativeResize(c.rows(), c.cols() + 1);
    c.col(c.cols() - 1).setZero();
  } else if (pad_a) {
    aa.push_back(sb - sa);
    c.conservativeResize(c.rows() + 1, c.cols());
    c.row(c.rows() - 1).setZero();
  } else {
    bb.back() += sa - sb;  // rounding only
  }
  const auto r = solveTransport(aa, bb, c);
  if (flow) *flow = r.flow.topLeftCorner(a.size(), b.size());
  return r.cost / tot;
}

double wasserstein2(const Gaussian& a, const Gaussian& b) {
  const Eigen::Matrix3d s1 = sqrtPsd(a.cov);
  const Eigen::Matrix3d cross = sqrtPsd(s1 * b.cov * s1);
  const double tr = a.cov.trace() + b.cov.trace() - 2.0 * cross.trace();
  return std::sqrt(std::max(0.0, (a.mean - b.mean).squaredNorm() + tr));
}

double hellinger(const Gaussian& a, const Gaussian& b) {
  const Eigen::Matrix3d S = 0.5 * (a.cov + b.cov);
  const Eigen::Vector3d d = a.mean - b.mean;
  const double ld = std::log(S.determinant());
  const double la = std::log(a.cov.determinant()), lb = std::log(b.cov.determinant());
  const double log_bc = 0.25 * (la + lb) - 0.5 * ld - 0.125 * d.dot(S.ldlt().solve(d));
  return std::sqrt(std::max(0.0, 1.0 - std::exp(log_bc)));
}

Eigen::MatrixXd groundDistances(const Mixture& a, const Mixture& b, GroundDistance d) {
  Eigen::MatrixXd c(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      c(i, j) = d == GroundDistance::Wasserstein2 ? wasserstein2(a.components[i], b.components[j])
                                                  : hellinger(a.components[i], b.components[j]);
  return c;
}

double mixtureEmd(const Mixture& a, const Mixture& b, GroundDistance d, Eigen::MatrixXd* flow) {
  std::vector<double> wa, wb;
  for (const auto& g : a.components) wa.push_back(g.weight);
  for (const auto& g : b.components) wb.push_back(g.weight);
  return emd(wa, wb, groundDistances(a, b, d), flow);
}

UnexplainedMass partialTransport(const std::vector<double>& a, const std::vector<double>& b,
                                 const Eigen::MatrixXd& cost, double lambda) {
  if (!(lambda > 0)) throw NoveltyError("partial transport: lambda must be > 0");
  const int m = int(a.size()), n = int(b.size());
  const double sa = std::accumulate(a.begin(), a.end(), 0.0), sb = std::accumulate(b.begin(), b.end(), 0.0);
  std::vector<double> aa = a, bb = b;
  aa.push_back(sb);  // dustbin source: supplies b's unmatched mass
  bb.push_back(sa);  // dustbin sink: takes a's unmatched mass
  Eigen::MatrixXd c(m + 1, n + 1);
  c.topLeftCorner(m, n) = cost;
  c.col(n).setConstant(lambda);
  c.row(m).setConstant(lambda);
  c(m, n) = 0;
  const auto r = solveTransport(aa, bb, c);
  UnexplainedMass u;
  u.flow = r.flow.topLeftCorner(m, n);
  u.a.resize(m);
  u.b.resize(n);
  for (int i = 0; i < m; ++i) u.a[i] = r.flow(i, n);
  for (int j = 0; j < n; ++j) u.b[j] = r.flow(m, j);
  u.cost = r.cost;
  return u;
}

}  // namespace rc::novelty
