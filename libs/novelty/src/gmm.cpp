#include <rc/novelty/gmm.hpp>

#include "parallel.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <cstring>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

namespace rc::novelty {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;
constexpr size_t kBlock = 1024;  // fixed reduction blocks: results do not depend on threads

// A component prepared for density evaluation.
struct Prepared {
  Eigen::Matrix3d Linv;  // inverse of the Cholesky factor: |Linv (x - m)|^2 = Mahalanobis^2
  Eigen::Vector3d mean;
  double log_norm = 0;   // log weight - 0.5 (3 log 2pi + log det)
};

Prepared prepare(const Gaussian& g, bool with_weight) {
  Prepared p;
  Eigen::LLT<Eigen::Matrix3d> llt(g.cov);
  Eigen::Matrix3d L = llt.matrixL();
  if (llt.info() != Eigen::Success) {
    L = Eigen::Matrix3d::Identity() * std::sqrt(std::max(1e-12, g.cov.trace() / 3));
  }
  p.Linv = L.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  p.mean = g.mean;
  const double logdet = 2.0 * (std::log(L(0, 0)) + std::log(L(1, 1)) + std::log(L(2, 2)));
  p.log_norm = (with_weight ? std::log(std::max(g.weight, 1e-300)) : 0.0) - 0.5 * (3 * kLog2Pi + logdet);
  return p;
}

inline double logDens(const Prepared& p, const Eigen::Vector3d& x) {
  const Eigen::Vector3d d = p.Linv * (x - p.mean);
  return p.log_norm - 0.5 * d.squaredNorm();
}

struct Stats {
  std::vector<double> n;
  std::vector<Eigen::Vector3d> s1;
  std::vector<Eigen::Matrix3d> s2;
  double ll = 0;
  void reset(int k) {
    n.assign(k, 0.0);
    s1.assign(k, Eigen::Vector3d::Zero());
    s2.assign(k, Eigen::Matrix3d::Zero());
    ll = 0;
  }
};

// Component screening. For a point, the exact (double) log densities are needed only of the
// components within 30 nats of the best one (the rest have responsibilities below e^-30, which
// the E step treats as zero); those are found by a vectorised single-precision pass over all
// components, with a margin that bounds its rounding error, and only they are evaluated exactly.
// The exact values are computed exactly as before, so the results do not change by one bit.

// The points in single precision relative to an origin (their mean), structure of arrays.
struct FloatPoints {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::vector<float> x, y, z;
  double radius = 0;  // max |p - origin|
};
FloatPoints floatPoints(const std::vector<Eigen::Vector3d>& p) {
  FloatPoints f;
  for (const auto& q : p) f.origin += q;
  if (!p.empty()) f.origin /= double(p.size());
  f.x.resize(p.size()), f.y.resize(p.size()), f.z.resize(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d d = p[i] - f.origin;
    f.x[i] = float(d.x()), f.y[i] = float(d.y()), f.z[i] = float(d.z());
    f.radius = std::max(f.radius, d.norm());
  }
  return f;
}

// The components in single precision (padded to a multiple of 8 with empty ones).
struct Screen {
  int k = 0, kp = 0;
  std::vector<float> m0, m1, m2, l00, l10, l11, l20, l21, l22, ln;
  double ew = 0;      // bound on the error of a whitened coordinate
  double lnmax = 0;   // max |log_norm|
  bool usable = true; // false: screening cannot bound its error; evaluate everything
};
Screen makeScreen(const std::vector<Prepared>& P, const FloatPoints& f) {
  Screen s;
  s.k = int(P.size());
  s.kp = (s.k + 7) / 8 * 8;
  for (auto* v : {&s.m0, &s.m1, &s.m2, &s.l00, &s.l10, &s.l11, &s.l20, &s.l21, &s.l22}) v->assign(s.kp, 0.0f);
  s.ln.assign(s.kp, -std::numeric_limits<float>::infinity());
  double lmax = 0, rmax = f.radius;
  for (int j = 0; j < s.k; ++j) {
    const Prepared& p = P[j];
    const Eigen::Vector3d m = p.mean - f.origin;
    rmax = std::max(rmax, m.norm());
    lmax = std::max(lmax, p.Linv.norm());
    s.lnmax = std::max(s.lnmax, std::abs(p.log_norm));
    // Linv is lower triangular (the inverse of a Cholesky factor, or diagonal).
    if (p.Linv(0, 1) != 0 || p.Linv(0, 2) != 0 || p.Linv(1, 2) != 0) s.usable = false;
    s.m0[j] = float(m.x()), s.m1[j] = float(m.y()), s.m2[j] = float(m.z());
    s.l00[j] = float(p.Linv(0, 0)), s.l10[j] = float(p.Linv(1, 0)), s.l11[j] = float(p.Linv(1, 1));
    s.l20[j] = float(p.Linv(2, 0)), s.l21[j] = float(p.Linv(2, 1)), s.l22[j] = float(p.Linv(2, 2));
    s.ln[j] = float(p.log_norm);
  }
  // Each whitened coordinate sums at most three products of |Linv| and |x - m| <= 2 rmax, with
  // the inputs rounded to float and a few float operations: 1e-6 |Linv|_F rmax is a generous
  // bound (float epsilon 6e-8, about 8 roundings, sqrt 3).
  s.ew = 1e-6 * lmax * std::max(rmax, 1e-3);
  if (!std::isfinite(s.ew) || !std::isfinite(s.lnmax)) s.usable = false;
  return s;
}

// Single-precision log densities of all components at (x, y, z) into out[0 .. kp); returns their
// maximum.
__attribute__((always_inline)) inline float screenLogDens(const Screen& s, float x, float y, float z, float* out) {
  const float* m0 = s.m0.data();
  const float* m1 = s.m1.data();
  const float* m2 = s.m2.data();
  const float* l00 = s.l00.data();
  const float* l10 = s.l10.data();
  const float* l11 = s.l11.data();
  const float* l20 = s.l20.data();
  const float* l21 = s.l21.data();
  const float* l22 = s.l22.data();
  const float* ln = s.ln.data();
  const int kp = s.kp;
  float mx = -std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : mx)
  for (int j = 0; j < kp; ++j) {
    const float dx = x - m0[j], dy = y - m1[j], dz = z - m2[j];
    const float a = l00[j] * dx;
    const float b = l10[j] * dx + l11[j] * dy;
    const float c = l20[j] * dx + l21[j] * dy + l22[j] * dz;
    const float v = ln[j] - 0.5f * (a * a + b * b + c * c);
    out[j] = v;
    mx = v > mx ? v : mx;
  }
  return mx;
}

// Indices j < kp with v[j] >= thr, ascending, into out; returns their count. `flag` is scratch of
// kp bytes (kp a multiple of 8).
__attribute__((always_inline)) inline int above(const float* v, int kp, float thr, uint8_t* flag, int* out) {
#pragma omp simd
  for (int j = 0; j < kp; ++j) flag[j] = v[j] >= thr ? 1 : 0;
  int n = 0;
  for (int j0 = 0; j0 < kp; j0 += 8) {
    uint64_t word;
    std::memcpy(&word, flag + j0, 8);
    if (word == 0) continue;
    // Eight 0/1 bytes to eight bits (bit b = byte b), then the set bits in order.
    unsigned bits = unsigned((word * 0x0102040810204080ULL) >> 56);
    while (bits) {
      out[n++] = j0 + __builtin_ctz(bits);
      bits &= bits - 1;
    }
  }
  return n;
}

// The components whose exact log density can be within `window` nats of the exact maximum at
// point i (ascending). `lpf` and `flag` are scratch of s.kp floats and bytes, `out` of s.kp ints.
// Returns their count. Cloned for AVX2 where the CPU has it (the same IEEE operations either way:
// without -ffp-contract the clone does not fuse, and max and comparisons are exact).
// (Not under ThreadSanitizer: the loader would run the clone's resolver before libtsan is
// initialised, which crashes the process at start-up.)
#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define RC_GMM_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define RC_GMM_CLONES
#endif
RC_GMM_CLONES int candidates(const Screen& s, const FloatPoints& f, size_t i, double window, float* lpf, uint8_t* flag,
                             int* out) {
  if (s.usable) {
    const float mx = screenLogDens(s, f.x[i], f.y[i], f.z[i], lpf);
    if (std::isfinite(mx)) {
      // Error bound of one float log density whose exact value is within window + 1 of the
      // maximum: |d| ew + 1.5 ew^2 from the whitened coordinates (d^2 <= 2 (|lp| + |ln|)),
      // 1e-7 (d^2 + |ln| + |lp|) from the float arithmetic. The maximum and a candidate are both
      // off by at most that, hence twice it.
      const double v = std::abs(double(mx)) + window + 1 + s.lnmax;
      const double d2 = 2 * (v + s.lnmax);
      const double eps = std::sqrt(d2) * s.ew + 1.5 * s.ew * s.ew + 1e-7 * (d2 + v + s.lnmax);
      if (eps < 0.5) {
        // Padding components are -inf, below any finite threshold.
        const float thr = float(double(mx) - window - 2 * eps - 1e-3);
        return above(lpf, s.kp, thr, flag, out);
      }
    }
  }
  for (int j = 0; j < s.k; ++j) out[j] = j;
  return s.k;
}

// One E step with accumulated sufficient statistics (moments about each component's current
// mean, for accuracy). Returns the weighted log-likelihood.
double eStep(const std::vector<Eigen::Vector3d>& x, const FloatPoints& f, const std::vector<double>& w,
             const std::vector<Prepared>& P, Stats& total) {
  const int k = int(P.size());
  const size_t nb = (x.size() + kBlock - 1) / kBlock;
  const Screen scr = makeScreen(P, f);
  std::vector<Stats> blocks(nb);
  par::forEach(size_t(0), nb, [&](size_t b) {
    Stats& st = blocks[b];
    st.reset(k);
    std::vector<double> lp(k);
    std::vector<float> lpf(scr.kp);
    std::vector<uint8_t> flag(scr.kp);
    std::vector<int> cand(scr.kp);
    const size_t end = std::min(x.size(), (b + 1) * kBlock);
    for (size_t i = b * kBlock; i < end; ++i) {
      const int nc = candidates(scr, f, i, 30.0, lpf.data(), flag.data(), cand.data());
      double mx = -std::numeric_limits<double>::infinity();
      for (int c = 0; c < nc; ++c) {
        const int j = cand[c];
        lp[j] = logDens(P[j], x[i]);
        mx = std::max(mx, lp[j]);
      }
      // Terms below e^-30 of the largest are zero for every purpose here; skipping them also
      // avoids exp's slow underflow path.
      double sum = 0;
      for (int c = 0; c < nc; ++c) {
        const int j = cand[c];
        const double d = lp[j] - mx;
        sum += (lp[j] = d > -30.0 ? std::exp(d) : 0.0);
      }
      const double wi = w.empty() ? 1.0 : w[i];
      st.ll += wi * (sum == 1.0 ? mx : mx + std::log(sum));  // one term: log 1 = 0 exactly
      const double inv = wi / sum;
      for (int c = 0; c < nc; ++c) {
        const int j = cand[c];
        const double r = lp[j] * inv;
        if (r < 1e-12) continue;
        // st.s1 += r d, st.s2 += (r d) d^T, element by element (Eigen's expression went through
        // a stack temporary that stalled store forwarding; the same products and sums).
        const double d0 = x[i].x() - P[j].mean.x(), d1 = x[i].y() - P[j].mean.y(), d2 = x[i].z() - P[j].mean.z();
        const double t0 = r * d0, t1 = r * d1, t2 = r * d2;
        st.n[j] += r;
        double* s1 = st.s1[j].data();
        s1[0] += t0, s1[1] += t1, s1[2] += t2;
        double* s2 = st.s2[j].data();  // column-major: s2[k + 3 l] = (k, l)
        s2[0] += t0 * d0, s2[1] += t1 * d0, s2[2] += t2 * d0;
        s2[3] += t0 * d1, s2[4] += t1 * d1, s2[5] += t2 * d1;
        s2[6] += t0 * d2, s2[7] += t1 * d2, s2[8] += t2 * d2;
      }
    }
  });
  total.reset(k);
  for (const auto& st : blocks) {
    for (int j = 0; j < k; ++j) {
      total.n[j] += st.n[j];
      total.s1[j] += st.s1[j];
      total.s2[j] += st.s2[j];
    }
    total.ll += st.ll;
  }
  return total.ll;
}

// M step; drops components with almost no mass. Returns false if none is left.
bool mStep(const Stats& st, const std::vector<Prepared>& P, double min_var, Mixture& m, int frozen) {
  double total = std::accumulate(st.n.begin(), st.n.end(), 0.0);
  std::vector<Gaussian> out;
  for (size_t j = 0; j < st.n.size(); ++j) {
    if (int(j) < frozen) {
      Gaussian g = m.components[j];
      g.weight = std::max(st.n[j], 1e-12 * total);
      out.push_back(g);
      continue;
    }
    if (st.n[j] < 1e-3 * total / double(st.n.size()) || st.n[j] < 1e-6) continue;
    Gaussian g;
    const Eigen::Vector3d dm = st.s1[j] / st.n[j];
    g.mean = P[j].mean + dm;
    g.cov = st.s2[j] / st.n[j] - dm * dm.transpose();
    g.cov = 0.5 * (g.cov + g.cov.transpose()).eval();
    g.cov.diagonal().array() += min_var;
    g.weight = st.n[j];
    out.push_back(g);
  }
  double s = 0;
  for (auto& g : out) s += g.weight;
  for (auto& g : out) g.weight /= s;
  m.components = std::move(out);
  return !m.components.empty();
}

std::vector<Prepared> prepareAll(const Mixture& m) {
  std::vector<Prepared> P(m.size());
  for (size_t j = 0; j < m.size(); ++j) P[j] = prepare(m.components[j], true);
  return P;
}

// Runs EM in place; returns (log-likelihood, iterations).
// Without `final_ll` the returned log-likelihood is that of the last E step (of the parameters
// before the last M step), which saves an E step where the caller does not use it.
std::pair<double, int> runEm(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w,
                             Mixture& m, int iterations, double tol, double min_var, int frozen = 0,
                             bool final_ll = true) {
  double wsum = w.empty() ? double(x.size()) : std::accumulate(w.begin(), w.end(), 0.0);
  double prev = -std::numeric_limits<double>::infinity(), ll = prev;
  int it = 0;
  Stats st;
  const FloatPoints f = floatPoints(x);
  for (; it < iterations; ++it) {
    const auto P = prepareAll(m);
    ll = eStep(x, f, w, P, st);
    if (!mStep(st, P, min_var, m, frozen)) throw NoveltyError("EM: every component lost its mass");
    if (std::abs(ll - prev) <= tol * std::abs(ll) + 1e-12 * wsum) {
      ++it;
      break;
    }
    prev = ll;
  }
  if (!final_ll) return {ll, it};
  // Final likelihood of the returned parameters.
  const auto P = prepareAll(m);
  ll = eStep(x, f, w, P, st);
  return {ll, it};
}

Mixture kmeansppInit(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w, int k,
                     uint64_t seed, double min_var) {
  std::mt19937_64 rng(seed);
  const size_t n = x.size();
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector3d> centres;
  auto pick = [&](const std::vector<double>& weights) {
    double total = 0;
    for (size_t i = 0; i < n; ++i) total += weights[i];
    std::uniform_real_distribution<double> u(0.0, total);
    double r = u(rng), acc = 0;
    for (size_t i = 0; i < n; ++i) {
      acc += weights[i];
      if (acc >= r) return i;
    }
    return n - 1;
  };
  std::vector<double> wt(n);
  for (size_t i = 0; i < n; ++i) wt[i] = w.empty() ? 1.0 : w[i];
  centres.push_back(x[pick(wt)]);
  while (int(centres.size()) < k) {
    std::vector<double> pw(n);
    for (size_t i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], (x[i] - centres.back()).squaredNorm());
      pw[i] = wt[i] * d2[i];
    }
    centres.push_back(x[pick(pw)]);
  }
  // Three Lloyd iterations, then Gaussians from the hard partition.
  std::vector<int> lab(n, 0);
  for (int it = 0; it < 4; ++it) {
    par::forEach(size_t(0), n, [&](size_t i) {
      double best = std::numeric_limits<double>::infinity();
      for (int j = 0; j < k; ++j) {
        const double d = (x[i] - centres[j]).squaredNorm();
        if (d < best) best = d, lab[i] = j;
      }
    });
    if (it == 3) break;
    std::vector<Eigen::Vector3d> s(k, Eigen::Vector3d::Zero());
    std::vector<double> c(k, 0.0);
    for (size_t i = 0; i < n; ++i) s[lab[i]] += wt[i] * x[i], c[lab[i]] += wt[i];
    for (int j = 0; j < k; ++j)
      if (c[j] > 0) centres[j] = s[j] / c[j];
  }
  Mixture m;
  std::vector<double> c(k, 0.0);
  std::vector<Eigen::Vector3d> s(k, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> ss(k, Eigen::Matrix3d::Zero());
  for (size_t i = 0; i < n; ++i) {
    const int j = lab[i];
    const Eigen::Vector3d d = x[i] - centres[j];
    c[j] += wt[i], s[j] += wt[i] * d, ss[j] += wt[i] * d * d.transpose();
  }
  double total = std::accumulate(c.begin(), c.end(), 0.0);
  for (int j = 0; j < k; ++j) {
    if (c[j] <= 0) continue;
    Gaussian g;
    const Eigen::Vector3d dm = s[j] / c[j];
    g.mean = centres[j] + dm;
    g.cov = ss[j] / c[j] - dm * dm.transpose();
    g.cov.diagonal().array() += std::max(min_var, 1e-4);
    g.weight = c[j] / total;
    m.components.push_back(g);
  }
  return m;
}

// Weights normalised to sum to the number of points (so BIC's n is the number of voxels).
std::vector<double> levelWeights(const VoxelLevel& L) {
  std::vector<double> w = L.mass;
  const double s = std::accumulate(w.begin(), w.end(), 0.0);
  for (auto& v : w) v *= double(w.size()) / s;
  return w;
}

}  // namespace

double logGaussian(const Gaussian& g, const Eigen::Vector3d& x) { return logDens(prepare(g, false), x); }

double mixtureLogDensity(const Mixture& m, const Eigen::Vector3d& x) {
  double mx = -std::numeric_limits<double>::infinity();
  std::vector<double> lp(m.size());
  for (size_t j = 0; j < m.size(); ++j) {
    lp[j] = logDens(prepare(m.components[j], true), x);
    mx = std::max(mx, lp[j]);
  }
  double s = 0;
  for (double v : lp) s += std::exp(v - mx);
  return mx + std::log(s);
}

EmResult fitEm(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w, int k,
               const Mixture* init, const EmSettings& s) {
  if (!w.empty() && w.size() != x.size()) throw NoveltyError("EM: weights and points differ in length");
  for (double v : w)
    if (!(v > 0) || !std::isfinite(v)) throw NoveltyError("EM: weights must be finite and > 0");
  for (const auto& p : x)
    if (!p.allFinite()) throw NoveltyError("EM: non-finite point");
  EmResult r;
  if (init && !init->components.empty()) {
    r.mixture = *init;
  } else {
    if (k < 1) throw NoveltyError("EM: k must be >= 1");
    if (x.size() < size_t(2 * k)) throw NoveltyError("EM: fewer than 2 k points");
    r.mixture = kmeansppInit(x, w, k, s.seed, s.min_variance);
  }
  const auto [ll, it] = runEm(x, w, r.mixture, s.max_iterations, s.tolerance, s.min_variance);
  const double n = w.empty() ? double(x.size()) : std::accumulate(w.begin(), w.end(), 0.0);
  r.log_likelihood = ll;
  r.iterations = it;
  const double p = 10.0 * double(r.mixture.size()) - 1.0;
  r.bic = -2.0 * ll + p * std::log(std::max(2.0, n));
  return r;
}

std::vector<int> assign(const Mixture& m, const std::vector<Eigen::Vector3d>& x) {
  const auto P = prepareAll(m);
  const FloatPoints f = floatPoints(x);
  const Screen scr = makeScreen(P, f);
  std::vector<int> out(x.size(), -1);
  par::forRange(0, x.size(), 512, [&](const auto& r) {
    std::vector<float> lpf(scr.kp);
    std::vector<uint8_t> flag(scr.kp);
    std::vector<int> cand(scr.kp);
    for (size_t i = r.begin(); i != r.end(); ++i) {
      // Only the components that can be the exact maximum.
      const int nc = candidates(scr, f, i, 0.0, lpf.data(), flag.data(), cand.data());
      double best = -std::numeric_limits<double>::infinity();
      for (int c = 0; c < nc; ++c) {
        const int j = cand[c];
        const double v = logDens(P[j], x[i]);
        if (v > best) best = v, out[i] = j;
      }
    }
  });
  return out;
}

namespace {
int bicLevelOf(const VoxelPyramid& pyr, int max_points) {
  int lv = int(pyr.levels.size()) - 1;
  while (lv > 0 && int(pyr.levels[lv - 1].size()) <= max_points) --lv;
  return lv;
}

void refineDown(const VoxelPyramid& pyr, int from_level, const PyramidFitSettings& s, Mixture& m) {
  for (int lv = from_level - 1; lv >= s.refine_down_to_level; --lv) {
    const auto& L = pyr.levels[lv];
    const auto w = levelWeights(L);
    runEm(L.centroid, w, m, s.refine_iterations, s.em.tolerance, s.em.min_variance, 0, false);
  }
}
}  // namespace

PyramidFit fitPyramid(const VoxelPyramid& pyr, const PyramidFitSettings& s) {
  if (pyr.levels.empty() || pyr.levels[0].size() < 10) throw NoveltyError("mixture: too few voxels");
  PyramidFit out;
  out.bic_level = bicLevelOf(pyr, s.bic_level_max_points);
  const auto& L = pyr.levels[out.bic_level];
  const auto w = levelWeights(L);
  std::vector<int> ks;
  for (int k : s.candidate_k)
    if (k >= 1 && L.size() >= size_t(10 * k)) ks.push_back(k);
  if (ks.empty()) ks.push_back(std::max(1, int(L.size() / 10)));
  // Candidates in pairs, in parallel; stop once BIC has risen twice in a row.
  std::vector<EmResult> fits(ks.size());
  int best = -1, rises = 0;
  for (size_t i = 0; i < ks.size() && rises < 2; i += 2) {
    const size_t hi = std::min(ks.size(), i + 2);
    par::forEach(i, hi, [&](size_t c) {
      EmSettings e = s.em;
      e.seed = s.em.seed * 1000003ULL + uint64_t(ks[c]);
      fits[c] = fitEm(L.centroid, w, ks[c], nullptr, e);
    });
    for (size_t c = i; c < hi; ++c) {
      out.bic_curve.push_back({ks[c], fits[c].bic});
      if (best < 0 || fits[c].bic < fits[best].bic) {
        best = int(c);
        rises = 0;
      } else {
        ++rises;
      }
    }
  }
  out.mixture = fits[best].mixture;
  out.chosen_k = int(out.mixture.size());
  refineDown(pyr, out.bic_level, s, out.mixture);
  out.mixture.mass = pyr.totalMass();
  return out;
}

int bicLevel(const VoxelPyramid& pyr, const PyramidFitSettings& s) { return bicLevelOf(pyr, s.bic_level_max_points); }

PyramidFit fitPyramidFrom(const VoxelPyramid& pyr, const Mixture& start, const Mixture& seeds,
                          const PyramidFitSettings& s) {
  if (pyr.levels.empty() || pyr.levels[0].size() < 10) throw NoveltyError("mixture: too few voxels");
  PyramidFit out;
  out.bic_level = bicLevelOf(pyr, s.bic_level_max_points);
  Mixture m = start;
  double ws = 0;
  for (const auto& g : seeds.components) ws += g.weight;
  ws = std::min(ws, 0.5);
  for (auto& g : m.components) g.weight *= (1 - ws);
  for (const auto& g : seeds.components) m.components.push_back(g);
  // The start's components keep their means and covariances (only their weights follow the new
  // data), so an unchanged surface is the very same Gaussian in both mixtures.
  const int frozen = int(start.size());
  for (int lv = out.bic_level; lv >= s.refine_down_to_level; --lv) {
    const auto& Ll = pyr.levels[lv];
    runEm(Ll.centroid, levelWeights(Ll), m, lv == out.bic_level ? s.em.max_iterations : s.refine_iterations,
          s.em.tolerance, s.em.min_variance, frozen, false);
  }
  out.chosen_k = int(m.size());
  m.mass = pyr.totalMass();
  out.mixture = std::move(m);
  return out;
}

}  // namespace rc::novelty
