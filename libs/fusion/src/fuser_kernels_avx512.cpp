// The hand-written AVX-512 kernels of the fuser (and of the range smoothing before it,
// pipeline.cpp), for the seven loops GCC vectorises poorly. This translation unit is compiled with
// -mavx512f -mavx512dq (libs/fusion/CMakeLists.txt), so nothing in it may run before the CPU check
// (selectKernels, avx512KernelsAvailable): no static initialisers, and no inline or
// template code shared with other translation units (a copy compiled here could be the one the
// linker keeps: fuser_kernels.hpp includes no such code, and std::min, std::max, std::sqrt and
// std::fabs on floats are always inlined at -O3; FuserKernels.Avx512UnitHoldsOnlyItsKernels checks
// the object). Each kernel gives the bits of its generic version (fuser_kernels.cpp); the rest of
// a call that does not fill a whole vector goes to the generic kernel.
#include "fuser_kernels.hpp"

#if defined(__x86_64__)
#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace rc::fusion::detail::avx512 {

// (GCC 12 warns of the undefined vector inside _mm512_min_ps / _mm512_max_ps and the other
// intrinsics that start from an undefined vector: a false positive.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

namespace {

// Points x, y, z of 16 lanes as 48 interleaved floats: two two-source permutations per output
// vector.
inline void interleave16(__m512 x, __m512 y, __m512 z, float* out) {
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

// Row k of R p + t.
inline __m512 cullRow(const PreparedCamera& pc, int k, __m512 vx, __m512 vy, __m512 vz) {
  return _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k]), vx),
                                                   _mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k + 1]), vy)),
                                     _mm512_mul_ps(_mm512_set1_ps(pc.R[3 * k + 2]), vz)),
                       _mm512_set1_ps(pc.t[k]));
}

// The culling bits of 16 spheres (cullSpheres of the generic set).
inline __mmask16 cull16(const PreparedCamera& pc, const __m512 (&P)[4][3], const __m512 (&nL)[4], const float* x,
                        const float* y, const float* z, const float* r) {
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

}  // namespace

// copyRun (GCC left the interleaved x, y, z stores scalar): 16 points per step.
void copyRun(int b, int e, size_t p, const RunOut& o, const float* __restrict lrx, const float* __restrict lry,
             const float* __restrict lrz, const float* __restrict wx, const float* __restrict wy,
             const float* __restrict wz, const float* __restrict in, const int64_t* __restrict bo, int64_t t0,
             int64_t start, int32_t base) {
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
  if (m16 < m)
    genericKernels().copyRun(b + m16, e, p + size_t(m16), o, lrx, lry, lrz, wx, wy, wz, in, bo, t0, start, base);
}

// blockSpheres: the whole blocks with one vector each (min and max reductions; they are exact, so
// their order does not matter), the last partial block by the generic kernel.
void blockSpheres(const float* __restrict x, const float* __restrict y, const float* __restrict z, size_t n,
                  float* __restrict sx, float* __restrict sy, float* __restrict sz, float* __restrict sr) {
  static_assert(kBlock == 16, "one vector per block");
  const size_t blocks = n / kBlock;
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
  const size_t done = blocks * kBlock;
  if (done < n)
    genericKernels().blockSpheres(x + done, y + done, z + done, n - done, sx + blocks, sy + blocks, sz + blocks,
                                  sr + blocks);
}

// cullChunk (GCC vectorises the generic one with 128-bit operations and byte extraction): 16
// spheres per vector, the comparison mask is the block bits.
static_assert(kGroup == 16 && kChunkBlocks / kGroup == 16, "cullChunk: 16 groups of 16 blocks");
void cullChunk(const PreparedCamera& pc, const Frustum& f, Spheres groups, Spheres blocks, uint64_t* __restrict words) {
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

// edgeMap for images whose rows start on a word (W % 32 == 0, W >= 32; others go to the generic
// kernel): 16 pixels per vector, the comparison mask is the bits. _mm512_min_ps(b, a) is
// std::min(a, b), NaN included (and the same for max), so the bits are those of the generic loop.
void edgeMap(const float* __restrict T, int W, int H, float step_c, uint32_t* __restrict out, uint32_t* row) {
  if (W % 32 != 0 || W < 32) {
    genericKernels().edgeMap(T, W, H, step_c, out, row);
    return;
  }
  const __m512 step = _mm512_set1_ps(step_c);
  for (int v = 0; v < H; ++v) {
    const float* r0 = T + size_t(v) * W;
    const float* r1 = T + size_t(std::min(H - 1, v + 1)) * W;
    uint32_t* o = out + size_t(v) * W / 32;
    auto edge16 = [&](int u) {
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

// gridLine (GCC vectorises the generic one over 32 beams at a time, for the byte of `mixed`, with
// 256-bit vectors and most of its values spilled to the stack). Its bits: in the generic kernel
// (fuser_kernels.cpp, the avx512f clone) the vectorised beams, every whole 16 of a call, are
// computed with a separate multiply and add for each a * b + c of the source (GCC forms no FMA
// there), and the rest of a call, fewer than 16 beams, by its scalar loop, which contracts them
// to FMAs. So here: the whole 16s with the _round_ forms of multiply, add and subtract (which GCC
// never contracts), in the source's order of operations, and the rest by the generic kernel.
void gridLine(const GridLineArgs& G, int lo, int hi, const float* __restrict X, const float* __restrict Y,
              const float* __restrict Z, const float* __restrict R, const float* __restrict PX,
              const float* __restrict PY, const float* __restrict PZ, const float* __restrict PR,
              const float* __restrict NX, const float* __restrict NY, const float* __restrict NZ,
              const float* __restrict NR, uint8_t* __restrict mixed, float* __restrict onx, float* __restrict ony,
              float* __restrict onz) {
  constexpr int kR = _MM_FROUND_CUR_DIRECTION;
  auto mul = [](__m512 a, __m512 b) { return _mm512_mul_round_ps(a, b, kR); };
  auto add = [](__m512 a, __m512 b) { return _mm512_add_round_ps(a, b, kR); };
  auto sub = [](__m512 a, __m512 b) { return _mm512_sub_round_ps(a, b, kR); };
  const int n16 = (hi - lo) / 16 * 16;
  const __m512 ja = _mm512_set1_ps(G.ja), jr = _mm512_set1_ps(G.jr), dmax2 = _mm512_set1_ps(G.dmax2);
  const __m512 nan = _mm512_set1_ps(std::numeric_limits<float>::quiet_NaN());
  const __m512 zero = _mm512_setzero_ps();
  const int el = G.el, er = G.er;
  const __mmask16 all = 0xffff;
  const __mmask16 mel = el ? all : 0, mer = er ? all : 0, mep = G.ep ? all : 0, men = G.en ? all : 0;
  const __mmask16 nj = G.none_jump ? all : 0;
  auto absv = [](__m512 a) { return _mm512_castsi512_ps(_mm512_and_si512(_mm512_castps_si512(a), _mm512_set1_epi32(0x7fffffff))); };
  // |r - q| > ja + jr * std::min(r, q) (std::min(r, q) = _mm512_min_ps(q, r), NaN included).
  auto jump = [&](__m512 r, __m512 q) {
    return _mm512_cmp_ps_mask(absv(sub(r, q)), add(ja, mul(jr, _mm512_min_ps(q, r))), _CMP_GT_OQ);
  };
  for (int i = 0; i < n16; i += 16) {
    const int b = lo + i;
    const __m512 r = _mm512_loadu_ps(R + b), x = _mm512_loadu_ps(X + b), y = _mm512_loadu_ps(Y + b),
                 z = _mm512_loadu_ps(Z + b);
    const __mmask16 self = _mm512_cmp_ps_mask(r, r, _CMP_ORD_Q);
    const __m512 rl = _mm512_loadu_ps(R + b - el), rr = _mm512_loadu_ps(R + b + er), rp = _mm512_loadu_ps(PR + b),
                 rn = _mm512_loadu_ps(NR + b);
    const __mmask16 hl = mel & _mm512_cmp_ps_mask(rl, rl, _CMP_ORD_Q), hr = mer & _mm512_cmp_ps_mask(rr, rr, _CMP_ORD_Q);
    const __mmask16 hp = mep & _mm512_cmp_ps_mask(rp, rp, _CMP_ORD_Q), hn = men & _mm512_cmp_ps_mask(rn, rn, _CMP_ORD_Q);
    const __mmask16 jl = jump(r, rl), jrr = jump(r, rr), jp = jump(r, rp), jn = jump(r, rn);
    const __mmask16 ml = (hl & jl) | (mel & ~hl & nj), mr = (hr & jrr) | (mer & ~hr & nj);
    const __mmask16 mp = (hp & jp) | (mep & ~hp & nj), mn = (hn & jn) | (men & ~hn & nj);
    const __mmask16 mx = G.any_jump ? (ml | mr | mp | mn) : ((ml & mr) | (mp & mn));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(mixed + b),
                     _mm512_cvtepi32_epi8(_mm512_maskz_mov_epi32(self & mx, _mm512_set1_epi32(1))));
    const __m512 xl = _mm512_loadu_ps(X + b - el), yl = _mm512_loadu_ps(Y + b - el), zl = _mm512_loadu_ps(Z + b - el);
    const __m512 xr = _mm512_loadu_ps(X + b + er), yr = _mm512_loadu_ps(Y + b + er), zr = _mm512_loadu_ps(Z + b + er);
    const __m512 xp = _mm512_loadu_ps(PX + b), yp = _mm512_loadu_ps(PY + b), zp = _mm512_loadu_ps(PZ + b);
    const __m512 xn = _mm512_loadu_ps(NX + b), yn = _mm512_loadu_ps(NY + b), zn = _mm512_loadu_ps(NZ + b);
    // (a - x)^2 + (b - y)^2 + (c - z)^2 <= dmax2, left to right.
    auto near = [&](__m512 a, __m512 bb, __m512 c) {
      const __m512 dx = sub(a, x), dy = sub(bb, y), dz = sub(c, z);
      return _mm512_cmp_ps_mask(add(add(mul(dx, dx), mul(dy, dy)), mul(dz, dz)), dmax2, _CMP_LE_OQ);
    };
    const __mmask16 ul = hl & ~jl & near(xl, yl, zl), ur = hr & ~jrr & near(xr, yr, zr);
    const __mmask16 up = hp & ~jp & near(xp, yp, zp), un = hn & ~jn & near(xn, yn, zn);
    const __m512 ax = _mm512_mask_mov_ps(x, ur, xr), ay = _mm512_mask_mov_ps(y, ur, yr), az = _mm512_mask_mov_ps(z, ur, zr);
    const __m512 bx = _mm512_mask_mov_ps(x, ul, xl), by = _mm512_mask_mov_ps(y, ul, yl), bz = _mm512_mask_mov_ps(z, ul, zl);
    const __m512 cx_ = _mm512_mask_mov_ps(x, un, xn), cy_ = _mm512_mask_mov_ps(y, un, yn), cz_ = _mm512_mask_mov_ps(z, un, zn);
    const __m512 dx_ = _mm512_mask_mov_ps(x, up, xp), dy_ = _mm512_mask_mov_ps(y, up, yp), dz_ = _mm512_mask_mov_ps(z, up, zp);
    const __m512 ux = sub(ax, bx), uy = sub(ay, by), uz = sub(az, bz);
    const __m512 vx = sub(cx_, dx_), vy = sub(cy_, dy_), vz = sub(cz_, dz_);
    const __m512 cx = sub(mul(uy, vz), mul(uz, vy)), cy = sub(mul(uz, vx), mul(ux, vz)), cz = sub(mul(ux, vy), mul(uy, vx));
    const __m512 len = _mm512_sqrt_ps(add(add(mul(cx, cx), mul(cy, cy)), mul(cz, cz)));
    const __mmask16 ok = self & (ul | ur) & (up | un) & _mm512_cmp_ps_mask(len, zero, _CMP_GT_OQ);
    _mm512_storeu_ps(onx + b, _mm512_mask_div_ps(nan, ok, cx, len));
    _mm512_storeu_ps(ony + b, _mm512_mask_div_ps(nan, ok, cy, len));
    _mm512_storeu_ps(onz + b, _mm512_mask_div_ps(nan, ok, cz, len));
  }
  if (lo + n16 < hi)
    genericKernels().gridLine(G, lo + n16, hi, X, Y, Z, R, PX, PY, PZ, PR, NX, NY, NZ, NR, mixed, onx, ony, onz);
}

// withView (a scalar loop in GCC's hands; most points of a chunk have no view): 16 indices per
// step, the points with a view compressed into the list.
size_t withView(const int32_t* __restrict image, size_t m, uint32_t* __restrict list) {
  size_t cnt = 0, i = 0;
  __m512i idx = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step = _mm512_set1_epi32(16), zero = _mm512_setzero_si512();
  for (; i + 16 <= m; i += 16) {
    const __mmask16 k = _mm512_cmp_epi32_mask(_mm512_loadu_si512(image + i), zero, _MM_CMPINT_NLT);
    _mm512_mask_compressstoreu_epi32(list + cnt, k, idx);
    cnt += size_t(__builtin_popcount(uint32_t(k)));
    idx = _mm512_add_epi32(idx, step);
  }
  for (; i < m; ++i) {
    list[cnt] = uint32_t(i);
    cnt += image[i] >= 0 ? 1 : 0;
  }
  return cnt;
}

// One line of smoothRanges (pipeline.cpp), its symmetric pairs' sums kept in registers over 16
// beams at a time (the generic loop adds one pair over the whole line at a time, through memory).
// Each beam adds its pairs in the same order, so the bits are the generic loop's. For a beam with
// a return (only those are written), |x - c| <= jump already rules out NaN and infinite x.
void smoothLine(const float* __restrict c, int B, const float* const* pa, const float* const* pb, const int* db,
                int np, const float* __restrict jump, float* __restrict out) {
  const __m512 zero = _mm512_setzero_ps(), inf = _mm512_set1_ps(INFINITY);
  const __m512 absmask = _mm512_castsi512_ps(_mm512_set1_epi32(0x7fffffff));
  const __m512d two = _mm512_set1_pd(2.0);
  int maxad = 0;
  for (int k = 0; k < np; ++k) maxad = std::max(maxad, db[k] < 0 ? -db[k] : db[k]);
  // 16 beams from b: the sums and counts in two halves of 8 doubles.
  struct Acc {
    __m512 c, j;
    __m512d s0, s1, n0, n1;
  };
  auto start = [&](int b, __mmask16 lanes) {
    Acc a;
    a.c = _mm512_maskz_loadu_ps(lanes, c + b);
    a.j = _mm512_maskz_loadu_ps(lanes, jump + b);
    a.s0 = _mm512_cvtps_pd(_mm512_castps512_ps256(a.c));
    a.s1 = _mm512_cvtps_pd(_mm512_extractf32x8_ps(a.c, 1));
    a.n0 = a.n1 = _mm512_set1_pd(1.0);
    return a;
  };
  auto pair = [&](Acc& a, __mmask16 in, const float* xa, const float* ya) {
    const __m512 x = _mm512_maskz_loadu_ps(in, xa), y = _mm512_maskz_loadu_ps(in, ya);
    const __mmask16 ok = in & _mm512_cmp_ps_mask(x, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(y, zero, _CMP_GT_OQ) &
                         _mm512_cmp_ps_mask(_mm512_and_ps(_mm512_sub_ps(x, a.c), absmask), a.j, _CMP_LE_OQ) &
                         _mm512_cmp_ps_mask(_mm512_and_ps(_mm512_sub_ps(y, a.c), absmask), a.j, _CMP_LE_OQ);
    const __m512d a0 = _mm512_add_pd(_mm512_cvtps_pd(_mm512_castps512_ps256(x)), _mm512_cvtps_pd(_mm512_castps512_ps256(y)));
    const __m512d a1 = _mm512_add_pd(_mm512_cvtps_pd(_mm512_extractf32x8_ps(x, 1)),
                                     _mm512_cvtps_pd(_mm512_extractf32x8_ps(y, 1)));
    const __mmask8 k0 = __mmask8(ok & 0xff), k1 = __mmask8(ok >> 8);
    a.s0 = _mm512_mask_add_pd(a.s0, k0, a.s0, a0);
    a.s1 = _mm512_mask_add_pd(a.s1, k1, a.s1, a1);
    a.n0 = _mm512_mask_add_pd(a.n0, k0, a.n0, two);
    a.n1 = _mm512_mask_add_pd(a.n1, k1, a.n1, two);
  };
  auto finish = [&](const Acc& a, int b, __mmask16 lanes) {
    const __m512 res = _mm512_insertf32x8(_mm512_castps256_ps512(_mm512_cvtpd_ps(_mm512_div_pd(a.s0, a.n0))),
                                          _mm512_cvtpd_ps(_mm512_div_pd(a.s1, a.n1)), 1);
    const __mmask16 valid = lanes & _mm512_cmp_ps_mask(a.c, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(a.c, inf, _CMP_LT_OQ);
    _mm512_mask_storeu_ps(out + b, valid, res);
  };
  // Beams 16 at a time, masked, where some pair reaches outside the line (its ends); between
  // them 32 at a time (two independent chains of adds) with every pair inside. Each beam's result
  // does not depend on the grouping.
  auto masked = [&](int b0) {
    const __mmask16 lanes = B - b0 >= 16 ? __mmask16(0xffff) : __mmask16((1u << (B - b0)) - 1);
    Acc a = start(b0, lanes);
    for (int k = 0; k < np; ++k) {
      const int d = db[k], ad = d < 0 ? -d : d;
      // Beams b0 + i with ad <= b0 + i < B - ad.
      const int lo = std::max(0, ad - b0), hi = std::min(16, B - ad - b0);
      if (hi <= lo) continue;
      const __mmask16 in = __mmask16(((hi >= 16 ? 0xffffu : (1u << hi) - 1)) & ~((1u << lo) - 1));
      pair(a, in, pa[k] + b0 + d, pb[k] + b0 - d);
    }
    finish(a, b0, lanes);
  };
  int b = 0;
  for (; b < B && b < maxad; b += 16) masked(b);
  for (; b + 32 <= B - maxad; b += 32) {
    Acc a = start(b, 0xffff), a2 = start(b + 16, 0xffff);
    for (int k = 0; k < np; ++k) {
      const int d = db[k];
      pair(a, 0xffff, pa[k] + b + d, pb[k] + b - d);
      pair(a2, 0xffff, pa[k] + b + 16 + d, pb[k] + b + 16 - d);
    }
    finish(a, b, 0xffff);
    finish(a2, b + 16, 0xffff);
  }
  for (; b < B; b += 16) masked(b);
}

#pragma GCC diagnostic pop

}  // namespace rc::fusion::detail::avx512
#endif
