#pragma once
// The Turbo colour map (Google's polynomial fit) for the experiments' temperature pictures: s in
// [0, 1] (clamped) to a BGR pixel. Header only (OpenCV core).
#include <opencv2/core.hpp>

#include <algorithm>

namespace rc::experiments {

inline cv::Vec3b turbo(double s) {
  s = std::clamp(s, 0.0, 1.0);
  const double c[3][6] = {{0.13572138, 4.61539260, -42.66032258, 132.13108234, -152.94239396, 59.28637943},
                          {0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604},
                          {0.10667330, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973}};
  double v[3];
  for (int k = 0; k < 3; ++k) {
    v[k] = 0;
    for (int j = 5; j >= 0; --j) v[k] = v[k] * s + c[k][j];
  }
  auto b = [](double x) { return uchar(std::clamp(x, 0.0, 1.0) * 255); };
  return {b(v[2]), b(v[1]), b(v[0])};  // BGR
}

}  // namespace rc::experiments
