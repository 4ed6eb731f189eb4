// The generic kernels of the fuser: every per-point loop, written so that GCC vectorises it
// (float structure of arrays, branch-free selects, masks instead of 0/1 integers where GCC 12
// gives up otherwise) and cloned for AVX-512, AVX2 and baseline x86-64 (target_clones: the loader
// picks the clone for the CPU). After them: the two kernel tables (the AVX-512 one takes six
// kernels from fuser_kernels_avx512.cpp), their selection, and the helpers of both passes.
// docs/fusion-algorithms.md explains the choices.
#include "fuser_impl.hpp"

#include <algorithm>
#include <cmath>
#include <string>

// Not under ThreadSanitizer: the loader runs a clone's resolver before libtsan is initialised, and
// the instrumented resolver crashes the process at start-up (SIGSEGV in ld.so).
#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__)
#define RC_FUSION_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define RC_FUSION_CLONES
#endif

namespace rc::fusion::detail {
// The kernels have internal linkage (other files reach them through the tables): made visible
// to other translation units, GCC 12 no longer vectorised the thermal and colour scoring loops.
namespace {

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
      // slope term is 0 (the reference fusion of tests/unit/fusion/baseline instead gives such
      // points no temperature). No test on cg == cg here: it kept GCC from vectorising the loop.
      const float tang = std::min(4.0f, sg / std::max(cg, 1e-6f));
      const float g = acos01(cg);
      const int test = q.in & int(pid[p] >= 0);
      const int32_t cell = q.in ? int32_t((q.v + 0.5f) * A.grid.inv) * A.grid.gw + int32_t((q.u + 0.5f) * A.grid.inv)
                                : A.grid.dummy;
      const float Z = q.Z;
      const int vis = test & int(Z <= zb[cell] + A.abs_tol + Z * (A.rel_tol + A.cell_rad * tang));
      const int32_t s0 = sta[p];
      int32_t s = s0 | (test ? A.in_view : 0) | (vis ? A.visible : 0);
      int valid;
      if (Thermal) {
        const int glancing = int(cg < A.cos_max_g), far = int(d > A.max_d);
        s |= ((vis & glancing) * int32_t(kThGlancing)) | ((vis & far) * int32_t(kThFar));
        const float mg = minga[p];
        minga[p] = (vis & int(!(mg <= g))) ? g : mg;
        valid = vis & (1 - glancing) & (1 - far);
      } else {
        valid = vis & int(!(cg < A.cos_max_g)) & int(!(d > A.max_d));  // no normal passes the glancing rule
      }
      const float dt = std::fabs(A.stamp_f - tfa[p]);
      const float og = bg[p], od = bd[p];
      const float u = q.u, v = q.v;
      int better = valid & (int(g < og - A.tie) | (int(g <= og + A.tie) & int(dt < od)));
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
      bg[p] = better ? g : og;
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

// The indices i < m with a best view (image[i] >= 0), in order; returns their number.
RC_FUSION_CLONES size_t withView(const int32_t* __restrict image, size_t m, uint32_t* __restrict list) {
  size_t cnt = 0;
  for (size_t i = 0; i < m; ++i) {
    list[cnt] = uint32_t(i);
    cnt += image[i] >= 0 ? 1 : 0;
  }
  return cnt;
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

RC_FUSION_CLONES void cullSpheres(const PreparedCamera& pc_in, const Frustum& f_in, Spheres s, size_t n,
                                  uint8_t* __restrict out) {
  const PreparedCamera pc = pc_in;  // local copies: no aliasing with the stores
  const Frustum f = f_in;
  cullSpheresT(pc, f.P, f.L, s.x, s.y, s.z, s.r, n, out);
}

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

// Bounding spheres of the blocks of kBlock consecutive points of (x, y, z)[0, n), the last block
// partial if n is not a multiple of kBlock.
void blockSpheres(const float* __restrict x, const float* __restrict y, const float* __restrict z, size_t n,
                  float* __restrict sx, float* __restrict sy, float* __restrict sz, float* __restrict sr) {
  const size_t blocks = (n + kBlock - 1) / kBlock;
  for (size_t k = 0; k < blocks; ++k) {
    const size_t a = k * kBlock, e = std::min(n, a + kBlock);
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t p = a; p < e; ++p) {
      lo[0] = std::min(lo[0], x[p]);
      hi[0] = std::max(hi[0], x[p]);
      lo[1] = std::min(lo[1], y[p]);
      hi[1] = std::max(hi[1], y[p]);
      lo[2] = std::min(lo[2], z[p]);
      hi[2] = std::max(hi[2], z[p]);
    }
    sx[k] = 0.5f * (lo[0] + hi[0]);
    sy[k] = 0.5f * (lo[1] + hi[1]);
    sz[k] = 0.5f * (lo[2] + hi[2]);
    const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    sr[k] = 0.5f * std::sqrt(dx * dx + dy * dy + dz * dz) * 1.0001f + 1e-4f;
  }
}

constexpr KernelTable kGeneric{FuserKernels::Generic, jointSeries, beamPoints, copyRun,   gridLine,
                               blockSpheres,          cullSpheres, cullChunk,  splatRuns, edgeMap,
                               scoreThermal,          scoreRgb,    explainFlags, withView};
#if defined(__x86_64__)
// The generic set with the six hand-written kernels of fuser_kernels_avx512.cpp.
constexpr KernelTable kAvx512{FuserKernels::Avx512, jointSeries,          beamPoints, avx512::copyRun,
                              avx512::gridLine,             avx512::blockSpheres, cullSpheres, avx512::cullChunk,
                              splatRuns,            avx512::edgeMap,      scoreThermal, scoreRgb,
                              explainFlags,         avx512::withView};
#endif

}  // namespace

const KernelTable& genericKernels() { return kGeneric; }

const KernelTable& selectKernels(FuserKernels k) {
  switch (k) {
    case FuserKernels::Generic:
      return kGeneric;
    case FuserKernels::Avx512:
      if (!avx512KernelsAvailable())
        throw InvalidInput("Fuser: FuserKernels::Avx512 needs an x86-64 build and a CPU with AVX-512F and DQ");
      break;
    case FuserKernels::Auto:
      if (!avx512KernelsAvailable()) return kGeneric;
      break;
    default:
      throw InvalidInput("Fuser: unknown FuserKernels value " + std::to_string(int(k)));
  }
#if defined(__x86_64__)
  return kAvx512;
#else
  return kGeneric;  // not reached: avx512KernelsAvailable() is false
#endif
}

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

void enclose(const SphereArrays& in, size_t per, SphereArrays& out) {
  const std::vector<float>&x = in.x, &y = in.y, &z = in.z, &r = in.r;
  const size_t n = x.size(), m = (n + per - 1) / per;
  out.x.resize(m);
  out.y.resize(m);
  out.z.resize(m);
  out.r.resize(m);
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
    out.x[c] = 0.5f * (lo[0] + hi[0]);
    out.y[c] = 0.5f * (lo[1] + hi[1]);
    out.z[c] = 0.5f * (lo[2] + hi[2]);
    const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
    out.r[c] = 0.5f * std::sqrt(dx * dx + dy * dy + dz * dz) * 1.0001f + 1e-4f;
  }
}

Frustum frustumOf(const PreparedCamera& pc) {
  Frustum f{{{1, 0, -pc.xmin}, {-1, 0, pc.xmax}, {0, 1, -pc.ymin}, {0, -1, pc.ymax}}, {}};
  for (int q = 0; q < 4; ++q) f.L[q] = std::sqrt(f.P[q][0] * f.P[q][0] + f.P[q][1] * f.P[q][1] + f.P[q][2] * f.P[q][2]);
  return f;
}

}  // namespace rc::fusion::detail

namespace rc::fusion {

bool avx512KernelsAvailable() {
#if defined(__x86_64__)
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return yes;
#else
  return false;
#endif
}

}  // namespace rc::fusion
