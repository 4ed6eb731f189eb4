#pragma once
// Sampling a thermal image at a sub-pixel position (pixel centres at integer coordinates), shared
// by the fuser's final sampling and the time blend, so that both read an image the same way.
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace rc::fusion::detail {

// The 2 x 2 pixels around (u, v), clamped at the image border, and the bilinear weights.
struct Corners {
  float t00, t10, t01, t11, fu, fv;
  float bilinear() const { return (1 - fu) * (1 - fv) * t00 + fu * (1 - fv) * t10 + (1 - fu) * fv * t01 + fu * fv * t11; }
};

inline Corners corners(const float* T, int W, int H, float u, float v) {
  const float uf = std::floor(u), vf = std::floor(v);
  const int u0 = std::max(0, int(uf)), v0 = std::max(0, int(vf));
  const int u1 = std::min(W - 1, int(uf) + 1), v1 = std::min(H - 1, int(vf) + 1);
  return {T[v0 * W + u0], T[v0 * W + u1], T[v1 * W + u0], T[v1 * W + u1], u - uf, v - vf};
}

// Widens [lo, hi] by the 3 x 3 pixels around the nearest one (clamped at the border); NaN pixels
// are ignored.
inline void widenBy3x3(const float* T, int W, int H, float u, float v, float& lo, float& hi) {
  const int uc = std::clamp(int(std::lround(u)), 0, W - 1), vc = std::clamp(int(std::lround(v)), 0, H - 1);
  for (int dv = -1; dv <= 1; ++dv) {
    const float* row = T + size_t(std::clamp(vc + dv, 0, H - 1)) * W;
    for (int du = -1; du <= 1; ++du) {
      const float x = row[std::clamp(uc + du, 0, W - 1)];
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  }
}

// ThermalEdgeMode::Mixed: a sample in the middle `band` of a span wider than `step` is a mixed pixel.
inline bool isMixedSample(float t, float lo, float hi, float step, float band) {
  const float span = hi - lo;
  return span > step && t > lo + band * span && t < hi - band * span;
}

}  // namespace rc::fusion::detail
