// The hand-written AVX-512 kernels of the fuser, for the four loops GCC vectorises poorly. This
// translation unit is compiled with -mavx512f -mavx512dq (libs/fusion/CMakeLists.txt), so nothing
// in it may run before the CPU check of selectKernels: no static initialisers, and no inline or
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

#pragma GCC diagnostic pop

}  // namespace rc::fusion::detail::avx512
#endif
