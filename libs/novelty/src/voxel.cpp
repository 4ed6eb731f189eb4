#include <rc/novelty/voxel.hpp>

#include "parallel.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <climits>
#include <cstdint>
#include <cmath>
#include <limits>
#include <memory>

namespace rc::novelty {
namespace {

// Voxel grouping: the integer cell of each item, its key compacted to the bounding box of the
// occupied cells ((x, y, z) lexicographic, so the voxel order is that of the cells), then a stable
// sort by key. The key and the item index are packed into one 64-bit word when they fit (always,
// for rooms and buildings at centimetre voxels), sorted by an LSD radix sort over fixed chunks:
// linear, and the same result for any thread count. Otherwise (huge extents) a comparison sort of
// (key, item) pairs, which gives the same order.

constexpr double kLim = 1 << 20;  // cells beyond +-2^20 voxels are invalid

struct Cell {
  int32_t x, y, z;
  bool ok;
};

inline Cell cellOf(double x, double y, double z, double inv_h) {
  const double fx = std::floor(x * inv_h), fy = std::floor(y * inv_h), fz = std::floor(z * inv_h);
  // NaN fails the comparisons, so non-finite points are invalid too.
  if (!(std::abs(fx) < kLim && std::abs(fy) < kLim && std::abs(fz) < kLim)) return {0, 0, 0, false};
  return {int32_t(fx), int32_t(fy), int32_t(fz), true};
}

int bitsFor(uint64_t range) {  // bits to hold 0..range
  int b = 0;
  while (b < 64 && (range >> b) != 0) ++b;
  return b;
}

constexpr size_t kChunk = 1 << 16;  // fixed work unit of the parallel passes

struct Grouping {
  std::vector<int> items;      // valid items, grouped by voxel (voxel order, ascending within)
  std::vector<size_t> starts;  // voxel v: items[starts[v] .. starts[v+1])
};

// Scratch for the radix sort, kept per thread between calls: a fresh buffer of this size costs a
// page fault per 4 KiB page on first touch (mmap'd by glibc), more than the sort itself.
struct Scratch {
  std::unique_ptr<uint64_t[]> a, b;
  size_t cap = 0;
  void ensure(size_t n) {
    if (n <= cap) return;
    a.reset(new uint64_t[n]);  // uninitialised on purpose
    b.reset(new uint64_t[n]);
    cap = n;
  }
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

// Stable LSD radix sort of a[0..n) on bits [lo, lo + nbits); `tmp` is scratch of n. Returns the
// buffer that holds the result (a or tmp).
uint64_t* radixSort(uint64_t* a, uint64_t* tmp, size_t n, int lo, int nbits) {
  if (nbits <= 0 || n < 2) return a;
  const int passes = (nbits + 10) / 11;
  const int digit = (nbits + passes - 1) / passes;
  const size_t radix = size_t(1) << digit;
  const size_t nchunks = (n + kChunk - 1) / kChunk;
  std::vector<size_t> hist(nchunks * radix);
  for (int p = 0; p < passes; ++p) {
    const int shift = lo + p * digit;
    const uint64_t mask = radix - 1;
    par::forEach(size_t(0), nchunks, [&](size_t c) {
      size_t* h = &hist[c * radix];
      std::fill(h, h + radix, 0);
      const size_t end = std::min(n, (c + 1) * kChunk);
      for (size_t i = c * kChunk; i < end; ++i) ++h[(a[i] >> shift) & mask];
    });
    // Offsets: digit-major, chunk-minor (stability).
    size_t acc = 0;
    bool trivial = false;
    for (size_t d = 0; d < radix; ++d) {
      size_t col = 0;
      for (size_t c = 0; c < nchunks; ++c) {
        const size_t v = hist[c * radix + d];
        hist[c * radix + d] = acc;
        acc += v;
        col += v;
      }
      if (col == n) trivial = true;  // every key has this digit: the pass is the identity
    }
    if (trivial) continue;
    par::forEach(size_t(0), nchunks, [&](size_t c) {
      size_t* h = &hist[c * radix];
      const size_t end = std::min(n, (c + 1) * kChunk);
      for (size_t i = c * kChunk; i < end; ++i) tmp[h[(a[i] >> shift) & mask]++] = a[i];
    });
    std::swap(a, tmp);
  }
  return a;
}

// Groups items 0..n-1 by the cell cellOf(pos(i)) returns. `pos(i)` gives an item's (x, y, z).
template <class Pos>
Grouping groupByCell(size_t n, double inv_h, const Pos& pos) {
  Grouping g;
  const size_t nchunks = std::max<size_t>(1, (n + kChunk - 1) / kChunk);
  struct Box {
    int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
    size_t valid = 0;
  };
  std::vector<Box> boxes(nchunks);
  par::forEach(size_t(0), nchunks, [&](size_t c) {
    Box& b = boxes[c];
    const size_t end = std::min(n, (c + 1) * kChunk);
    for (size_t i = c * kChunk; i < end; ++i) {
      const auto p = pos(i);
      const Cell q = cellOf(p[0], p[1], p[2], inv_h);
      if (!q.ok) continue;
      ++b.valid;
      b.lo[0] = std::min(b.lo[0], q.x), b.hi[0] = std::max(b.hi[0], q.x);
      b.lo[1] = std::min(b.lo[1], q.y), b.hi[1] = std::max(b.hi[1], q.y);
      b.lo[2] = std::min(b.lo[2], q.z), b.hi[2] = std::max(b.hi[2], q.z);
    }
  });
  Box all;
  std::vector<size_t> offset(nchunks + 1, 0);
  for (size_t c = 0; c < nchunks; ++c) {
    for (int d = 0; d < 3; ++d) all.lo[d] = std::min(all.lo[d], boxes[c].lo[d]), all.hi[d] = std::max(all.hi[d], boxes[c].hi[d]);
    offset[c + 1] = offset[c] + boxes[c].valid;
  }
  const size_t nvalid = offset[nchunks];
  if (nvalid == 0) {
    g.starts.push_back(0);
    return g;
  }
  int bits[3];
  for (int d = 0; d < 3; ++d) bits[d] = bitsFor(uint64_t(int64_t(all.hi[d]) - all.lo[d]));
  const int kbits = bits[0] + bits[1] + bits[2];
  const int ibits = bitsFor(n > 0 ? uint64_t(n - 1) : 0);
  auto keyOf = [&](const Cell& q) {
    return (uint64_t(int64_t(q.x) - all.lo[0]) << (bits[1] + bits[2])) |
           (uint64_t(int64_t(q.y) - all.lo[1]) << bits[2]) | uint64_t(int64_t(q.z) - all.lo[2]);
  };
  g.items.resize(nvalid);
  g.starts.clear();
  if (kbits + ibits <= 64) {
    Scratch& sc = scratch();
    sc.ensure(nvalid);
    uint64_t* keys = sc.a.get();
    par::forEach(size_t(0), nchunks, [&](size_t c) {
      size_t o = offset[c];
      const size_t end = std::min(n, (c + 1) * kChunk);
      for (size_t i = c * kChunk; i < end; ++i) {
        const auto p = pos(i);
        const Cell q = cellOf(p[0], p[1], p[2], inv_h);
        if (q.ok) keys[o++] = (keyOf(q) << ibits) | uint64_t(i);
      }
    });
    keys = radixSort(keys, sc.b.get(), nvalid, ibits, kbits);
    const uint64_t imask = ibits >= 64 ? ~uint64_t(0) : (uint64_t(1) << ibits) - 1;
    // Items and run starts, per chunk, concatenated in order.
    const size_t vchunks = (nvalid + kChunk - 1) / kChunk;
    std::vector<std::vector<size_t>> runs(vchunks);
    par::forEach(size_t(0), vchunks, [&](size_t c) {
      const size_t end = std::min(nvalid, (c + 1) * kChunk);
      for (size_t i = c * kChunk; i < end; ++i) {
        g.items[i] = int(keys[i] & imask);
        if (i == 0 || (keys[i] >> ibits) != (keys[i - 1] >> ibits)) runs[c].push_back(i);
      }
    });
    size_t nruns = 0;
    for (const auto& r : runs) nruns += r.size();
    g.starts.reserve(nruns + 1);
    for (const auto& r : runs) g.starts.insert(g.starts.end(), r.begin(), r.end());
  } else {
    std::vector<std::pair<uint64_t, uint32_t>> keyed(nvalid);
    par::forEach(size_t(0), nchunks, [&](size_t c) {
      size_t o = offset[c];
      const size_t end = std::min(n, (c + 1) * kChunk);
      for (size_t i = c * kChunk; i < end; ++i) {
        const auto p = pos(i);
        const Cell q = cellOf(p[0], p[1], p[2], inv_h);
        if (q.ok) keyed[o++] = {keyOf(q), uint32_t(i)};
      }
    });
    par::sort(keyed.begin(), keyed.end());
    for (size_t i = 0; i < nvalid; ++i) {
      g.items[i] = int(keyed[i].second);
      if (i == 0 || keyed[i].first != keyed[i - 1].first) g.starts.push_back(i);
    }
  }
  g.starts.push_back(nvalid);
  return g;
}

}  // namespace

int VoxelPyramid::ancestor(int v, int level) const {
  for (int l = 1; l <= level && v >= 0; ++l) v = levels[l].parent_of_child[v];
  return v;
}

VoxelPyramid buildPyramid(const Points& points, double h0, int nlevels) {
  if (!(h0 > 0) || !std::isfinite(h0)) throw NoveltyError("voxel size must be > 0");
  if (nlevels < 1 || nlevels > 12) throw NoveltyError("pyramid levels must be in 1..12");
  if (points.size() >= size_t(std::numeric_limits<int>::max())) throw NoveltyError("too many points");
  VoxelPyramid pyr;
  pyr.levels.resize(nlevels);
  // Level 0 from the raw points.
  {
    VoxelLevel& L = pyr.levels[0];
    L.voxel_m = h0;
    Grouping g = groupByCell(points.size(), 1.0 / h0, [&](size_t i) {
      const auto& p = points[i];
      return std::array<double, 3>{double(p.x()), double(p.y()), double(p.z())};
    });
    const size_t nv = g.starts.size() - 1;
    L.parent_of_child.assign(points.size(), -1);
    L.centroid.resize(nv);
    L.mass.assign(nv, 1.0);
    L.count.resize(nv);
    L.covariance.resize(nv);
    L.eigenvalues.resize(nv);
    L.normal.resize(nv);
    L.point_start.resize(nv + 1);
    par::forRange(0, nv, 512, [&](const auto& r) {
      for (size_t v = r.begin(); v != r.end(); ++v) {
        Eigen::Vector3d s = Eigen::Vector3d::Zero();
        Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
        const size_t n = g.starts[v + 1] - g.starts[v];
        L.point_start[v] = int(g.starts[v]);
        // Moments about the first point, for numerical stability.
        const Eigen::Vector3d o = points[g.items[g.starts[v]]].cast<double>();
        for (size_t i = g.starts[v]; i < g.starts[v + 1]; ++i) {
          // The points are read in voxel order, i.e. scattered: fetch ahead.
          if (i + 16 < g.items.size()) __builtin_prefetch(&points[g.items[i + 16]]);
          const int k = g.items[i];
          L.parent_of_child[k] = int(v);
          const Eigen::Vector3d d = points[k].cast<double>() - o;
          s += d;
          ss += d * d.transpose();
        }
        const Eigen::Vector3d m = s / double(n);
        L.centroid[v] = o + m;
        L.count[v] = int(n);
        L.covariance[v] = n >= 2 ? Eigen::Matrix3d(ss / double(n) - m * m.transpose())
                                 : Eigen::Matrix3d::Zero();
        if (n >= 4) {
          // Closed form (3x3): three times faster than the iterative solver, and as accurate
          // here (relative to the largest eigenvalue, ~1e-13).
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
          es.computeDirect(L.covariance[v]);
          L.eigenvalues[v] = es.eigenvalues();
          L.normal[v] = es.eigenvectors().col(0);
        } else {
          L.eigenvalues[v].setZero();
          L.normal[v].setZero();
        }
      }
    });
    L.point_start[nv] = int(g.items.size());
    L.point_items = std::move(g.items);
  }
  for (int l = 1; l < nlevels; ++l) {
    const VoxelLevel& C = pyr.levels[l - 1];
    VoxelLevel& L = pyr.levels[l];
    L.voxel_m = h0 * std::pow(2.0, l);
    const Grouping g = groupByCell(C.size(), 1.0 / L.voxel_m, [&](size_t i) {
      return std::array<double, 3>{C.centroid[i].x(), C.centroid[i].y(), C.centroid[i].z()};
    });
    const size_t nv = g.starts.size() - 1;
    L.parent_of_child.assign(C.size(), -1);
    L.centroid.resize(nv);
    L.mass.resize(nv);
    L.count.resize(nv);
    for (size_t v = 0; v < nv; ++v) {
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      double m = 0;
      int c = 0;
      for (size_t i = g.starts[v]; i < g.starts[v + 1]; ++i) {
        const auto j = g.items[i];
        L.parent_of_child[j] = int(v);
        s += C.mass[j] * C.centroid[j];
        m += C.mass[j];
        c += C.count[j];
      }
      L.centroid[v] = s / m;
      L.mass[v] = m;
      L.count[v] = c;
    }
  }
  return pyr;
}

}  // namespace rc::novelty
