// The fuser: geometry (poses per beam, points, mixed edges, normals) and image assignment
// (projection, depth buffers, validity, best view). docs/fusion-algorithms.md explains the
// choices; the per-point loops work on float structure-of-arrays so that GCC vectorises them.
#include <rc/fusion/fusion.hpp>

#include "thermal_sampling.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <ctime>
#if defined(__x86_64__)
#include <immintrin.h>
// Hot loops are cloned for AVX-512, AVX2 and baseline x86-64, picked at load time.
#define RC_FUSION_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define RC_FUSION_CLONES
#endif

namespace rc::fusion {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr int kBlock = 16;  // points per culling block (consecutive points of one line)
constexpr size_t kGroup = 16;  // blocks per culling group (tested before its blocks)
constexpr int kRun = 256;   // most points projected per call (runs of visible blocks)
constexpr size_t kAhead = 8;  // finishChunk: prefetch the pixels of the point this far ahead
constexpr int kScratch = 64;  // scratch cells after each depth buffer (outside points spread over them)

double cpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Per-point state bits while assigning (not output).
enum : uint8_t {
  kThInView = 1,
  kThVisible = 2,
  kThGlancing = 4,
  kThFar = 8,
  kThEdge = 16,
  kRgbInView = 32,
  kRgbVisible = 64,
};

// A camera prepared for projection: world -> camera as floats, intrinsics, the bounding box of
// the image in normalised undistorted coordinates (the frustum), the image size.
struct PreparedCamera {
  float R[9], t[3];  // p_c = R p_w + t
  float c[3];        // camera centre in world
  float fx, fy, cx, cy, k1, k2, p1, p2, k3;
  float xmin, xmax, ymin, ymax;  // normalised coordinates of the image (slightly enlarged)
  int width, height;
  float umax, vmax;  // width - 0.5, height - 0.5
  float zmin;        // nearest depth considered, m
};

// Normalised-coordinate bounds of an image (from its border, undistorted): cached per model.
struct ModelInfo {
  CameraModel model;
  float xmin, xmax, ymin, ymax;
};

ModelInfo modelInfo(const CameraModel& m) {
  ModelInfo info{m, 1e30f, -1e30f, 1e30f, -1e30f};
  const int n = 32;
  for (int k = 0; k <= n; ++k) {
    const double a = double(k) / n;
    const Eigen::Vector2d border[4] = {{-0.5 + a * m.width, -0.5},
                                       {-0.5 + a * m.width, m.height - 0.5},
                                       {-0.5, -0.5 + a * m.height},
                                       {m.width - 0.5, -0.5 + a * m.height}};
    for (const auto& px : border) {
      const Eigen::Vector2d xy = m.normalised(px);
      info.xmin = std::min(info.xmin, float(xy.x()));
      info.xmax = std::max(info.xmax, float(xy.x()));
      info.ymin = std::min(info.ymin, float(xy.y()));
      info.ymax = std::max(info.ymax, float(xy.y()));
    }
  }
  // A little margin: the border between samples may bulge out. Points projecting outside the
  // image are dropped by the pixel test anyway; the box only keeps the forward distortion
  // polynomial away from where it folds back.
  const float mx = 0.02f * (info.xmax - info.xmin), my = 0.02f * (info.ymax - info.ymin);
  info.xmin -= mx;
  info.xmax += mx;
  info.ymin -= my;
  info.ymax += my;
  return info;
}

void prepare(PreparedCamera& pc, const ModelInfo& mi, const Isometry3d& T_world_camera) {
  const CameraModel& m = mi.model;
  const Isometry3d T_cw = T_world_camera.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pc.R[3 * r + c] = float(T_cw.linear()(r, c));
    pc.t[r] = float(T_cw.translation()(r));
    pc.c[r] = float(T_world_camera.translation()(r));
  }
  pc.fx = float(m.fx);
  pc.fy = float(m.fy);
  pc.cx = float(m.cx);
  pc.cy = float(m.cy);
  pc.k1 = float(m.k1);
  pc.k2 = float(m.k2);
  pc.p1 = float(m.p1);
  pc.p2 = float(m.p2);
  pc.k3 = float(m.k3);
  pc.xmin = mi.xmin;
  pc.xmax = mi.xmax;
  pc.ymin = mi.ymin;
  pc.ymax = mi.ymax;
  pc.width = m.width;
  pc.height = m.height;
  pc.umax = float(m.width - 0.5);
  pc.vmax = float(m.height - 0.5);
  pc.zmin = 0.05f;
}

struct PointsView {
  const float *px, *py, *pz, *nx, *ny, *nz;
  const int32_t* pid;  // p, or -(p + 1) for mixed returns
};

// A run of consecutive points whose culling blocks may be in view of the image.
struct Run {
  size_t a, e;
};

// acos on [0, 1] (Abramowitz & Stegun 4.4.46, |error| <= 2e-8 rad), branch-free so it vectorises.
inline float acos01(float x) {
  const float p = -0.0012624911f;
  float r = p * x + 0.0066700901f;
  r = r * x - 0.0170881256f;
  r = r * x + 0.0308918810f;
  r = r * x - 0.0501743046f;
  r = r * x + 0.0889789874f;
  r = r * x - 0.2145988016f;
  r = r * x + 1.5707963050f;
  return std::sqrt(std::max(0.0f, 1.0f - x)) * r;
}

// A world point's camera depth and pixel, OpenCV's forward distortion (the same operations in the
// same order everywhere, so the scalar and vector results agree); `in` = inside the image.
struct Projected {
  float X, Y, Z, u, v;
  int in;  // 0 / 1 (an int, not a bool: keeps the loops branch-free for the vectoriser)
};

__attribute__((always_inline)) inline Projected projectPoint(const PreparedCamera& pc, float x, float y, float z) {
  Projected r;
  r.X = pc.R[0] * x + pc.R[1] * y + pc.R[2] * z + pc.t[0];
  r.Y = pc.R[3] * x + pc.R[4] * y + pc.R[5] * z + pc.t[1];
  r.Z = pc.R[6] * x + pc.R[7] * y + pc.R[8] * z + pc.t[2];
  const float iz = 1.0f / std::max(r.Z, 1e-6f);
  const float xn = r.X * iz, yn = r.Y * iz;
  const float r2n = xn * xn + yn * yn;
  const float radial = 1.0f + r2n * (pc.k1 + r2n * (pc.k2 + r2n * pc.k3));
  const float xd = xn * radial + 2.0f * pc.p1 * xn * yn + pc.p2 * (r2n + 2.0f * xn * xn);
  const float yd = yn * radial + pc.p1 * (r2n + 2.0f * yn * yn) + 2.0f * pc.p2 * xn * yn;
  r.u = pc.fx * xd + pc.cx;
  r.v = pc.fy * yd + pc.cy;
  r.in = int(r.Z > pc.zmin) & int(xn >= pc.xmin) & int(xn <= pc.xmax) & int(yn >= pc.ymin) & int(yn <= pc.ymax) &
         int(r.u >= -0.5f) & int(r.u < pc.umax) & int(r.v >= -0.5f) & int(r.v < pc.vmax);
  return r;
}

// The depth-buffer geometry of one image.
struct DepthGrid {
  float inv;   // 1 / cell size in pixels
  int gw;      // cells per row
  int dummy;   // index of the first of kScratch scratch cells (points outside the image write there)
};

// Pass 1 over the runs: every point inside the image lowers its cell's nearest depth. The
// projection vectorises; the min-scatter (cells may repeat) stays scalar. `any` (indexed by the
// global block, runs start at block boundaries) marks the blocks with a point to test in pass 2
// (inside the image and not a mixed return). Returns how many points were inside.
RC_FUSION_CLONES size_t splatRuns(const PreparedCamera& pc_in, const PointsView& pts, const Run* runs, size_t nr,
                                  const DepthGrid& g_in, float* __restrict zb, uint64_t* __restrict any,
                                  int& marked) {
  const PreparedCamera pc = pc_in;  // local copies: no aliasing with the stores below
  const DepthGrid g = g_in;
  alignas(64) int32_t CELL[kRun], TEST[kRun];
  alignas(64) float ZZ[kRun];
  size_t inside = 0;
  for (size_t r = 0; r < nr; ++r) {
    const size_t a = runs[r].a;
    const int m = int(runs[r].e - a);
    const float* __restrict px = pts.px + a;
    const float* __restrict py = pts.py + a;
    const float* __restrict pz = pts.pz + a;
    const int32_t* __restrict pid = pts.pid + a;
    int cnt = 0, first = m, last = -1;
    for (int j = 0; j < m; ++j) {
      const Projected q = projectPoint(pc, px[j], py[j], pz[j]);
      const int32_t cell = int32_t((q.v + 0.5f) * g.inv) * g.gw + int32_t((q.u + 0.5f) * g.inv);
      // Outside points go to different scratch cells: on one cell, their writes would wait for each other.
      CELL[j] = q.in ? cell : g.dummy + (j & (kScratch - 1));
      TEST[j] = q.in & int(pid[j] >= 0);
      ZZ[j] = q.Z;
      cnt += q.in;
      const int out = q.in - 1;  // 0 inside, -1 outside (masks: selects here kept GCC from vectorising)
      first = std::min(first, j | (out & 0x7fffffff));
      last = std::max(last, (j & ~out) | out);
    }
    // Only the points from the first to the last inside the image are written (a run that crosses
    // the image border is mostly outside at one end). Consecutive points of a line mostly fall into
    // the same cell, so each read-modify-write waits for the store before it. Four quarters of the
    // span, interleaved, make four independent chains (program order is kept, so a cell two
    // quarters share still gets their minimum).
    const int span = last - first + 1;
    const int q4 = span > 0 ? span / 4 : 0;
    const int32_t* __restrict C = CELL + first;
    const float* __restrict Zs = ZZ + first;
    for (int j = 0; j < q4; ++j) {
      const int j0 = j, j1 = q4 + j, j2 = 2 * q4 + j, j3 = 3 * q4 + j;
      zb[C[j0]] = std::min(zb[C[j0]], Zs[j0]);
      zb[C[j1]] = std::min(zb[C[j1]], Zs[j1]);
      zb[C[j2]] = std::min(zb[C[j2]], Zs[j2]);
      zb[C[j3]] = std::min(zb[C[j3]], Zs[j3]);
    }
    for (int j = 4 * q4; j < span; ++j) zb[C[j]] = std::min(zb[C[j]], Zs[j]);
    for (int k = 0; k * kBlock < m; ++k) {
      int t = 0;
      for (int j = k * kBlock; j < std::min(m, (k + 1) * kBlock); ++j) t |= TEST[j];
      const size_t blk = a / kBlock + size_t(k);
      any[blk >> 6] |= uint64_t(t) << (blk & 63);
      marked |= t;
    }
    inside += size_t(cnt);
  }
  return inside;
}

// The runs of points of the blocks whose bits are set (bit i of words[0, nw) = block b0 + i),
// relative to point `origin`, at most max_pts points each (0: no limit); the last block ends at
// point n. Returns the number of points in the runs.
size_t bitRuns(const uint64_t* words, size_t nw, size_t b0, size_t n, size_t origin, size_t max_pts,
               std::vector<Run>& runs) {
  size_t pts = 0;
  for (size_t i = 0; i < nw; ++i) {
    uint64_t w = words[i];
    while (w) {
      const int s = __builtin_ctzll(w);
      const uint64_t rest = ~(w >> s);
      const int len = rest ? __builtin_ctzll(rest) : 64 - s;
      w = s + len >= 64 ? 0 : w & (~uint64_t(0) << (s + len));
      const size_t blk = b0 + 64 * i + size_t(s);
      size_t a = blk * kBlock;
      const size_t e = std::min(n, (blk + size_t(len)) * kBlock);
      pts += e - a;
      a -= origin;
      const size_t ee = e - origin;
      while (a < ee) {
        if (!runs.empty() && runs.back().e == a && (max_pts == 0 || runs.back().e - runs.back().a < max_pts)) {
          const size_t take = max_pts ? std::min(ee, runs.back().a + max_pts) : ee;
          runs.back().e = take;
          a = take;
        } else {
          const size_t take = max_pts ? std::min(ee, a + max_pts) : ee;
          runs.push_back({a, take});
          a = take;
        }
      }
    }
  }
  return pts;
}

// Per-image constants of the scoring pass.
struct ScoreArgs {
  float abs_tol, rel_tol, cell_rad, tie, cos_max_g, max_d, stamp_f;
  int32_t image, in_view, visible;
  int width;
  float umax_i, vmax_i;  // width - 1, height - 1 (as floats)
  DepthGrid grid;
  const float* zbuf;
  const uint32_t* edge;  // thermal, ThermalEdgeMode::Reject: bit set where a 2x2 neighbourhood spans a step
};

// An image's data as finishChunk reads it (no reloads through the image objects after each byte
// store).
struct ImageRef {
  const void* data;
  int W, H;
  int32_t frame_id;
};

// The assignment state of one chunk's points (indexed from the chunk's first point), one block of
// memory: the scoring loop reaches every array from one pointer (separate pointers spilled).
constexpr size_t kChunkPts = 4096;  // points per chunk (a whole number of culling blocks)
constexpr size_t kChunkBlocks = kChunkPts / kBlock;
struct ChunkState {
  struct View {
    float g[kChunkPts], dt[kChunkPts], u[kChunkPts], v[kChunkPts];  // glancing, |dt|, pixel of the best view
    int32_t image[kChunkPts];                                        // -1: none
  };
  int32_t state[kChunkPts];   // k* bits
  float min_g[kChunkPts];     // thermal: most frontal visible view's glancing angle (NaN: none)
  View th, rgb;
  uint32_t list[kChunkPts];   // finishChunk: the points with a best view
};

// Pass 2 over the runs: projection again (cheaper than storing it: the loops are bound by memory
// traffic), the occlusion test against the depth buffer, the validity rules and the best-view
// comparison, without branches. The per-point state
// is contiguous over a run, so only the depth buffer (and edge map) are gathered and the loop
// vectorises with AVX2 as well as AVX-512.
template <bool Thermal, bool Edge>
__attribute__((always_inline)) inline int scoreRunsT(const PreparedCamera& pc_in, const PointsView& pts, const Run* runs,
                                                     size_t nr, const ScoreArgs& A_in, const float* __restrict tf,
                                                     ChunkState* __restrict S) {
  const PreparedCamera pc = pc_in;  // local copies: no aliasing with the stores below
  const ScoreArgs A = A_in;
  const float* __restrict zb = A.zbuf;
  const uint32_t* __restrict edge = A.edge;
  int used = 0;
  const float cx0 = pc.c[0], cy0 = pc.c[1], cz0 = pc.c[2];
  for (size_t r = 0; r < nr; ++r) {
    const size_t a = runs[r].a;
    const int m = int(runs[r].e - a);
    const float* __restrict px = pts.px + a;
    const float* __restrict py = pts.py + a;
    const float* __restrict pz = pts.pz + a;
    const float* __restrict nx = pts.nx + a;
    const float* __restrict ny = pts.ny + a;
    const float* __restrict nz = pts.nz + a;
    const int32_t* __restrict pid = pts.pid + a;
    const float* __restrict tfa = tf + a;
    ChunkState::View& b = Thermal ? S->th : S->rgb;
    int32_t* __restrict sta = S->state + a;
    float* __restrict minga = S->min_g + a;
    float* __restrict bg = b.g + a;
    float* __restrict bd = b.dt + a;
    float* __restrict bu = b.u + a;
    float* __restrict bv = b.v + a;
    int32_t* __restrict bi = b.image + a;
#pragma GCC ivdep
    for (int p = 0; p < m; ++p) {
      const float x = px[p], y = py[p], z = pz[p];
      const Projected q = projectPoint(pc, x, y, z);
      const float dx = x - cx0, dy = y - cy0, dz = z - cz0;
      const float d = std::sqrt(dx * dx + dy * dy + dz * dz);
      const float dot = dx * nx[p] + dy * ny[p] + dz * nz[p];
      const float cg = std::min(1.0f, std::fabs(dot) / d);
      const float sg = std::sqrt(std::max(0.0f, 1.0f - cg * cg));
      // A point without a normal (NaN, e.g. a sparse sweep whose lines are farther apart than
      // normal_max_neighbour_m) counts as frontal: std::min(1, NaN) = 1, so cg = 1, g = 0 and the
      // slope term is 0, as this fuser has always done (the OpenCV baseline of tests/bench instead
      // gives such points no temperature). `has` stays 1; a test on cg == cg here kept GCC from
      // vectorising the loop.
      const float tang = std::min(4.0f, sg / std::max(cg, 1e-6f));
      const float g = acos01(cg);
      const int has = 1;
      const int test = q.in & int(pid[p] >= 0);
      const int32_t cell = q.in ? int32_t((q.v + 0.5f) * A.grid.inv) * A.grid.gw + int32_t((q.u + 0.5f) * A.grid.inv)
                                : A.grid.dummy;
      const float Z = q.Z;
      const int vis = test & int(Z <= zb[cell] + A.abs_tol + Z * (A.rel_tol + A.cell_rad * tang));
      const int32_t s0 = sta[p];
      int32_t s = s0 | (test ? A.in_view : 0) | (vis ? A.visible : 0);
      int valid;
      if (Thermal) {
        const int glancing = has & int(cg < A.cos_max_g), far = has & int(d > A.max_d);
        s |= ((vis & glancing) * int32_t(kThGlancing)) | ((vis & far) * int32_t(kThFar));
        const float mg = minga[p];
        minga[p] = (vis & has & int(!(mg <= g))) ? g : mg;
        valid = vis & has & (1 - glancing) & (1 - far);
      } else {
        valid = vis & int(!(cg < A.cos_max_g)) & int(!(d > A.max_d));  // no normal passes the glancing rule
      }
      const float gs = has ? g : float(M_PI / 2);
      const float dt = std::fabs(A.stamp_f - tfa[p]);
      const float og = bg[p], od = bd[p];
      const float u = q.u, v = q.v;
      int better = valid & (int(gs < og - A.tie) | (int(gs <= og + A.tie) & int(dt < od)));
      if (Edge) {
        // floor(u) clamped to the image, branch-free (max(0, NaN) = 0): the loop still vectorises.
        const int u0 = int(std::min(A.umax_i, std::max(0.0f, u)));
        const int v0 = int(std::min(A.vmax_i, std::max(0.0f, v)));
        const int pix = v0 * A.width + u0;  // in the image even for points outside it (better = 0)
        const int ed = int((edge[pix >> 5] >> (pix & 31)) & 1u);
        s |= (better & ed) * int32_t(kThEdge);
        better = better & (1 - ed);
      }
      sta[p] = s;
      bg[p] = better ? gs : og;
      bd[p] = better ? dt : od;
      bu[p] = better ? u : bu[p];
      bv[p] = better ? v : bv[p];
      bi[p] = better ? A.image : bi[p];
      used |= better;
    }
  }
  return used;
}

RC_FUSION_CLONES int scoreThermalEdge(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr,
                                      const ScoreArgs& A, const float* tf, ChunkState* S) {
  return scoreRunsT<true, true>(pc, pts, runs, nr, A, tf, S);
}

RC_FUSION_CLONES int scoreThermalPlain(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr,
                                       const ScoreArgs& A, const float* tf, ChunkState* S) {
  return scoreRunsT<true, false>(pc, pts, runs, nr, A, tf, S);
}

int scoreThermal(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr, const ScoreArgs& A,
                 const float* tf, ChunkState* S) {
  return A.edge ? scoreThermalEdge(pc, pts, runs, nr, A, tf, S) : scoreThermalPlain(pc, pts, runs, nr, A, tf, S);
}

RC_FUSION_CLONES int scoreRgb(const PreparedCamera& pc, const PointsView& pts, const Run* runs, size_t nr,
                              const ScoreArgs& A, const float* tf, ChunkState* S) {
  return scoreRunsT<false, false>(pc, pts, runs, nr, A, tf, S);
}

// The flags that explain a missing temperature or colour (from the assignment state), for m points
// after their sampling, and the angle kept for points without a temperature; branch-free.
struct FlagCounts {
  int32_t rgb = 0, temperature = 0, occluded = 0, glancing = 0, too_far = 0, edge = 0;
};

static_assert(FlagRgb == 1 && FlagTemperature == 2 && FlagOccluded == 4 && FlagGlancing == 8 && FlagTooFar == 16 &&
                  FlagThermalEdge == 128 && kThInView == 1 && kThVisible == 2 && kThGlancing == 4 && kThFar == 8 &&
                  kThEdge == 16 && kRgbInView == 32 && kRgbVisible == 64,
              "explainFlags shifts by these bit positions");

// The angles are moved as bits (a select on floats kept GCC from vectorising the loop).
typedef uint32_t __attribute__((may_alias)) AliasU32;

RC_FUSION_CLONES void explainFlags(size_t m, const int32_t* __restrict st, const float* __restrict min_g_f,
                                   uint8_t* __restrict flags, float* __restrict glancing_f, FlagCounts& out) {
  const AliasU32* __restrict min_g = reinterpret_cast<const AliasU32*>(min_g_f);
  AliasU32* __restrict glancing_out = reinterpret_cast<AliasU32*>(glancing_f);
  // Masks (0 or ~0) and shifts only: GCC 12 vectorises this form, not the one with 0/1 integers.
  auto bit = [](uint32_t x, int k) { return 0u - ((x >> k) & 1u); };
  for (size_t i = 0; i < m; ++i) {
    const uint32_t f0 = flags[i];
    const uint32_t s = uint32_t(st[i]);
    const uint32_t no_t = ~bit(f0, 1);  // no FlagTemperature
    const uint32_t vis = bit(s, 1);     // kThVisible
    // Occluded: in some thermal view but visible in none (and no temperature), or the same for RGB.
    const uint32_t occ = (no_t & bit(s, 0) & ~vis) | (~bit(f0, 0) & bit(s, 5) & ~bit(s, 6));
    const uint32_t nv = no_t & vis;
    // kThGlancing, kThFar, kThEdge (bits 2, 3, 4) -> FlagGlancing, FlagTooFar, FlagThermalEdge (3, 4, 7).
    const uint32_t f = f0 | (occ & 4u) | (nv & ((s << 1) & 8u)) | (nv & ((s << 1) & 16u)) | (nv & ((s << 3) & 128u));
    // Without a temperature (and no mixed sample, which keeps its view's angle): the most frontal
    // visible view's angle, NaN if none.
    const uint32_t keep = ~no_t | bit(f0, 7);
    glancing_out[i] = (glancing_out[i] & keep) | (min_g[i] & ~keep);
    flags[i] = uint8_t(f);
  }
  int32_t n_rgb = 0, n_t = 0, n_occ = 0, n_gl = 0, n_far = 0, n_edge = 0;
  for (size_t i = 0; i < m; ++i) {
    const uint32_t f = flags[i];
    n_rgb += f & 1;
    n_t += (f >> 1) & 1;
    n_occ += (f >> 2) & 1;
    n_gl += (f >> 3) & 1;
    n_far += (f >> 4) & 1;
    n_edge += (f >> 7) & 1;
  }
  out.rgb += n_rgb;
  out.temperature += n_t;
  out.occluded += n_occ;
  out.glancing += n_gl;
  out.too_far += n_far;
  out.edge += n_edge;
}

// Bit (v W + u) set where the 2x2 neighbourhood whose top-left pixel is (u, v) (clamped at the
// border) spans more than step_c or holds a NaN; packed 32 pixels to a word (scoring gathers
// words: there is no vector gather of bytes).
RC_FUSION_CLONES void edgeMap(const float* __restrict T, int W, int H, float step_c, uint32_t* __restrict out,
                              uint32_t* __restrict row) {
  const size_t words = (size_t(W) * H + 31) / 32;
  for (size_t k = 0; k < words; ++k) out[k] = 0;
  for (int v = 0; v < H; ++v) {
    const float* r0 = T + size_t(v) * W;
    const float* r1 = T + size_t(std::min(H - 1, v + 1)) * W;
    // 0/1 in 32-bit lanes (a byte row kept GCC from vectorising the loop).
    for (int u = 0; u + 1 < W; ++u) {
      const float a = r0[u], b = r0[u + 1], c = r1[u], d = r1[u + 1];
      const float lo = std::min(std::min(a, b), std::min(c, d)), hi = std::max(std::max(a, b), std::max(c, d));
      row[u] = (hi - lo <= step_c) ? 0u : 1u;
    }
    const float a = r0[W - 1], c = r1[W - 1];
    row[W - 1] = (std::fabs(a - c) <= step_c) ? 0u : 1u;
    const size_t base = size_t(v) * W;
    if (W % 32 == 0) {  // rows start on a word: pack 32 pixels at a time (vectorises)
      for (int k = 0; k < W / 32; ++k) {
        uint32_t w = 0;
        for (int j = 0; j < 32; ++j) w |= row[32 * k + j] << j;
        out[base / 32 + size_t(k)] = w;
      }
    } else {
      for (int u = 0; u < W; ++u)
        if (row[u]) out[(base + u) >> 5] |= 1u << ((base + u) & 31);
    }
  }
}

#if defined(__x86_64__)
// edgeMap with AVX-512 for images whose rows start on a word (W % 32 == 0): 16 pixels per vector,
// the comparison mask is the bits. _mm512_min_ps(b, a) is std::min(a, b), NaN included (and the
// same for max), so the bits are those of the generic loop.
// (GCC 12 warns of the undefined vector inside _mm512_min_ps / _mm512_max_ps: a false positive.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f"))) void edgeMapAvx512(const float* __restrict T, int W, int H, float step_c,
                                                     uint32_t* __restrict out) {
  const __m512 step = _mm512_set1_ps(step_c);
  for (int v = 0; v < H; ++v) {
    const float* r0 = T + size_t(v) * W;
    const float* r1 = T + size_t(std::min(H - 1, v + 1)) * W;
    uint32_t* o = out + size_t(v) * W / 32;
    auto edge16 = [&](int u) __attribute__((target("avx512f"))) {
      const __m512 a = _mm512_loadu_ps(r0 + u), b = _mm512_loadu_ps(r0 + u + 1), c = _mm512_loadu_ps(r1 + u),
                   d = _mm512_loadu_ps(r1 + u + 1);
      const __m512 lo = _mm512_min_ps(_mm512_min_ps(d, c), _mm512_min_ps(b, a));
      const __m512 hi = _mm512_max_ps(_mm512_max_ps(d, c), _mm512_max_ps(b, a));
      return uint32_t(_mm512_cmp_ps_mask(_mm512_sub_ps(hi, lo), step, _CMP_NLE_UQ));
    };
    // Whole words but the row's last (its last pixel has no right neighbour).
    for (int k = 0; k + 1 < W / 32; ++k) o[k] = edge16(32 * k) | (edge16(32 * k + 16) << 16);
    const int u0 = W - 32;
    uint32_t w = edge16(u0);
    for (int u = u0 + 16; u + 1 < W; ++u) {
      const float a = r0[u], b = r0[u + 1], c = r1[u], d = r1[u + 1];
      const float lo = std::min(std::min(a, b), std::min(c, d)), hi = std::max(std::max(a, b), std::max(c, d));
      w |= uint32_t(!(hi - lo <= step_c)) << (u - u0);
    }
    w |= uint32_t(!(std::fabs(r0[W - 1] - r1[W - 1]) <= step_c)) << 31;
    o[W / 32 - 1] = w;
  }
}
#pragma GCC diagnostic pop
#endif

#if defined(__x86_64__)
// The bounding spheres of `blocks` whole blocks of 16 points (one vector each), as in
// normalsAndBlocks (min and max are exact, so the order of the reduction does not matter).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // as for edgeMapAvx512
__attribute__((target("avx512f"))) void blockSpheresAvx512(const float* __restrict x, const float* __restrict y,
                                                          const float* __restrict z, size_t blocks,
                                                          float* __restrict sx, float* __restrict sy,
                                                          float* __restrict sz, float* __restrict sr) {
  static_assert(kBlock == 16, "one vector per block");
  for (size_t k = 0; k < blocks; ++k) {
    const __m512 vx = _mm512_loadu_ps(x + 16 * k), vy = _mm512_loadu_ps(y + 16 * k), vz = _mm512_loadu_ps(z + 16 * k);
    const float lx = _mm512_reduce_min_ps(vx), hx = _mm512_reduce_max_ps(vx);
    const float ly = _mm512_reduce_min_ps(vy), hy = _mm512_reduce_max_ps(vy);
    const float lz = _mm512_reduce_min_ps(vz), hz = _mm512_reduce_max_ps(vz);
    sx[k] = 0.5f * (lx + hx);
    sy[k] = 0.5f * (ly + hy);
    sz[k] = 0.5f * (lz + hz);
    const float dx = hx - lx, dy = hy - ly, dz = hz - lz;
    sr[k] = 0.5f * std::sqrt(dx * dx + dy * dy + dz * dz) * 1.0001f + 1e-4f;
  }
}
#pragma GCC diagnostic pop
#endif

// Constants of one pose segment of a laser line (see Impl::geometry).
struct BeamArgs {
  float Ra[9], Rd[9], ta[3], td[3];  // T_world_robot at the segment's start and its change over it
  float m[9], tr[3];                 // robot <- joint
  float tl[3], axt[3], a[3], adt;    // joint axis a, T_joint_laser translation tl, a x tl, a . tl
  float u0, du;                      // beam b's fraction of the segment: u0 + b * du
};

// Beams [lo, hi) of a line: the joint-frame point by Rodrigues on r v + t_jl, the robot point, and
// the world point through the pose interpolated linearly over the segment (rotation entries and
// translation; the segment is short enough for the chord error to stay within pose_tolerance_m).
RC_FUSION_CLONES void beamPoints(const BeamArgs& g_in, int lo, int hi, const float* __restrict rr,
                                 const float* __restrict cq, const float* __restrict sq, const float* __restrict vx,
                                 const float* __restrict vy, const float* __restrict vz, const float* __restrict avx,
                                 const float* __restrict avy, const float* __restrict avz, const float* __restrict adv,
                                 float* __restrict orx, float* __restrict ory, float* __restrict orz,
                                 float* __restrict owx, float* __restrict owy, float* __restrict owz) {
  const BeamArgs g = g_in;
  for (int b = lo; b < hi; ++b) {
    const float r = rr[b];
    const float c = cq[b], sn = sq[b], omc = 1.0f - c;
    const float ra = omc * (r * adv[b] + g.adt);
    const float jx = r * (vx[b] * c + avx[b] * sn) + (g.tl[0] * c + g.axt[0] * sn) + g.a[0] * ra;
    const float jy = r * (vy[b] * c + avy[b] * sn) + (g.tl[1] * c + g.axt[1] * sn) + g.a[1] * ra;
    const float jz = r * (vz[b] * c + avz[b] * sn) + (g.tl[2] * c + g.axt[2] * sn) + g.a[2] * ra;
    const float rx = g.m[0] * jx + g.m[1] * jy + g.m[2] * jz + g.tr[0];
    const float ry = g.m[3] * jx + g.m[4] * jy + g.m[5] * jz + g.tr[1];
    const float rz = g.m[6] * jx + g.m[7] * jy + g.m[8] * jz + g.tr[2];
    const float u = g.u0 + float(b) * g.du;
    float R[9];
    for (int e = 0; e < 9; ++e) R[e] = g.Ra[e] + u * g.Rd[e];
    orx[b] = rx;
    ory[b] = ry;
    orz[b] = rz;
    owx[b] = R[0] * rx + R[1] * ry + R[2] * rz + g.ta[0] + u * g.td[0];
    owy[b] = R[3] * rx + R[4] * ry + R[5] * rz + g.ta[1] + u * g.td[1];
    owz[b] = R[6] * rx + R[7] * ry + R[8] * rz + g.ta[2] + u * g.td[2];
  }
}

// cos and sin of a line's joint angles q[0, n) by series around the line's middle angle qm
// (cm, sm: its cos and sin); the joint moves little within a line.
RC_FUSION_CLONES void jointSeries(const float* __restrict q, int n, double qm, double cm, double sm,
                                  float* __restrict cq, float* __restrict sq) {
  for (int b = 0; b < n; ++b) {
    const double d = double(q[b]) - qm, d2 = d * d;
    const double sd = d * (1 - d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42)));
    const double cd = 1 - d2 / 2 * (1 - d2 / 12 * (1 - d2 / 30 * (1 - d2 / 56)));
    cq[b] = float(cm * cd - sm * sd);
    sq[b] = float(sm * cd + cm * sd);
  }
}

// Beams [b, e) of a line, all with a return, to points [p, p + e - b): the output columns and the
// fuser's own per-point arrays, in straight loops (the caller splits the line at beams without a
// return).
struct RunOut {
  float *xs, *xw, *qx, *qy, *qz, *tf, *inten;
  int64_t* stamps;
  int32_t* gidx;
};

RC_FUSION_CLONES void copyRun(int b, int e, size_t p, const RunOut& o, const float* __restrict lrx,
                              const float* __restrict lry, const float* __restrict lrz, const float* __restrict wx,
                              const float* __restrict wy, const float* __restrict wz, const float* __restrict in,
                              const int64_t* __restrict bo, int64_t t0, int64_t start, int32_t base) {
  float* __restrict xs = o.xs + 3 * p;
  float* __restrict xw = o.xw + 3 * p;
  float *__restrict qx = o.qx + p, *__restrict qy = o.qy + p, *__restrict qz = o.qz + p;
  float *__restrict tf = o.tf + p, *__restrict inten = o.inten + p;
  int64_t* __restrict stamps = o.stamps + p;
  int32_t* __restrict gidx = o.gidx + p;
  const int m = e - b;
  for (int i = 0; i < m; ++i) {
    xs[3 * i] = lrx[b + i];
    xs[3 * i + 1] = lry[b + i];
    xs[3 * i + 2] = lrz[b + i];
    xw[3 * i] = qx[i] = wx[b + i];
    xw[3 * i + 1] = qy[i] = wy[b + i];
    xw[3 * i + 2] = qz[i] = wz[b + i];
    const int64_t st = t0 + bo[b + i];
    stamps[i] = st;
    tf[i] = float(st - start);
    gidx[i] = base + b + i;
  }
  if (in)
    for (int i = 0; i < m; ++i) inten[i] = in[b + i];
  else
    for (int i = 0; i < m; ++i) inten[i] = 0.0f;
}

#if defined(__x86_64__)
// The hand-written AVX-512 paths below (AVX-512F and DQ) run when the CPU has them, unless the
// environment sets RC_FUSION_GENERIC=1: then the generic loops run everywhere (the unit tests run
// a second time so, as generic_loops.*, to keep those loops tested on AVX-512 machines).
bool hasAvx512() {
  static const bool yes = !(std::getenv("RC_FUSION_GENERIC") && std::string(std::getenv("RC_FUSION_GENERIC")) == "1") &&
                          __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return yes;
}

// copyRun with AVX-512 (GCC left the interleaved x, y, z stores scalar): 16 points per step, the
// triplets built with two two-source permutations per output vector; the rest as copyRun.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"  // as for edgeMapAvx512
__attribute__((target("avx512f,avx512dq"))) inline void interleave16(__m512 x, __m512 y, __m512 z, float* out) {
  // Output vector k, lane e: g = 16 k + e is component g % 3 of point g / 3.
  alignas(64) static const int32_t ixy[3][16] = {
      {0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5},
      {21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26},
      {0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0}};
  alignas(64) static const int32_t iz[3][16] = {
      {0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15},
      {0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15},
      {26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31}};
  for (int k = 0; k < 3; ++k) {
    const __m512 a = _mm512_permutex2var_ps(x, _mm512_load_si512(ixy[k]), y);
    _mm512_storeu_ps(out + 16 * k, _mm512_permutex2var_ps(a, _mm512_load_si512(iz[k]), z));
  }
}

__attribute__((target("avx512f,avx512dq"))) void copyRunAvx512(int b, int e, size_t p, const RunOut& o,
                                                              const float* __restrict lrx, const float* __restrict lry,
                                                              const float* __restrict lrz, const float* __restrict wx,
                                                              const float* __restrict wy, const float* __restrict wz,
                                                              const float* __restrict in,
                                                              const int64_t* __restrict bo, int64_t t0, int64_t start,
                                                              int32_t base) {
  const int m = e - b, m16 = m / 16 * 16;
  const __m512i t0v = _mm512_set1_epi64(t0), startv = _mm512_set1_epi64(start);
  for (int i = 0; i < m16; i += 16) {
    const int j = b + i;
    interleave16(_mm512_loadu_ps(lrx + j), _mm512_loadu_ps(lry + j), _mm512_loadu_ps(lrz + j), o.xs + 3 * (p + i));
    const __m512 x = _mm512_loadu_ps(wx + j), y = _mm512_loadu_ps(wy + j), z = _mm512_loadu_ps(wz + j);
    interleave16(x, y, z, o.xw + 3 * (p + i));
    _mm512_storeu_ps(o.qx + p + i, x);
    _mm512_storeu_ps(o.qy + p + i, y);
    _mm512_storeu_ps(o.qz + p + i, z);
    for (int h = 0; h < 16; h += 8) {
      const __m512i st = _mm512_add_epi64(t0v, _mm512_loadu_si512(bo + j + h));
      _mm512_storeu_si512(o.stamps + p + i + h, st);
      _mm256_storeu_ps(o.tf + p + i + h, _mm512_cvtepi64_ps(_mm512_sub_epi64(st, startv)));
    }
    _mm512_storeu_si512(o.gidx + p + i, _mm512_add_epi32(_mm512_set1_epi32(base + j),
                                                         _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12,
                                                                           13, 14, 15)));
    _mm512_storeu_ps(o.inten + p + i, in ? _mm512_loadu_ps(in + j) : _mm512_setzero_ps());
  }
  if (m16 < m) copyRun(b + m16, e, p + size_t(m16), o, lrx, lry, lrz, wx, wy, wz, in, bo, t0, start, base);
}
#pragma GCC diagnostic pop
#endif

// 1 where the sphere (x, y, z, r) may intersect the camera's frustum (in front of zmin and not
// wholly behind one of the four side planes P . (X, Y, Z) >= 0, |P| = L: Frustum), else 0.
__attribute__((always_inline)) inline void cullSpheresT(const PreparedCamera& pc, const float (&P)[4][3],
                                                        const float (&L)[4], const float* __restrict x,
                                                        const float* __restrict y, const float* __restrict z,
                                                        const float* __restrict r, size_t n, uint8_t* __restrict out) {
  for (size_t k = 0; k < n; ++k) {
    const float X = pc.R[0] * x[k] + pc.R[1] * y[k] + pc.R[2] * z[k] + pc.t[0];
    const float Y = pc.R[3] * x[k] + pc.R[4] * y[k] + pc.R[5] * z[k] + pc.t[1];
    const float Z = pc.R[6] * x[k] + pc.R[7] * y[k] + pc.R[8] * z[k] + pc.t[2];
    const float rad = r[k];
    int in = int(Z + rad >= pc.zmin);
    for (int q = 0; q < 4; ++q) in &= int(P[q][0] * X + P[q][1] * Y + P[q][2] * Z >= -rad * L[q]);
    out[k] = uint8_t(in);
  }
}

struct Spheres {
  const float *x, *y, *z, *r;
};

// The camera frustum's four side planes P . (X, Y, Z) >= 0 (camera frame) and their norms L.
struct Frustum {
  float P[4][3], L[4];
};

Frustum frustumOf(const PreparedCamera& pc) {
  Frustum f{{{1, 0, -pc.xmin}, {-1, 0, pc.xmax}, {0, 1, -pc.ymin}, {0, -1, pc.ymax}}, {}};
  for (int q = 0; q < 4; ++q) f.L[q] = std::sqrt(f.P[q][0] * f.P[q][0] + f.P[q][1] * f.P[q][1] + f.P[q][2] * f.P[q][2]);
  return f;
}

RC_FUSION_CLONES void cullSpheres(const PreparedCamera& pc_in, const Frustum& f_in, Spheres s, size_t n,
                                  uint8_t* __restrict out) {
  const PreparedCamera pc = pc_in;  // local copies: no aliasing with the stores
  const Frustum f = f_in;
  cullSpheresT(pc, f.P, f.L, s.x, s.y, s.z, s.r, n, out);
}

#if defined(__x86_64__)
// cullChunk with AVX-512 (GCC vectorises the generic one below with 128-bit operations and byte
// extraction): 16 spheres per vector, the comparison mask is the block bits.
// Row k of R p + t.
__attribute__((target("avx512f"))) inline __m512 cullRow(const PreparedCamera& pc, int k, __m512 vx, __m512 vy,
                                                         __m512 vz) {
  return _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k]), vx),
                                                   _mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k + 1]), vy)),
                                     _mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k + 2]), vz)),
                       _mm512_set1_ps(pc.t[k]));
}

__attribute__((target("avx512f"))) inline __mmask16 cull16(const PreparedCamera& pc, const __m512 (&P)[4][3],
                                                          const __m512 (&nL)[4], const float* x, const float* y,
                                                          const float* z, const float* r) {
  const __m512 vx = _mm512_loadu_ps(x), vy = _mm512_loadu_ps(y), vz = _mm512_loadu_ps(z), vr = _mm512_loadu_ps(r);
  const __m512 X = cullRow(pc, 0, vx, vy, vz), Y = cullRow(pc, 1, vx, vy, vz), Z = cullRow(pc, 2, vx, vy, vz);
  __mmask16 in = _mm512_cmp_ps_mask(_mm512_add_ps(Z, vr), _mm512_set1_ps(pc.zmin), _CMP_GE_OQ);
  for (int q = 0; q < 4; ++q) {
    const __m512 d = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(P[q][0], X), _mm512_mul_ps(P[q][1], Y)),
                                   _mm512_mul_ps(P[q][2], Z));
    in &= _mm512_cmp_ps_mask(d, _mm512_mul_ps(vr, nL[q]), _CMP_GE_OQ);
  }
  return in;
}

static_assert(kGroup == 16 && kChunkBlocks / kGroup == 16, "cullChunkAvx512: 16 groups of 16 blocks");
__attribute__((target("avx512f"))) void cullChunkAvx512(const PreparedCamera& pc, const Frustum& f, Spheres groups,
                                                       Spheres blocks, uint64_t* __restrict words) {
  __m512 P[4][3], nL[4];
  for (int q = 0; q < 4; ++q) {
    for (int c = 0; c < 3; ++c) P[q][c] = _mm512_set1_ps(f.P[q][c]);
    nL[q] = _mm512_set1_ps(-f.L[q]);
  }
  uint32_t gm = cull16(pc, P, nL, groups.x, groups.y, groups.z, groups.r);
  for (size_t w = 0; w < kChunkBlocks / 64; ++w) words[w] = 0;
  while (gm) {
    const int g = __builtin_ctz(gm);
    gm &= gm - 1;
    const size_t b = size_t(g) * kGroup;
    const uint64_t bits = cull16(pc, P, nL, blocks.x + b, blocks.y + b, blocks.z + b, blocks.r + b);
    words[b / 64] |= bits << (b % 64);
  }
}
#endif

// The blocks of one chunk (kChunkBlocks, padded): the spheres of its groups (kGroup blocks) first,
// then the blocks of the groups that may be in view; bit k of words[k / 64] for block k.
RC_FUSION_CLONES void cullChunk(const PreparedCamera& pc_in, const Frustum& f_in, Spheres groups, Spheres blocks,
                                uint64_t* __restrict words) {
  const PreparedCamera pc = pc_in;
  const Frustum f = f_in;
  const auto& P = f.P;
  const auto& L = f.L;
  constexpr size_t G = kChunkBlocks / kGroup;
  static_assert(kChunkBlocks % kGroup == 0 && 64 % kGroup == 0, "groups tile the chunk and its words");
  uint8_t gm[G], bm[kGroup];
  cullSpheresT(pc, P, L, groups.x, groups.y, groups.z, groups.r, G, gm);
  for (size_t w = 0; w < kChunkBlocks / 64; ++w) words[w] = 0;
  for (size_t g = 0; g < G; ++g) {
    if (!gm[g]) continue;
    const size_t b = g * kGroup;
    cullSpheresT(pc, P, L, blocks.x + b, blocks.y + b, blocks.z + b, blocks.r + b, kGroup, bm);
    uint64_t bits = 0;
    for (size_t j = 0; j < kGroup; ++j) bits |= uint64_t(bm[j]) << j;
    words[b / 64] |= bits << (b % 64);
  }
}

// One line of the grid (beams [lo, hi)): mixed returns (MixedEdgeRule) and normals, branch-free so
// that the interior of the line vectorises. Neighbours: left/right in the line (b -/+ 1: the caller
// keeps lo >= 1 and hi <= B - 1, or passes single border beams with el/er = 0), previous/next line
// (P*/N* point at line l -/+ 1, or at line l itself with ep/en = 0 at the grid's border).
struct GridLineArgs {
  float ja, jr, dmax2;
  int none_jump, any_jump;  // mixed_no_return_is_jump, MixedEdgeRule::AnyJump (else Opposite)
  int el, er, ep, en;       // the neighbour exists (inside the grid)
};

__attribute__((always_inline)) inline void gridLineT(const GridLineArgs& G, int lo, int hi, const float* __restrict X,
                                                     const float* __restrict Y, const float* __restrict Z,
                                                     const float* __restrict R, const float* __restrict PX,
                                                     const float* __restrict PY, const float* __restrict PZ,
                                                     const float* __restrict PR, const float* __restrict NX,
                                                     const float* __restrict NY, const float* __restrict NZ,
                                                     const float* __restrict NR, uint8_t* __restrict mixed,
                                                     float* __restrict onx, float* __restrict ony,
                                                     float* __restrict onz) {
  const float ja = G.ja, jr = G.jr, dmax2 = G.dmax2;
  const int nj = G.none_jump, any = G.any_jump, el = G.el, er = G.er, ep = G.ep, en = G.en;
  for (int b = lo; b < hi; ++b) {
    const float r = R[b], x = X[b], y = Y[b], z = Z[b];
    const int self = int(r == r);
    // Per neighbour: has a return, range jump, usable for the normal (no jump, near enough).
    const float rl = R[b - el], rr = R[b + er], rp = PR[b], rn = NR[b];
    const int hl = el & int(rl == rl), hr = er & int(rr == rr), hp = ep & int(rp == rp), hn = en & int(rn == rn);
    const int jl = int(std::fabs(r - rl) > ja + jr * std::min(r, rl));
    const int jrr = int(std::fabs(r - rr) > ja + jr * std::min(r, rr));
    const int jp = int(std::fabs(r - rp) > ja + jr * std::min(r, rp));
    const int jn = int(std::fabs(r - rn) > ja + jr * std::min(r, rn));
    // Mixed: a neighbour inside the grid jumps (or has no return, with none_jump).
    const int ml = (hl & jl) | (el & (1 - hl) & nj), mr = (hr & jrr) | (er & (1 - hr) & nj);
    const int mp = (hp & jp) | (ep & (1 - hp) & nj), mn = (hn & jn) | (en & (1 - hn) & nj);
    const int mx = any ? (ml | mr | mp | mn) : ((ml & mr) | (mp & mn));
    mixed[b] = uint8_t(self & mx);
    // Normals from the usable neighbours (self where one side is not usable).
    const float xl = X[b - el], yl = Y[b - el], zl = Z[b - el], xr = X[b + er], yr = Y[b + er], zr = Z[b + er];
    const float xp = PX[b], yp = PY[b], zp = PZ[b], xn = NX[b], yn = NY[b], zn = NZ[b];
    auto d2 = [&](float a, float bb, float c) { return (a - x) * (a - x) + (bb - y) * (bb - y) + (c - z) * (c - z); };
    const int ul = hl & (1 - jl) & int(d2(xl, yl, zl) <= dmax2), ur = hr & (1 - jrr) & int(d2(xr, yr, zr) <= dmax2);
    const int up = hp & (1 - jp) & int(d2(xp, yp, zp) <= dmax2), un = hn & (1 - jn) & int(d2(xn, yn, zn) <= dmax2);
    const float ax = ur ? xr : x, ay = ur ? yr : y, az = ur ? zr : z;  // ia
    const float bx = ul ? xl : x, by = ul ? yl : y, bz = ul ? zl : z;  // ib
    const float cx_ = un ? xn : x, cy_ = un ? yn : y, cz_ = un ? zn : z;  // ic
    const float dx_ = up ? xp : x, dy_ = up ? yp : y, dz_ = up ? zp : z;  // id
    const float ux = ax - bx, uy = ay - by, uz = az - bz;
    const float vx = cx_ - dx_, vy = cy_ - dy_, vz = cz_ - dz_;
    const float cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    const float len = std::sqrt(cx * cx + cy * cy + cz * cz);
    const int ok = self & (ul | ur) & (up | un) & int(len > 0);
    onx[b] = ok ? cx / len : kNaN;
    ony[b] = ok ? cy / len : kNaN;
    onz[b] = ok ? cz / len : kNaN;
  }
}

RC_FUSION_CLONES void gridLine(const GridLineArgs& G, int lo, int hi, const float* X, const float* Y, const float* Z,
                               const float* R, const float* PX, const float* PY, const float* PZ, const float* PR,
                               const float* NX, const float* NY, const float* NZ, const float* NR, uint8_t* mixed,
                               float* onx, float* ony, float* onz) {
  gridLineT(G, lo, hi, X, Y, Z, R, PX, PY, PZ, PR, NX, NY, NZ, NR, mixed, onx, ony, onz);
}

}  // namespace

struct Fuser::Impl {
  LaserRig rig;
  FusionConfig cfg;
  FusionStats stats;

  // Beam tables (per beam geometry of the sweep).
  int table_beams = -1;
  double table_amin = 0, table_astep = 0;
  // Per beam: v = R_jl [cos b, sin b, 0] and its Rodrigues parts.
  std::vector<float> vx, vy, vz, avx, avy, avz, adv;
  // Per line scratch: joint cos/sin, robot and world points of every beam; beam stamp offsets.
  std::vector<float> cq, sq, lrx, lry, lrz;
  std::vector<int64_t> boff;

  // Per point scratch (SoA).
  std::vector<float> px, py, pz;  // world
  std::vector<float> nx, ny, nz;  // world normals
  std::vector<float> normals3;    // interleaved, for normals() (built on the first call after a sweep)
  bool normals3_ready = true;
  std::vector<float> gx, gy, gz, gr;   // lines * beams: world point, range (NaN: no return)
  std::vector<uint8_t> pmixed;         // per point: mixed return (MixedEdgeRule)
  std::vector<float> bsx, bsy, bsz, bsr;  // block bounding spheres (padded to whole chunks)
  size_t nblocks = 0;                     // blocks with points
  std::vector<float> gsx, gsy, gsz, gsr;  // group bounding spheres (kGroup blocks)
  std::array<uint64_t, kChunkBlocks / 64> bbits;  // culling result of the current chunk and image, bits
  std::vector<int32_t> pid;       // p, or -(p + 1) for mixed returns
  std::vector<float> tf;          // beam stamp - sweep start, us (float: best-view time ties)
  std::vector<uint32_t> edges;    // edge maps of the thermal images (ThermalEdgeMode::Reject), bits
  std::vector<uint32_t> edge_row;
  std::unique_ptr<ChunkState> chunk_state;  // images(): the current chunk's assignment state
  std::vector<ImageRef> rgb_refs, th_refs;  // finishChunk's view of the images
  // One image to fuse (not pruned, pose known): its camera, depth buffer and scoring constants.
  struct Job {
    PreparedCamera pc;
    int image;
    bool thermal;
    const float* temperature;  // thermal
    ScoreArgs A;               // zbuf and edge set once the buffers are allocated
    size_t zoff, eoff;         // offsets in zbufs / edges
    size_t inside;             // points inside the image (pass 1)
    bool used;                 // improved some point (pass 2)
  };
  std::vector<Job> jobs;
  std::vector<float> zbufs;   // every job's depth buffer, one after the other
  std::vector<uint64_t> any;  // per job, a bit per block: a point to test (pass 1 -> pass 2)
  std::vector<float> csx, csy, csz, csr;  // chunk bounding spheres
  std::vector<uint8_t> cmask;             // per job and chunk: may be in view
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (chunk, job) with a point to test
  std::vector<Run> runs;  // of the current image
  // Images kept in this sweep (frame pruning): pose, model, kind.
  struct Kept {
    Isometry3d T;
    const CameraModel* model;
    bool thermal;
  };
  std::vector<Kept> kept;
  // True (and the image is to be skipped) if pruning is on and an image of the same kind and
  // model kept before lies within the translation and rotation limits; else records it as kept.
  bool duplicate(const Isometry3d& T, const CameraModel* m, bool thermal) {
    if (!(cfg.frame_prune_translation_m > 0)) return false;
    const double dmax = cfg.frame_prune_translation_m;
    // Rotation angle from the trace: cos(th) = (tr(Ra^T Rb) - 1) / 2.
    const double cmin = std::cos(cfg.frame_prune_rotation_rad);
    for (const Kept& k : kept) {
      if (k.thermal != thermal || !(*k.model == *m)) continue;
      if ((k.T.translation() - T.translation()).norm() > dmax) continue;
      const double c = 0.5 * ((k.T.linear().transpose() * T.linear()).trace() - 1.0);
      if (c >= cmin) return true;
    }
    kept.push_back({T, m, thermal});
    return false;
  }
  std::vector<ModelInfo> models;  // validated models
  double spacing_rad = 0;        // angular point spacing of the sweep (for the depth buffer)

  const ModelInfo& model(const CameraModel& m, const char* who) {
    for (const auto& mi : models)
      if (mi.model == m) return mi;
    try {
      m.validate();
    } catch (const std::exception& e) {
      throw InvalidInput(std::string(who) + ": camera model: " + e.what());
    }
    if (models.size() > 16) models.erase(models.begin());
    models.push_back(modelInfo(m));
    return models.back();
  }

  void beamTables(const SweepData& s);
  void geometry(const SweepData& s, const PoseBuffer& poses, FusedCloud& out);
  void edgesAndNormals(const SweepData& s, FusedCloud& out);
  void normalsAndBlocks(const SweepData& s, FusedCloud& out);
  bool cameraPose(int64_t stamp, const Isometry3d& T_robot_camera, const std::optional<Isometry3d>& T_world_camera,
                  const PoseBuffer& poses, const FusedCloud& out, Isometry3d& T) const;
  void cull(const PreparedCamera& pc, size_t n, size_t b0);
  int cellPx(const PreparedCamera& pc) const;
  void images(const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
              const std::vector<const ThermalImage*>& thermal, FusedCloud& out);
  void finishChunk(FusedCloud& out, size_t a0, size_t m, const std::vector<const RgbImage*>& rgb,
                   const std::vector<const ThermalImage*>& thermal);
  void fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
            const std::vector<const ThermalImage*>& thermal, FusedCloud& out);
};

// ------------------------------------------------------------------------------------------
// Geometry

void Fuser::Impl::beamTables(const SweepData& s) {
  if (table_beams == s.beams && table_amin == s.angle_min_rad && table_astep == s.angle_step_rad) return;
  const int n = s.beams;
  for (auto* v : {&vx, &vy, &vz, &avx, &avy, &avz, &adv}) v->resize(n);
  const Eigen::Matrix3d R = rig.chain.T_joint_laser.linear();
  const Eigen::Vector3d a = rig.chain.axis;
  for (int b = 0; b < n; ++b) {
    const double ang = s.angle_min_rad + b * s.angle_step_rad;
    const Eigen::Vector3d v = R * Eigen::Vector3d(std::cos(ang), std::sin(ang), 0.0);
    const Eigen::Vector3d axv = a.cross(v);
    vx[b] = float(v.x());
    vy[b] = float(v.y());
    vz[b] = float(v.z());
    avx[b] = float(axv.x());
    avy[b] = float(axv.y());
    avz[b] = float(axv.z());
    adv[b] = float(a.dot(v));
  }
  table_beams = n;
  table_amin = s.angle_min_rad;
  table_astep = s.angle_step_rad;
}

void Fuser::Impl::geometry(const SweepData& s, const PoseBuffer& poses, FusedCloud& out) {
  s.validate();
  out.sweep_id = s.sweep_id;
  out.start_us = out.end_us = 0;
  out.T_world_robot_start = out.T_world_robot_end = Isometry3d::Identity();
  out.hot_threshold_c = kNaN;
  out.lines = s.lines;
  out.beams = s.beams;
  stats = FusionStats{};
  stats.beams = size_t(s.lines) * s.beams;
  if (s.lines == 0) {
    out.resize(0);
    px.clear();
    normals3.clear();
    nx.clear();
    normals3_ready = true;
    return;
  }
  out.start_us = s.startUs();
  out.end_us = s.endUs();
  const Isometry3d T_start = poses.require(out.start_us);
  if (cfg.motion_compensation && !poses.covers(out.start_us, out.end_us))
    poses.require(out.end_us);  // throws OutOfRange with the range
  out.T_world_robot_start = T_start;
  out.T_world_robot_end = cfg.motion_compensation ? poses.require(out.end_us) : T_start;
  beamTables(s);

  const size_t cells = size_t(s.lines) * s.beams;
  size_t n = 0;
  for (size_t k = 0; k < cells; ++k) {
    const float r = s.ranges_m[k];
    if (r >= rig.range_min_m && r <= rig.range_max_m && r > 0) ++n;
  }
  // Columns the loop below writes fully are only resized (their memory is reused across sweeps).
  const size_t n3 = 3 * n;
  out.xyz_world.resize(n3);
  out.xyz_sensor.resize(n3);
  out.stamps_us.resize(n);
  out.intensity.resize(n);
  out.grid_index.resize(n);
  // Written for every point by images() (or set to "no view" by Fuser::geometry).
  out.rgb.resize(n3);
  out.temperature_c.resize(n);
  out.glancing_rad.resize(n);
  out.thermal_frame_ids.resize(n);
  out.flags.assign(n, 0);
  px.resize(n);
  py.resize(n);
  pz.resize(n);
  tf.resize(n);
  for (auto* v : {&gx, &gy, &gz, &gr}) v->resize(cells);

  // Robot-from-joint and the joint's fixed offset (T_joint_laser translation) in Rodrigues form.
  const Isometry3d T_robot_joint = rig.T_robot_head * rig.chain.T_head_joint;
  const Eigen::Matrix3d M = T_robot_joint.linear();
  const Eigen::Vector3d a = rig.chain.axis, tl = rig.chain.T_joint_laser.translation();
  const Eigen::Vector3d axt = a.cross(tl);
  const double adt = a.dot(tl);
  const float m[9] = {float(M(0, 0)), float(M(0, 1)), float(M(0, 2)), float(M(1, 0)), float(M(1, 1)),
                      float(M(1, 2)), float(M(2, 0)), float(M(2, 1)), float(M(2, 2))};
  const Eigen::Vector3d tr = T_robot_joint.translation();

  const double bt_us = s.beam_time_s * 1e6;
  const double rmax = rig.range_max_m + T_robot_joint.translation().norm() + tl.norm();
  // Max rotation per linear segment: the chord of a rotation by th shortens a vector by
  // 1 - cos(th / 2) ~ th^2 / 8 at its middle; keep that below the tolerance at rmax.
  const double max_seg_rad = std::sqrt(8.0 * cfg.pose_tolerance_m / rmax);
  const auto& samples = poses.samples();

  cq.resize(s.beams);
  sq.resize(s.beams);
  for (auto* v : {&lrx, &lry, &lrz}) v->resize(s.beams);
  boff.resize(s.beams);
  for (int b = 0; b < s.beams; ++b) boff[b] = int64_t(std::llround(b * bt_us));
  size_t p = 0;
  for (int l = 0; l < s.lines; ++l) {
    const size_t base = size_t(l) * s.beams;
    const float* q = &s.joint_rad[base];
    // Joint angle sines and cosines: around the line's middle angle by series (the joint moves
    // little within a line), exactly otherwise.
    const double qm = q[s.beams / 2];
    double dmax = 0;
    {
      // Four partial maxima: one would be a chain of dependent maxsd.
      double m4[4] = {0, 0, 0, 0};
      int b = 0;
      for (; b + 4 <= s.beams; b += 4)
        for (int t = 0; t < 4; ++t) m4[t] = std::max(m4[t], std::fabs(double(q[b + t]) - qm));
      for (; b < s.beams; ++b) m4[0] = std::max(m4[0], std::fabs(double(q[b]) - qm));
      dmax = std::max(std::max(m4[0], m4[1]), std::max(m4[2], m4[3]));
    }
    if (dmax <= 0.2) {
      jointSeries(q, s.beams, qm, std::cos(qm), std::sin(qm), cq.data(), sq.data());
    } else {
      for (int b = 0; b < s.beams; ++b) {
        cq[b] = float(std::cos(double(q[b])));
        sq[b] = float(std::sin(double(q[b])));
      }
    }
    // Segments of the line over which the pose is linear within tolerance: breaks at odometry
    // samples (the buffer's translation is piecewise linear between them) and where the rotation
    // over a segment would exceed max_seg_rad.
    const int64_t t0 = s.line_stamps_us[l];
    const int64_t t1 = t0 + int64_t(std::llround((s.beams - 1) * bt_us));
    std::vector<int64_t> breaks{t0};
    if (cfg.motion_compensation) {
      auto it = std::upper_bound(samples.begin(), samples.end(), t0,
                                 [](int64_t v, const PoseBuffer::Sample& smp) { return v < smp.stamp_us; });
      for (; it != samples.end() && it->stamp_us < t1; ++it) breaks.push_back(it->stamp_us);
    }
    breaks.push_back(t1);
    std::vector<std::pair<int64_t, Isometry3d>> knots;
    knots.emplace_back(t0, cfg.motion_compensation ? poses.require(t0) : T_start);
    for (size_t k = 1; k < breaks.size(); ++k) {
      if (breaks[k] <= knots.back().first) continue;
      const Isometry3d Tk = cfg.motion_compensation ? poses.require(breaks[k]) : T_start;
      const double th = rc::geometry::rotationAngle(knots.back().second, Tk);
      const int sub = th > max_seg_rad ? int(std::ceil(th / max_seg_rad)) : 1;
      const int64_t ta = knots.back().first;
      for (int j = 1; j < sub; ++j) {
        const int64_t tj = ta + (breaks[k] - ta) * j / sub;
        if (tj > knots.back().first) knots.emplace_back(tj, poses.require(tj));
      }
      knots.emplace_back(breaks[k], Tk);
    }
    if (knots.size() == 1) knots.push_back(knots.front());

    // Per segment of the line (the beams whose stamps it spans), every beam's robot and world
    // point in the vectorised beamPoints, then the beams with a return are compacted.
    size_t seg = 0;
    int lo = 0;
    const float* rr = &s.ranges_m[base];
    while (lo < s.beams) {
      int hi = lo;
      // Beam b belongs to segment seg while its stamp is <= the segment's end (the last takes the rest).
      if (seg + 2 >= knots.size())
        hi = s.beams;
      else
        while (hi < s.beams && double(t0) + hi * bt_us <= double(knots[seg + 1].first)) ++hi;
      if (hi > lo) {
        const Isometry3d& A = knots[seg].second;
        const Isometry3d& Bk = knots[seg + 1].second;
        BeamArgs g;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) {
            g.Ra[3 * r + c] = float(A.linear()(r, c));
            g.Rd[3 * r + c] = float(Bk.linear()(r, c) - A.linear()(r, c));
          }
          g.ta[r] = float(A.translation()(r));
          g.td[r] = float(Bk.translation()(r) - A.translation()(r));
        }
        for (int e = 0; e < 9; ++e) g.m[e] = m[e];
        for (int r = 0; r < 3; ++r) {
          g.tr[r] = float(tr(r));
          g.tl[r] = float(tl(r));
          g.axt[r] = float(axt(r));
          g.a[r] = float(a(r));
        }
        g.adt = float(adt);
        const double seg_t0 = double(knots[seg].first);
        const double span = double(knots[seg + 1].first - knots[seg].first);
        const double seg_inv = span > 0 ? 1.0 / span : 0.0;
        g.u0 = float((double(t0) - seg_t0) * seg_inv);
        g.du = float(bt_us * seg_inv);
        beamPoints(g, lo, hi, rr, cq.data(), sq.data(), vx.data(), vy.data(), vz.data(), avx.data(), avy.data(),
                   avz.data(), adv.data(), lrx.data(), lry.data(), lrz.data(), gx.data() + base, gy.data() + base,
                   gz.data() + base);
      }
      lo = hi;
      if (seg + 2 < knots.size()) ++seg;
    }
    const float rmin = float(rig.range_min_m), rmaxf = float(rig.range_max_m);
    // The line's ranges in the grid (NaN without a return), for edges and normals.
    float* __restrict grl = gr.data() + base;
    for (int b = 0; b < s.beams; ++b) {
      const float r = rr[b];
      grl[b] = (r >= rmin && r <= rmaxf && r > 0) ? r : kNaN;
    }
    // The beams with a return, run by run.
    const RunOut o{out.xyz_sensor.data(), out.xyz_world.data(), px.data(), py.data(), pz.data(), tf.data(),
                   out.intensity.data(), out.stamps_us.data(), out.grid_index.data()};
    const float* in = s.intensities.empty() ? nullptr : s.intensities.data() + base;
    for (int b = 0; b < s.beams;) {
      while (b < s.beams && !(grl[b] == grl[b])) ++b;
      int e = b;
      while (e < s.beams && grl[e] == grl[e]) ++e;
      if (e > b) {
#if defined(__x86_64__)
        if (hasAvx512())
          copyRunAvx512(b, e, p, o, lrx.data(), lry.data(), lrz.data(), gx.data() + base, gy.data() + base,
                        gz.data() + base, in, boff.data(), t0, out.start_us, int32_t(base));
        else
#endif
          copyRun(b, e, p, o, lrx.data(), lry.data(), lrz.data(), gx.data() + base, gy.data() + base,
                  gz.data() + base, in, boff.data(), t0, out.start_us, int32_t(base));
        p += size_t(e - b);
      }
      b = e;
    }
  }
  stats.points = n;
  edgesAndNormals(s, out);
  normalsAndBlocks(s, out);
}

// Mixed returns and normals over the grid (gridLine), then per point.
void Fuser::Impl::edgesAndNormals(const SweepData& s, FusedCloud& out) {
  const size_t n = out.size();
  const int L = s.lines, B = s.beams;
  GridLineArgs G;
  G.ja = float(cfg.mixed_jump_m);
  G.jr = float(cfg.mixed_jump_rel);
  G.dmax2 = float(cfg.normal_max_neighbour_m * cfg.normal_max_neighbour_m);
  G.none_jump = cfg.mixed_no_return_is_jump ? 1 : 0;
  G.any_jump = cfg.mixed_edge_rule == MixedEdgeRule::AnyJump ? 1 : 0;
  nx.resize(n);
  ny.resize(n);
  nz.resize(n);
  pmixed.resize(n);
  // Line by line, the runs of beams with a return (in point order, as geometry() numbered them):
  // gridLine reads the grid and writes straight into the point arrays.
  size_t p = 0;
  for (int l = 0; l < L; ++l) {
    const size_t base = size_t(l) * B;
    const size_t pb = l > 0 ? base - B : base, nbase = l + 1 < L ? base + B : base;
    G.ep = l > 0 ? 1 : 0;
    G.en = l + 1 < L ? 1 : 0;
    const float* grl = gr.data() + base;
    auto run = [&](int lo, int hi, int el, int er, size_t p_lo) {
      if (hi <= lo) return;
      GridLineArgs g = G;
      g.el = el;
      g.er = er;
      // Outputs indexed by beam: shifted so that beam lo lands on point p_lo.
      const ptrdiff_t off = ptrdiff_t(p_lo) - lo;
      gridLine(g, lo, hi, gx.data() + base, gy.data() + base, gz.data() + base, gr.data() + base, gx.data() + pb,
               gy.data() + pb, gz.data() + pb, gr.data() + pb, gx.data() + nbase, gy.data() + nbase, gz.data() + nbase,
               gr.data() + nbase, pmixed.data() + off, nx.data() + off, ny.data() + off, nz.data() + off);
    };
    for (int b = 0; b < B;) {
      while (b < B && !(grl[b] == grl[b])) ++b;
      int e = b;
      while (e < B && grl[e] == grl[e]) ++e;
      if (e > b) {
        if (B == 1) {
          run(0, 1, 0, 0, p);
        } else {
          // The grid's first and last beams have one neighbour in the line.
          const int lo = std::max(b, 1), hi = std::min(e, B - 1);
          if (b == 0) run(0, 1, 0, 1, p);
          run(lo, std::max(lo, hi), 1, 1, p + size_t(lo - b));
          if (e == B) run(B - 1, B, 1, 0, p + size_t(B - 1 - b));
        }
        p += size_t(e - b);
      }
      b = e;
    }
  }
  const uint8_t mixed_on = cfg.mixed_edge_rule != MixedEdgeRule::Off ? 1 : 0;
  uint8_t* __restrict flags = out.flags.data();
  const uint8_t* __restrict pm = pmixed.data();
  pid.resize(n);
  int32_t* __restrict pi = pid.data();
  size_t mixed = 0;
  for (size_t q = 0; q < n; ++q) {
    const uint8_t m = pm[q] & mixed_on;
    flags[q] |= uint8_t(m * FlagMixedEdge);
    mixed += m;
    pi[q] = m ? -int32_t(q) - 1 : int32_t(q);
  }
  stats.mixed += mixed;
}

// Spheres holding every `per` consecutive spheres of (x, y, z, r) (from their bounding box).
void enclose(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z,
             const std::vector<float>& r, size_t per, std::vector<float>& ox, std::vector<float>& oy,
             std::vector<float>& oz, std::vector<float>& orad) {
  const size_t n = x.size(), m = (n + per - 1) / per;
  ox.resize(m);
  oy.resize(m);
  oz.resize(m);
  orad.resize(m);
  for (size_t c = 0; c < m; ++c) {
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t b = c * per; b < std::min(n, (c + 1) * per); ++b) {
      lo[0] = std::min(lo[0], x[b] - r[b]);
      hi[0] = std::max(hi[0], x[b] + r[b]);
      lo[1] = std::min(lo[1], y[b] - r[b]);
      hi[1] = std::max(hi[1], y[b] + r[b]);
      lo[2] = std::min(lo[2], z[b] - r[b]);
      hi[2] = std::max(hi[2], z[b] + r[b]);
    }
    ox[c] = 0.5f * (lo[0] + hi[0]);
    oy[c] = 0.5f * (lo[1] + hi[1]);
    oz[c] = 0.5f * (lo[2] + hi[2]);
    const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    orad[c] = 0.5f * std::sqrt(dx * dx + dy * dy + dz * dz) * 1.0001f + 1e-4f;
  }
}

void Fuser::Impl::normalsAndBlocks(const SweepData& s, FusedCloud& out) {
  const size_t n = out.size();
  const int L = s.lines, B = s.beams;
  const float dmax2 = float(cfg.normal_max_neighbour_m * cfg.normal_max_neighbour_m);
  const float ja = float(cfg.mixed_jump_m), jr = float(cfg.mixed_jump_rel);
  // A usable neighbour of point p (grid cell kp) in the grid: has a return, no range jump, within
  // normal_max_neighbour_m. Returns its cell, or -1.
  auto nb = [&](size_t kp, int l, int b) -> int64_t {
    if (l < 0 || l >= L || b < 0 || b >= B) return -1;
    const size_t k = size_t(l) * B + b;
    const float rp = gr[kp], rq = gr[k];
    if (!(rq == rq)) return -1;
    if (std::fabs(rp - rq) > ja + jr * std::min(rp, rq)) return -1;
    const float dx = gx[k] - gx[kp], dy = gy[k] - gy[kp], dz = gz[k] - gz[kp];
    return dx * dx + dy * dy + dz * dz <= dmax2 ? int64_t(k) : -1;
  };
  // Angular spacing across lines (a sample of points with a normal), for the depth buffer's cell size.
  double spacing_sum = 0;
  size_t spacing_n = 0;
  for (size_t p = 0; p < n; p += 64) {
    if (!(nx[p] == nx[p])) continue;
    const size_t kp = size_t(out.grid_index[p]);
    const int l = int(kp / B), b = int(kp % B);
    const int64_t c1 = nb(kp, l + 1, b);
    if (c1 < 0) continue;
    const float dx = gx[c1] - gx[kp], dy = gy[c1] - gy[kp], dz = gz[c1] - gz[kp];
    spacing_sum += std::sqrt(dx * dx + dy * dy + dz * dz) / std::max(gr[kp], 0.05f);
    ++spacing_n;
  }
  const double across = spacing_n ? spacing_sum / double(spacing_n) : std::fabs(s.angle_step_rad);
  spacing_rad = std::max(std::fabs(s.angle_step_rad), across);
  normals3_ready = false;  // interleaved on demand by normals()
  // Culling blocks: bounding spheres of kBlock consecutive points.
  // The arrays are padded to whole chunks with spheres that are never in view (radius -1e30), so
  // that culling works on fixed-size groups.
  const size_t nb_blocks = (n + kBlock - 1) / kBlock;
  nblocks = nb_blocks;
  const size_t padded = (nb_blocks + kChunkBlocks - 1) / kChunkBlocks * kChunkBlocks;
  bsx.assign(padded, 0.0f);
  bsy.assign(padded, 0.0f);
  bsz.assign(padded, 0.0f);
  bsr.assign(padded, -1e30f);
  size_t k0 = 0;
#if defined(__x86_64__)
  if (hasAvx512()) {
    k0 = n / kBlock;  // the whole blocks
    blockSpheresAvx512(px.data(), py.data(), pz.data(), k0, bsx.data(), bsy.data(), bsz.data(), bsr.data());
  }
#endif
  for (size_t k = k0; k < nb_blocks; ++k) {
    const size_t a = k * kBlock, e = std::min(n, a + kBlock);
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t p = a; p < e; ++p) {
      lo[0] = std::min(lo[0], px[p]);
      hi[0] = std::max(hi[0], px[p]);
      lo[1] = std::min(lo[1], py[p]);
      hi[1] = std::max(hi[1], py[p]);
      lo[2] = std::min(lo[2], pz[p]);
      hi[2] = std::max(hi[2], pz[p]);
    }
    bsx[k] = 0.5f * (lo[0] + hi[0]);
    bsy[k] = 0.5f * (lo[1] + hi[1]);
    bsz[k] = 0.5f * (lo[2] + hi[2]);
    const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    bsr[k] = 0.5f * std::sqrt(dx * dx + dy * dy + dz * dz) * 1.0001f + 1e-4f;
  }
  // Group spheres (kGroup blocks), each holding its blocks' spheres: culled first.
  enclose(bsx, bsy, bsz, bsr, kGroup, gsx, gsy, gsz, gsr);
}

// ------------------------------------------------------------------------------------------
// Images

bool Fuser::Impl::cameraPose(int64_t stamp, const Isometry3d& T_robot_camera,
                             const std::optional<Isometry3d>& T_world_camera, const PoseBuffer& poses,
                             const FusedCloud& out, Isometry3d& T) const {
  const int64_t margin = int64_t(cfg.image_time_margin_s * 1e6);
  if (stamp < out.start_us - margin || stamp > out.end_us + margin) return false;
  if (T_world_camera) {
    T = *T_world_camera;
    return true;
  }
  if (!cfg.motion_compensation) {
    T = out.T_world_robot_start * T_robot_camera;
    return true;
  }
  const auto Tr = poses.at(stamp);
  if (!Tr) return false;
  T = *Tr * T_robot_camera;
  return true;
}

// The runs of points of blocks [b0, b1) whose culling spheres may be in view (sphere vs the
// frustum's side planes).
void Fuser::Impl::cull(const PreparedCamera& pc, size_t n, size_t b0) {
  runs.clear();
  const Frustum f = frustumOf(pc);
  // The branch-free sphere tests (vectorised), groups then blocks, then runs of consecutive visible blocks.
  const size_t g0 = b0 / kGroup;
  const Spheres gs{gsx.data() + g0, gsy.data() + g0, gsz.data() + g0, gsr.data() + g0};
  const Spheres bs{bsx.data() + b0, bsy.data() + b0, bsz.data() + b0, bsr.data() + b0};
#if defined(__x86_64__)
  if (hasAvx512())
    cullChunkAvx512(pc, f, gs, bs, bbits.data());
  else
#endif
    cullChunk(pc, f, gs, bs, bbits.data());
  stats.projected += bitRuns(bbits.data(), bbits.size(), b0, n, 0, size_t(kRun), runs);
}

int Fuser::Impl::cellPx(const PreparedCamera& pc) const {
  if (cfg.zbuffer_cell_px > 0) return cfg.zbuffer_cell_px;
  const double f = std::max(pc.fx, pc.fy);
  const int cell = int(std::ceil(2.0 * spacing_rad * f));
  return std::clamp(cell, 2, std::max(2, std::min(pc.width, pc.height) / 4));
}

// Every image: the depth buffer from all its candidates (pass 1), then per candidate the occlusion
// test, the validity rules and the best-view comparison (pass 2). Both passes go chunk by chunk of
// points and, within a chunk, image by image, so that a chunk's points and state stay in cache
// while every image sees them (image by image over the whole sweep, the loops were bound by
// memory traffic). A point meets the images in the same order either way, so the result is the
// same. Sampling waits until a chunk's pairs are all scored (finishChunk: one sample per point,
// from its best image), except the thermal edge test of ThermalEdgeMode::Reject, which decides
// whether a view counts.
void Fuser::Impl::images(const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                         const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
  const size_t n = out.size();
  jobs.clear();
  kept.clear();
  // The images to use: pose, pruning, projection set-up, scoring constants.
  auto collect = [&](const auto& ims, size_t& pruned, const char* what, bool is_thermal) {
    for (size_t i = 0; i < ims.size(); ++i) {
      const auto* im = ims[i];
      Isometry3d T;
      if (!cameraPose(im->stamp_us, im->T_robot_camera, im->T_world_camera, poses, out, T)) continue;
      if (duplicate(T, &im->model, is_thermal)) {
        ++pruned;
        continue;
      }
      Job j;
      prepare(j.pc, model(im->model, what), T);
      j.image = int(i);
      j.thermal = is_thermal;
      j.temperature = nullptr;
      if constexpr (std::is_same_v<std::decay_t<decltype(*im)>, ThermalImage>) j.temperature = im->temperature_c.data();
      const int cell = cellPx(j.pc);
      const int gw = (j.pc.width + cell - 1) / cell + 1, gh = (j.pc.height + cell - 1) / cell + 1;
      ScoreArgs& A = j.A;
      A.grid = DepthGrid{1.0f / float(cell), gw, gw * gh};
      A.abs_tol = float(cfg.occlusion_abs_m);
      A.rel_tol = float(cfg.occlusion_rel);
      A.cell_rad = float(cell) / std::max(j.pc.fx, j.pc.fy);
      A.tie = float(cfg.frontal_tie_rad);
      A.cos_max_g = float(std::cos(is_thermal ? cfg.max_glancing_rad : cfg.rgb_max_glancing_rad));
      A.max_d = float(is_thermal ? cfg.thermal_max_distance_m : cfg.rgb_max_distance_m);
      A.stamp_f = float(im->stamp_us - out.start_us);
      A.image = int32_t(i);
      A.in_view = is_thermal ? kThInView : kRgbInView;
      A.visible = is_thermal ? kThVisible : kRgbVisible;
      A.width = j.pc.width;
      A.umax_i = float(j.pc.width - 1);
      A.vmax_i = float(j.pc.height - 1);
      A.zbuf = nullptr;
      A.edge = nullptr;
      j.zoff = j.eoff = 0;
      j.inside = 0;
      j.used = false;
      jobs.push_back(j);
    }
  };
  collect(thermal, stats.thermal_images_pruned, "ThermalImage", true);
  collect(rgb, stats.rgb_images_pruned, "RgbImage", false);
  size_t ztotal = 0;
  for (Job& j : jobs) {
    j.zoff = ztotal;
    ztotal += size_t(j.A.grid.dummy) + kScratch;
  }
  zbufs.assign(ztotal, std::numeric_limits<float>::infinity());
  for (Job& j : jobs) j.A.zbuf = zbufs.data() + j.zoff;
  const size_t blocks = nblocks;
  const size_t job_words = (blocks + 63) / 64;  // chunks start on a word (kChunkBlocks % 64 == 0)
  any.assign(jobs.size() * job_words, 0);
  const PointsView pts{px.data(), py.data(), pz.data(), nx.data(), ny.data(), nz.data(), pid.data()};
  static_assert(kChunkBlocks % 64 == 0, "a chunk's block bits start on a word");

  // Bounding spheres of the chunks, tested against every image first.
  const size_t chunks = (blocks + kChunkBlocks - 1) / kChunkBlocks;
  enclose(bsx, bsy, bsz, bsr, kChunkBlocks, csx, csy, csz, csr);
  cmask.resize(jobs.size() * chunks);
  for (size_t k = 0; k < jobs.size(); ++k) {
    const PreparedCamera& pc = jobs[k].pc;
    cullSpheres(pc, frustumOf(pc), Spheres{csx.data(), csy.data(), csz.data(), csr.data()}, chunks,
                cmask.data() + k * chunks);
  }

  // Pass 1: the depth buffers; the (chunk, image) pairs with a point to test, in chunk-major order.
  pairs.clear();
  for (size_t c = 0; c < chunks; ++c) {
    const size_t b0 = c * kChunkBlocks;
    for (size_t k = 0; k < jobs.size(); ++k) {
      if (!cmask[k * chunks + c]) continue;
      Job& j = jobs[k];
      cull(j.pc, n, b0);
      if (runs.empty()) continue;
      int marked = 0;
      j.inside += splatRuns(j.pc, pts, runs.data(), runs.size(), j.A.grid, zbufs.data() + j.zoff,
                            any.data() + k * job_words, marked);
      if (marked) pairs.push_back({uint32_t(c), uint32_t(k)});
    }
  }
  // The thermal edge maps (ThermalEdgeMode::Reject) of the images some point fell into.
  if (cfg.thermal_edge_mode == ThermalEdgeMode::Reject) {
    size_t etotal = 0;
    for (Job& j : jobs)
      if (j.thermal && j.inside > 0) {
        j.eoff = etotal;
        etotal += (size_t(j.pc.width) * j.pc.height + 31) / 32;
      }
    edges.resize(etotal);
    for (Job& j : jobs)
      if (j.thermal && j.inside > 0) {
        edge_row.resize(size_t(j.pc.width));
#if defined(__x86_64__)
        if (hasAvx512() && j.pc.width % 32 == 0 && j.pc.width >= 32)
          edgeMapAvx512(j.temperature, j.pc.width, j.pc.height, float(cfg.thermal_edge_step_c), edges.data() + j.eoff);
        else
#endif
          edgeMap(j.temperature, j.pc.width, j.pc.height, float(cfg.thermal_edge_step_c), edges.data() + j.eoff,
                  edge_row.data());
        j.A.edge = edges.data() + j.eoff;
      }
  }
  for (const Job& j : jobs) stats.projections += j.inside;

  // Pass 2 and the final sampling, chunk by chunk: the (chunk, image) pairs of a chunk are
  // consecutive (pass 1 made them in chunk-major order), so once they are scored the chunk's best
  // views are final and its points are sampled at once, while their state is in cache. The state
  // lives in chunk-sized arrays, indexed from the chunk's first point.
  if (!chunk_state) chunk_state = std::make_unique<ChunkState>();
  ChunkState& S = *chunk_state;
  rgb_refs.clear();
  th_refs.clear();
  for (const RgbImage* im : rgb) rgb_refs.push_back({im->bgr.data(), im->model.width, im->model.height, 0});
  for (const ThermalImage* im : thermal)
    th_refs.push_back({im->temperature_c.data(), im->model.width, im->model.height, int32_t(im->frame_id)});
  size_t next = 0;
  for (size_t c = 0; c < chunks; ++c) {
    const size_t a0 = c * kChunkPts, m = std::min(n, a0 + kChunkPts) - a0;
    std::fill_n(S.state, m, 0);
    std::fill_n(S.min_g, m, kNaN);
    for (ChunkState::View* b : {&S.th, &S.rgb}) {
      std::fill_n(b->g, m, std::numeric_limits<float>::infinity());
      std::fill_n(b->dt, m, 0.0f);
      std::fill_n(b->image, m, -1);
    }
    const PointsView cpts{px.data() + a0, py.data() + a0, pz.data() + a0, nx.data() + a0,
                          ny.data() + a0, nz.data() + a0, pid.data() + a0};
    for (; next < pairs.size() && pairs[next].first == c; ++next) {
      const size_t k = pairs[next].second;
      Job& j = jobs[k];
      const size_t b0 = c * kChunkBlocks, b1 = std::min(blocks, b0 + kChunkBlocks);
      runs.clear();
      bitRuns(any.data() + k * job_words + b0 / 64, (b1 - b0 + 63) / 64, b0, n, a0, 0, runs);
      const float* tfc = tf.data() + a0;
      const int used = j.thermal ? scoreThermal(j.pc, cpts, runs.data(), runs.size(), j.A, tfc, &S)
                                 : scoreRgb(j.pc, cpts, runs.data(), runs.size(), j.A, tfc, &S);
      j.used = j.used || used != 0;
    }
    finishChunk(out, a0, m, rgb, thermal);
  }
  for (const Job& j : jobs) {
    if (!j.used) continue;
    if (j.thermal)
      ++stats.thermal_images_used;
    else
      ++stats.rgb_images_used;
  }
}

// The indices i < m with a best view (image[i] >= 0), in order; returns their number.
__attribute__((always_inline)) inline size_t withView(const int32_t* __restrict image, size_t m,
                                                     uint32_t* __restrict list) {
  size_t cnt = 0;
  for (size_t i = 0; i < m; ++i) {
    list[cnt] = uint32_t(i);
    cnt += image[i] >= 0 ? 1 : 0;
  }
  return cnt;
}

// Prefetches both rows of the 2 x 2 neighbourhood of (u, v) in an image of Px bytes per pixel.
template <size_t Px>
__attribute__((always_inline)) inline void prefetchPixel(const ImageRef& r, float u, float v) {
  const int qu = std::clamp(int(u), 0, r.W - 1), qv = std::clamp(int(v), 0, r.H - 2);
  const char* row = static_cast<const char*>(r.data) + Px * (size_t(qv) * r.W + qu);
  __builtin_prefetch(row);
  __builtin_prefetch(row + Px * size_t(r.W));
}

// The points [a0, a0 + m) of one chunk, once their best views are known (state and best views in
// the chunk arrays): temperature and colour sampled from the best image, the frame used, the
// glancing angle, and the flags that explain a missing temperature or colour.
void Fuser::Impl::finishChunk(FusedCloud& out, size_t a0, size_t m, const std::vector<const RgbImage*>& rgb,
                              const std::vector<const ThermalImage*>& thermal) {
  const bool nearest = cfg.thermal_edge_mode == ThermalEdgeMode::Nearest;
  const bool mixed = cfg.thermal_edge_mode == ThermalEdgeMode::Mixed;
  const float band = float(cfg.thermal_mixed_band);
  const float edge_step = float(cfg.thermal_edge_step_c);
  // Local pointers: the uint8_t stores below may alias anything, which would make the compiler
  // reload every vector's data pointer after each of them.
  uint8_t* __restrict flags = out.flags.data() + a0;
  uint8_t* __restrict rgb_out = out.rgb.data() + 3 * a0;
  float* __restrict temp_out = out.temperature_c.data() + a0;
  float* __restrict glancing_out = out.glancing_rad.data() + a0;
  int32_t* __restrict frame_out = out.thermal_frame_ids.data() + a0;
  ChunkState& S = *chunk_state;
  const int32_t* __restrict st = S.state;
  const int32_t* __restrict th_image = S.th.image;
  const float* __restrict th_u = S.th.u;
  const float* __restrict th_v = S.th.v;
  const float* __restrict th_g = S.th.g;
  const int32_t* __restrict rgb_image = S.rgb.image;
  const float* __restrict rgb_u = S.rgb.u;
  const float* __restrict rgb_v = S.rgb.v;
  const float* __restrict min_g = S.min_g;
  const ImageRef* __restrict th_ref = th_refs.data();
  const ImageRef* __restrict rgb_ref = rgb_refs.data();
  // Defaults (no view), then the points with a best view, listed first so that the pixels a few
  // points ahead can be prefetched: the images are mostly not in cache.
  for (size_t i = 0; i < m; ++i) {
    temp_out[i] = kNaN;
    frame_out[i] = -1;
  }
  std::memset(rgb_out, 0, 3 * m);
  uint32_t* __restrict list = S.list;
  size_t cnt = withView(th_image, m, list);
  for (size_t k = 0; k < cnt; ++k) {
    const size_t i = list[k];
    if (k + kAhead < cnt) {
      const size_t q = list[k + kAhead];
      prefetchPixel<sizeof(float)>(th_ref[th_image[q]], th_u[q], th_v[q]);
    }
    const ImageRef& im = th_ref[th_image[i]];
    const int W = im.W, H = im.H;
    const float* T = static_cast<const float*>(im.data);
    const float u = th_u[i], v = th_v[i];
    const detail::Corners q = detail::corners(T, W, H, u, v);
    float t = q.bilinear();
    if (nearest) {
      const float lo = std::min(std::min(q.t00, q.t10), std::min(q.t01, q.t11));
      const float hi = std::max(std::max(q.t00, q.t10), std::max(q.t01, q.t11));
      if (hi - lo > edge_step) t = q.fu < 0.5f ? (q.fv < 0.5f ? q.t00 : q.t01) : (q.fv < 0.5f ? q.t10 : q.t11);
    }
    bool is_mixed = false;
    if (mixed && t == t) {
      float lo = t, hi = t;
      detail::widenBy3x3(T, W, H, u, v, lo, hi);
      is_mixed = detail::isMixedSample(t, lo, hi, edge_step, band);
    }
    if (is_mixed) {
      flags[i] |= FlagThermalEdge;  // before this only FlagMixedEdge is set: this marks the mixed sample
      glancing_out[i] = th_g[i];
    } else if (t == t) {
      temp_out[i] = t;
      frame_out[i] = im.frame_id;
      glancing_out[i] = th_g[i];
      flags[i] |= FlagTemperature;
    }
  }
  cnt = withView(rgb_image, m, list);
  for (size_t k = 0; k < cnt; ++k) {
    const size_t i = list[k];
    if (k + kAhead < cnt) {
      const size_t q = list[k + kAhead];
      prefetchPixel<3>(rgb_ref[rgb_image[q]], rgb_u[q], rgb_v[q]);
    }
    const ImageRef& im = rgb_ref[rgb_image[i]];
    const int W = im.W, H = im.H;
    const uint8_t* I = static_cast<const uint8_t*>(im.data);
    const float u = rgb_u[i], v = rgb_v[i];
    const float uf = std::floor(u), vf = std::floor(v), fu = u - uf, fv = v - vf;
    const int u0 = std::max(0, int(uf)), v0 = std::max(0, int(vf));
    const int u1 = std::min(W - 1, int(uf) + 1), v1 = std::min(H - 1, int(vf) + 1);
    const float w00 = (1 - fu) * (1 - fv), w10 = fu * (1 - fv), w01 = (1 - fu) * fv, w11 = fu * fv;
    const uint8_t *a00 = I + 3 * (v0 * W + u0), *a10 = I + 3 * (v0 * W + u1), *a01 = I + 3 * (v1 * W + u0),
                  *a11 = I + 3 * (v1 * W + u1);
    for (int ch = 0; ch < 3; ++ch) {
      const float val = w00 * a00[ch] + w10 * a10[ch] + w01 * a01[ch] + w11 * a11[ch];
      rgb_out[3 * i + (2 - ch)] = uint8_t(std::min(255.0f, val + 0.5f));
    }
    flags[i] |= FlagRgb;
  }
  // The flags that explain a missing temperature or colour, branch-free.
  FlagCounts c;
  explainFlags(m, st, min_g, flags, glancing_out, c);
  stats.with_rgb += size_t(c.rgb);
  stats.with_temperature += size_t(c.temperature);
  stats.occluded += size_t(c.occluded);
  stats.glancing += size_t(c.glancing);
  stats.too_far += size_t(c.too_far);
  stats.thermal_edge += size_t(c.edge);
}
void Fuser::Impl::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
  // Images: the model is validated once per distinct model (cached), the rest every time.
  auto posesOk = [](const Isometry3d& T, const std::optional<Isometry3d>& W) {
    return T.matrix().allFinite() && (!W || W->matrix().allFinite());
  };
  for (const RgbImage* im : rgb) {
    if (!im) throw InvalidInput("Fuser::fuse: null RGB image");
    model(im->model, "RgbImage");
    if (im->bgr.size() != size_t(im->model.width) * im->model.height * 3 || !posesOk(im->T_robot_camera, im->T_world_camera))
      im->validate();
  }
  for (const ThermalImage* im : thermal) {
    if (!im) throw InvalidInput("Fuser::fuse: null thermal image");
    model(im->model, "ThermalImage");
    if (im->temperature_c.size() != size_t(im->model.width) * im->model.height ||
        !posesOk(im->T_robot_camera, im->T_world_camera))
      im->validate();
  }
  const double t0 = cpuSeconds();
  geometry(sweep, poses, out);
  const double t1 = cpuSeconds();
  stats.seconds_geometry = t1 - t0;
  stats.rgb_images = rgb.size();
  stats.thermal_images = thermal.size();
  const size_t n = out.size();
  if (n > 0) {
    images(poses, rgb, thermal, out);  // writes every point's temperature, colour and glancing angle
    if (!std::isnan(cfg.hot_threshold_c) || stats.with_temperature >= 10) binarise(out, cfg.hot_threshold_c);
  }
  const double t2 = cpuSeconds();
  stats.seconds_images = t2 - t1;
  stats.seconds_total = t2 - t0;
}

// ------------------------------------------------------------------------------------------

Fuser::Fuser(LaserRig rig, FusionConfig config) : impl_(std::make_unique<Impl>()) {
  rig.validate();
  config.validate();
  impl_->rig = std::move(rig);
  impl_->cfg = config;
}
Fuser::~Fuser() = default;
Fuser::Fuser(Fuser&&) noexcept = default;
Fuser& Fuser::operator=(Fuser&&) noexcept = default;

const LaserRig& Fuser::rig() const { return impl_->rig; }
const FusionConfig& Fuser::config() const { return impl_->cfg; }
void Fuser::setConfig(const FusionConfig& c) {
  c.validate();
  impl_->cfg = c;
}
const std::vector<float>& Fuser::normals() const {
  Impl& m = *impl_;
  if (!m.normals3_ready) {
    const size_t n = m.nx.size();
    m.normals3.resize(3 * n);
    for (size_t p = 0; p < n; ++p) {
      m.normals3[3 * p] = m.nx[p];
      m.normals3[3 * p + 1] = m.ny[p];
      m.normals3[3 * p + 2] = m.nz[p];
    }
    m.normals3_ready = true;
  }
  return m.normals3;
}
const FusionStats& Fuser::lastStats() const { return impl_->stats; }

FusedCloud Fuser::geometry(const SweepData& sweep, const PoseBuffer& poses) {
  const double t0 = cpuSeconds();
  FusedCloud out;
  impl_->geometry(sweep, poses, out);
  std::fill(out.rgb.begin(), out.rgb.end(), uint8_t(0));
  std::fill(out.temperature_c.begin(), out.temperature_c.end(), kNaN);
  std::fill(out.glancing_rad.begin(), out.glancing_rad.end(), kNaN);
  std::fill(out.thermal_frame_ids.begin(), out.thermal_frame_ids.end(), -1);
  impl_->stats.seconds_geometry = impl_->stats.seconds_total = cpuSeconds() - t0;
  return out;
}

FusedCloud Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal) {
  FusedCloud out;
  impl_->fuse(sweep, poses, rgb, thermal, out);
  return out;
}

void Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                 const std::vector<const ThermalImage*>& thermal, FusedCloud& out) {
  impl_->fuse(sweep, poses, rgb, thermal, out);
}

FusedCloud Fuser::fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<RgbImage>& rgb,
                       const std::vector<ThermalImage>& thermal) {
  std::vector<const RgbImage*> r;
  std::vector<const ThermalImage*> t;
  for (const auto& im : rgb) r.push_back(&im);
  for (const auto& im : thermal) t.push_back(&im);
  return fuse(sweep, poses, r, t);
}

}  // namespace rc::fusion
