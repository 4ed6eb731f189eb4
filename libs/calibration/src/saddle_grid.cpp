#include "saddle_grid.hpp"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

namespace rc::calibration::detail {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Robust noise sigma of a float image: median absolute horizontal difference / (0.6745 sqrt 2).
double noiseSigma(const cv::Mat& f) {
  std::vector<float> d;
  d.reserve(size_t(f.total()));
  for (int y = 0; y < f.rows; y += 2) {
    const float* r = f.ptr<float>(y);
    for (int x = 1; x < f.cols; ++x) d.push_back(std::abs(r[x] - r[x - 1]));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2] / (0.6745 * std::sqrt(2.0));
}

}  // namespace

double smoothedNoise(const cv::Mat& f) {
  // Differences 3 px apart: beyond the smoothing's correlation, and they include the sensor's own
  // spatially correlated noise, which neighbouring differences would miss.
  std::vector<float> d;
  d.reserve(size_t(f.total() / 2));
  for (int y = 0; y < f.rows; y += 2) {
    const float* r = f.ptr<float>(y);
    for (int x = 3; x < f.cols; ++x) d.push_back(std::abs(r[x] - r[x - 3]));
  }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2] / (0.6745 * std::sqrt(2.0));
}

float sample(const cv::Mat& m, float x, float y) {
  if (!(x >= 0 && y >= 0 && x <= m.cols - 1 && y <= m.rows - 1)) return kNaN;
  const int x0 = std::min(int(x), m.cols - 2), y0 = std::min(int(y), m.rows - 2);
  const float ax = x - float(x0), ay = y - float(y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

cv::Mat toUnitFloat(const cv::Mat& image) {
  cv::Mat g;
  if (image.channels() == 3)
    cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, g, cv::COLOR_BGRA2GRAY);
  else
    g = image;
  cv::Mat f;
  g.convertTo(f, CV_32F);
  std::vector<float> v;
  v.reserve(size_t(f.total()));
  for (int y = 0; y < f.rows; ++y) {
    const float* r = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x)
      if (std::isfinite(r[x])) v.push_back(r[x]);
  }
  if (v.empty()) return cv::Mat();
  const size_t lo_i = v.size() / 200, hi_i = std::min(v.size() - 1, v.size() - 1 - v.size() / 200);
  std::nth_element(v.begin(), v.begin() + long(lo_i), v.end());
  const float lo = v[lo_i];
  std::nth_element(v.begin(), v.begin() + long(hi_i), v.end());
  const float hi = v[hi_i];
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  const float med = v[v.size() / 2];
  const float scale = hi > lo ? 1.f / (hi - lo) : 1.f;
  for (int y = 0; y < f.rows; ++y) {
    float* r = f.ptr<float>(y);
    for (int x = 0; x < f.cols; ++x) {
      const float a = std::isfinite(r[x]) ? r[x] : med;  // invalid pixels: flat
      r[x] = std::clamp((a - lo) * scale, -0.5f, 1.5f);
    }
  }
  return f;
}

cv::Mat localContrast(const cv::Mat& unit, double radius_px) {
  cv::Mat mean, d, var;
  cv::GaussianBlur(unit, mean, cv::Size(), radius_px, radius_px, cv::BORDER_REFLECT);
  d = unit - mean;
  cv::GaussianBlur(d.mul(d), var, cv::Size(), radius_px, radius_px, cv::BORDER_REFLECT);
  // Regions flatter than three times the noise are not amplified (they would be noise only).
  const double n = noiseSigma(unit);
  const double floor2 = std::max(9 * n * n, 1e-6);
  cv::Mat den;
  cv::sqrt(var + floor2, den);
  return d / den;
}

Derivatives derivatives(const cv::Mat& image, double sigma) {
  cv::Mat g;
  cv::GaussianBlur(image, g, cv::Size(), sigma, sigma, cv::BORDER_REFLECT);
  Derivatives d;
  // Central differences (Sobel 3x3 with its smoothing divided out: 1/8 and 1/4).
  cv::Sobel(g, d.dx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REFLECT);
  cv::Sobel(g, d.dy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REFLECT);
  cv::Sobel(g, d.dxx, CV_32F, 2, 0, 3, 1.0 / 4, 0, cv::BORDER_REFLECT);
  cv::Sobel(g, d.dyy, CV_32F, 0, 2, 3, 1.0 / 4, 0, cv::BORDER_REFLECT);
  cv::Sobel(g, d.dxy, CV_32F, 1, 1, 3, 1.0 / 4, 0, cv::BORDER_REFLECT);
  return d;
}

bool refineSaddle(const cv::Mat& dx, const cv::Mat& dy, const cv::Mat& dxx, const cv::Mat& dxy, const cv::Mat& dyy,
                  cv::Point2f& p, double max_shift) {
  cv::Point2f q = p;
  for (int it = 0; it < 20; ++it) {
    const float gx = sample(dx, q.x, q.y), gy = sample(dy, q.x, q.y);
    const float hxx = sample(dxx, q.x, q.y), hxy = sample(dxy, q.x, q.y), hyy = sample(dyy, q.x, q.y);
    if (!std::isfinite(gx + gy + hxx + hxy + hyy)) return false;
    const float det = hxx * hyy - hxy * hxy;
    if (!(det < 0)) return false;
    cv::Point2f step(-(hyy * gx - hxy * gy) / det, -(-hxy * gx + hxx * gy) / det);
    const float n = std::hypot(step.x, step.y);
    if (n > 1.f) step *= 1.f / n;  // at most one pixel per step
    q += step;
    if (std::hypot(q.x - p.x, q.y - p.y) > max_shift) return false;
    if (n < 1e-3f) break;
  }
  p = q;
  return true;
}

bool refineXCorner(const cv::Mat& unit, cv::Point2f& p, cv::Point2f u, cv::Point2f v, double radius,
                   double max_shift, XCornerFit* fit) {
  const double nu = std::hypot(u.x, u.y), nv = std::hypot(v.x, v.y);
  if (!(radius >= 1.5) || !(nu > 0) || !(nv > 0)) return false;
  struct Px {
    double x, y, i;
  };
  // The window's pixels (centres within radius of the window's centre, inside the image).
  auto window = [&](const cv::Point2d& c0, std::vector<Px>& px) {
    px.clear();
    const int x0 = int(std::floor(c0.x - radius)), x1 = int(std::ceil(c0.x + radius));
    const int y0 = int(std::floor(c0.y - radius)), y1 = int(std::ceil(c0.y + radius));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        if (x < 0 || y < 0 || x >= unit.cols || y >= unit.rows) continue;
        if (std::hypot(x - c0.x, y - c0.y) > radius) continue;
        const float val = unit.at<float>(y, x);
        if (std::isfinite(val)) px.push_back({double(x), double(y), double(val)});
      }
  };
  constexpr double kSqrt2 = 1.4142135623730951, kGauss = 0.7978845608028654;  // sqrt(2 / pi)
  constexpr int N = 11;
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  // q = cx, cy, t1, t2 (edge directions, rad), log s, then the linear ones: m, a (the X), b1, b2
  // (a step across each edge: the four squares need not share two grey levels), gx, gy (a
  // gradient across the window: the board's temperature is not uniform).
  auto evaluate = [&](const VecN& q, const std::vector<Px>& px, MatN* JtJ, VecN* Jtr) {
    const double s = std::exp(q[4]);
    const double c1 = std::cos(q[2]), s1 = std::sin(q[2]), c2 = std::cos(q[3]), s2 = std::sin(q[3]);
    double ssr = 0;
    if (JtJ) JtJ->setZero(), Jtr->setZero();
    for (const Px& e : px) {
      const double dx = e.x - q[0], dy = e.y - q[1];
      const double z1 = (-s1 * dx + c1 * dy) / s, z2 = (-s2 * dx + c2 * dy) / s;
      const double E1 = std::erf(z1 / kSqrt2), E2 = std::erf(z2 / kSqrt2);
      const double r = q[5] + q[6] * E1 * E2 + q[7] * E1 + q[8] * E2 + q[9] * dx + q[10] * dy - e.i;
      ssr += r * r;
      if (!JtJ) continue;
      const double G1 = kGauss * std::exp(-0.5 * z1 * z1), G2 = kGauss * std::exp(-0.5 * z2 * z2);
      const double A1 = (q[6] * E2 + q[7]) * G1, A2 = (q[6] * E1 + q[8]) * G2;  // d r / d z1, d z2
      VecN J;
      J[0] = (A1 * s1 + A2 * s2) / s - q[9];
      J[1] = (-A1 * c1 - A2 * c2) / s - q[10];
      J[2] = A1 * (-c1 * dx - s1 * dy) / s;
      J[3] = A2 * (-c2 * dx - s2 * dy) / s;
      J[4] = -(A1 * z1 + A2 * z2);
      J[5] = 1;
      J[6] = E1 * E2;
      J[7] = E1;
      J[8] = E2;
      J[9] = dx;
      J[10] = dy;
      *JtJ += J * J.transpose();
      *Jtr += J * r;
    }
    return ssr;
  };
  VecN q = VecN::Zero();
  q[0] = p.x, q[1] = p.y, q[2] = std::atan2(u.y, u.x), q[3] = std::atan2(v.y, v.x);
  std::vector<Px> px;
  MatN JtJ;
  VecN Jtr;
  double ssr = 0;
  for (int pass = 0; pass < 2; ++pass) {
    window({q[0], q[1]}, px);
    if (px.size() < 25) return false;
    if (pass == 0) {  // the linear parameters by least squares for the starting edges
      const double c1 = std::cos(q[2]), s1 = std::sin(q[2]), c2 = std::cos(q[3]), s2 = std::sin(q[3]);
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
      for (const Px& e : px) {
        const double dx = e.x - q[0], dy = e.y - q[1];
        const double E1 = std::erf((-s1 * dx + c1 * dy) / kSqrt2), E2 = std::erf((-s2 * dx + c2 * dy) / kSqrt2);
        Eigen::Matrix<double, 6, 1> f;
        f << 1, E1 * E2, E1, E2, dx, dy;
        A += f * f.transpose(), b += f * e.i;
      }
      const Eigen::Matrix<double, 6, 1> lin = A.ldlt().solve(b);
      if (!lin.allFinite()) return false;
      q.tail<6>() = lin;
    }
    double lambda = 1e-3;
    ssr = evaluate(q, px, &JtJ, &Jtr);
    for (int it = 0; it < 50; ++it) {
      MatN A = JtJ;
      A.diagonal() *= 1 + lambda;
      A.diagonal().array() += 1e-12;
      const VecN step = -A.ldlt().solve(Jtr);
      if (!step.allFinite()) return false;
      const VecN q1 = q + step;
      MatN JtJ1;
      VecN Jtr1;
      const double ssr1 = evaluate(q1, px, &JtJ1, &Jtr1);
      if (ssr1 < ssr) {
        q = q1, ssr = ssr1, JtJ = JtJ1, Jtr = Jtr1;
        lambda = std::max(lambda / 3, 1e-9);
        if (std::hypot(step[0], step[1]) < 1e-5 && std::abs(step[4]) < 1e-5) break;
      } else {
        lambda *= 4;
        if (lambda > 1e8) break;
      }
    }
    if (std::hypot(q[0] - p.x, q[1] - p.y) > max_shift) return false;
  }
  const double s = std::exp(q[4]);
  double between = std::fmod(std::abs(q[2] - q[3]), M_PI);
  between = std::min(between, M_PI - between);
  if (!(s > 0.2 && s < radius) || !(between > 20 * M_PI / 180) || !(std::abs(q[6]) > std::abs(q[7]) + std::abs(q[8])))
    return false;  // not an X: the steps along the edges outweigh the alternation
  const size_t dof = px.size() > N ? px.size() - N : 1;
  const double var = ssr / double(dof);
  const MatN cov = JtJ.ldlt().solve(MatN::Identity()) * var;
  if (fit) {
    fit->blur_px = s;
    fit->contrast = std::abs(q[6]);
    fit->residual = std::sqrt(ssr / double(px.size()));
    fit->sigma_px = std::sqrt(std::max(0.0, 0.5 * (cov(0, 0) + cov(1, 1))));
    fit->pixels = int(px.size());
  }
  p = cv::Point2f(float(q[0]), float(q[1]));
  return true;
}

std::vector<Saddle> findSaddles(const cv::Mat& norm, const GridOptions& opt) {
  const double sigmas[] = {1.0, 1.4, 2.0, 2.8, 4.0};
  cv::Mat best(norm.size(), CV_32F, cv::Scalar(0)), best_s(norm.size(), CV_32F, cv::Scalar(1));
  std::vector<Derivatives> ders;
  for (double s : sigmas) {
    if (s > opt.max_spacing_px / 3) break;
    Derivatives d = derivatives(norm, s);
    const float s4 = float(s * s * s * s);
    for (int y = 0; y < norm.rows; ++y) {
      const float* a = d.dxx.ptr<float>(y);
      const float* b = d.dyy.ptr<float>(y);
      const float* c = d.dxy.ptr<float>(y);
      float* o = best.ptr<float>(y);
      float* os = best_s.ptr<float>(y);
      for (int x = 0; x < norm.cols; ++x) {
        const float r = s4 * (c[x] * c[x] - a[x] * b[x]);
        if (r > o[x]) o[x] = r, os[x] = float(s);
      }
    }
    ders.push_back(std::move(d));
  }
  cv::Mat dil;
  cv::dilate(best, dil, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  cv::Mat light;
  cv::GaussianBlur(norm, light, cv::Size(), 0.8, 0.8, cv::BORDER_REFLECT);
  std::vector<Saddle> out;
  const float thr = 0.02f;
  constexpr int N = 48;
  for (int y = 2; y < norm.rows - 2; ++y) {
    const float* r = best.ptr<float>(y);
    const float* m = dil.ptr<float>(y);
    for (int x = 2; x < norm.cols - 2; ++x) {
      if (!(r[x] > thr && r[x] >= m[x])) continue;
      const float sigma = best_s.at<float>(y, x);
      int si = 0;
      while (si + 1 < int(ders.size()) && sigmas[si] < sigma) ++si;
      cv::Point2f p{float(x), float(y)};
      const Derivatives& d = ders[size_t(si)];
      if (!refineSaddle(d.dx, d.dy, d.dxx, d.dxy, d.dyy, p, 1.5)) continue;
      // The circle test.
      const float rad = std::max(2.5f, 1.8f * sigma);
      float prof[N];
      bool inside = true;
      double mean = 0;
      for (int k = 0; k < N && inside; ++k) {
        const double t = 2 * M_PI * k / N;
        prof[k] = sample(light, p.x + rad * float(std::cos(t)), p.y + rad * float(std::sin(t)));
        inside = std::isfinite(prof[k]);
        mean += prof[k];
      }
      if (!inside) continue;
      mean /= N;
      double e = 0, sym = 0, c2r = 0, c2i = 0;
      for (int k = 0; k < N; ++k) prof[k] -= float(mean), e += prof[k] * prof[k];
      for (int k = 0; k < N; ++k) {
        sym += prof[k] * prof[(k + N / 2) % N];
        const double t = 2 * 2 * M_PI * k / N;
        c2r += prof[k] * std::cos(t), c2i += prof[k] * std::sin(t);
      }
      if (e < 1e-9) continue;
      const double h2 = (c2r * c2r + c2i * c2i) * 2 / N / e;  // share of the second harmonic
      if (sym / e < 0.3 || h2 < 0.3) continue;
      // Sign changes, with a little hysteresis, give the edge directions.
      const float hyst = 0.15f * float(std::sqrt(e / N));
      std::vector<double> zc;
      int start = 0;
      while (start < N && std::abs(prof[start]) < hyst) ++start;
      if (start == N) continue;
      int sign = prof[start] > 0 ? 1 : -1, last = start;
      for (int k = 1; k <= N; ++k) {
        const int i = (start + k) % N;
        if (std::abs(prof[i]) < hyst) continue;
        const int s = prof[i] > 0 ? 1 : -1;
        if (s != sign) {
          // Crossing between last and i (circularly): linear interpolation of the zero.
          int j0 = last, j1 = (last + 1) % N;
          double zpos = last;
          for (int step = 0; step < N; ++step) {
            const float a = prof[j0], b = prof[j1];
            if ((a > 0) != (b > 0) || b == 0) {
              zpos = j0 + (a / (a - b));
              break;
            }
            j0 = j1, j1 = (j1 + 1) % N;
          }
          zc.push_back(std::fmod(zpos, double(N)) * 2 * M_PI / N);
          sign = s;
        }
        last = i;
      }
      if (zc.size() != 4) continue;
      std::sort(zc.begin(), zc.end());
      Saddle sd;
      sd.p = p;
      sd.score = r[x];
      sd.sigma = sigma;
      for (int l = 0; l < 2; ++l) {
        double a = 0.5 * (zc[size_t(l)] + zc[size_t(l + 2)] - M_PI);
        a = std::fmod(a + 2 * M_PI, M_PI);
        sd.dir[l] = float(a);
      }
      out.push_back(sd);
    }
  }
  std::sort(out.begin(), out.end(), [](const Saddle& a, const Saddle& b) { return a.score > b.score; });
  if (out.size() > 3000) out.resize(3000);
  return out;
}

cv::Point2d applyMap(const cv::Matx33d& H, const cv::Point2d& g) {
  const double w = H(2, 0) * g.x + H(2, 1) * g.y + H(2, 2);
  return {(H(0, 0) * g.x + H(0, 1) * g.y + H(0, 2)) / w, (H(1, 0) * g.x + H(1, 1) * g.y + H(1, 2)) / w};
}

cv::Matx33d fitGridMap(const std::vector<cv::Point2d>& g, const std::vector<cv::Point2d>& px) {
  const size_t n = g.size();
  if (n < 3 || px.size() != n) return cv::Matx33d::zeros();
  // Normalise both sides (Hartley).
  auto norm = [](const std::vector<cv::Point2d>& p, cv::Matx33d& T) {
    cv::Point2d c(0, 0);
    for (const auto& q : p) c += q;
    c *= 1.0 / double(p.size());
    double d = 0;
    for (const auto& q : p) d += std::hypot(q.x - c.x, q.y - c.y);
    d /= double(p.size());
    const double s = d > 1e-12 ? std::sqrt(2.0) / d : 1.0;
    T = cv::Matx33d(s, 0, -s * c.x, 0, s, -s * c.y, 0, 0, 1);
    std::vector<cv::Point2d> o;
    for (const auto& q : p) o.emplace_back(s * (q.x - c.x), s * (q.y - c.y));
    return o;
  };
  cv::Matx33d Tg, Tp;
  const auto a = norm(g, Tg), b = norm(px, Tp);
  // Do the grid points span two dimensions?
  std::set<double> xs, ys;
  for (const auto& q : g) xs.insert(q.x), ys.insert(q.y);
  if (xs.size() < 2 || ys.size() < 2) return cv::Matx33d::zeros();
  cv::Matx33d Hn;
  if (n < 6) {
    // Affine by least squares.
    cv::Mat A(int(n), 3, CV_64F), bx(int(n), 1, CV_64F), by(int(n), 1, CV_64F);
    for (size_t i = 0; i < n; ++i) {
      A.at<double>(int(i), 0) = a[i].x, A.at<double>(int(i), 1) = a[i].y, A.at<double>(int(i), 2) = 1;
      bx.at<double>(int(i)) = b[i].x, by.at<double>(int(i)) = b[i].y;
    }
    cv::Mat sx, sy;
    if (!cv::solve(A, bx, sx, cv::DECOMP_SVD) || !cv::solve(A, by, sy, cv::DECOMP_SVD)) return cv::Matx33d::zeros();
    Hn = cv::Matx33d(sx.at<double>(0), sx.at<double>(1), sx.at<double>(2), sy.at<double>(0), sy.at<double>(1),
                     sy.at<double>(2), 0, 0, 1);
  } else {
    cv::Mat A(int(2 * n), 9, CV_64F, cv::Scalar(0));
    for (size_t i = 0; i < n; ++i) {
      double* r0 = A.ptr<double>(int(2 * i));
      double* r1 = A.ptr<double>(int(2 * i + 1));
      const double X = a[i].x, Y = a[i].y, u = b[i].x, v = b[i].y;
      r0[0] = X, r0[1] = Y, r0[2] = 1, r0[6] = -u * X, r0[7] = -u * Y, r0[8] = -u;
      r1[3] = X, r1[4] = Y, r1[5] = 1, r1[6] = -v * X, r1[7] = -v * Y, r1[8] = -v;
    }
    cv::Mat w, u, vt;
    cv::SVD::compute(A, w, u, vt, cv::SVD::FULL_UV);
    const double* h = vt.ptr<double>(8);
    Hn = cv::Matx33d(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
  }
  const cv::Matx33d H = Tp.inv() * Hn * Tg;
  if (std::abs(H(2, 2)) < 1e-15) return cv::Matx33d::zeros();
  return H * (1.0 / H(2, 2));
}

namespace {

struct Index {
  // Buckets of candidate indices, cell px.
  double cell;
  int cols, rows;
  std::vector<std::vector<int>> b;
  Index(const std::vector<Saddle>& s, cv::Size size, double c) : cell(c) {
    cols = int(size.width / c) + 1, rows = int(size.height / c) + 1;
    b.resize(size_t(cols * rows));
    for (size_t i = 0; i < s.size(); ++i) b[size_t(at(s[i].p))].push_back(int(i));
  }
  int at(cv::Point2f p) const {
    const int x = std::clamp(int(p.x / cell), 0, cols - 1), y = std::clamp(int(p.y / cell), 0, rows - 1);
    return y * cols + x;
  }
  template <class F>
  void near(cv::Point2f p, double r, F&& f) const {
    const int x0 = std::max(0, int((p.x - r) / cell)), x1 = std::min(cols - 1, int((p.x + r) / cell));
    const int y0 = std::max(0, int((p.y - r) / cell)), y1 = std::min(rows - 1, int((p.y + r) / cell));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        for (int i : b[size_t(y * cols + x)]) f(i);
  }
};

// Dark/bright arrangement at p for grid steps u, v, sampled in the four squares around it: > 0
// when both squares towards +-(u + v) are brighter than both towards +-(u - v) (by the returned
// margin), < 0 for the opposite, 0 when neither holds (an edge, a T-junction at the board's rim).
float arrangement(const cv::Mat& img, cv::Point2f p, cv::Point2f u, cv::Point2f v) {
  const cv::Point2f a = 0.3f * (u + v), b = 0.3f * (u - v);
  const float a1 = sample(img, p.x + a.x, p.y + a.y), a2 = sample(img, p.x - a.x, p.y - a.y);
  const float b1 = sample(img, p.x + b.x, p.y + b.y), b2 = sample(img, p.x - b.x, p.y - b.y);
  if (!std::isfinite(a1 + a2 + b1 + b2)) return 0;
  const float plus = std::min(a1, a2) - std::max(b1, b2), minus = std::min(b1, b2) - std::max(a1, a2);
  return plus > 0 ? plus : (minus > 0 ? -minus : 0.f);
}

using Key = std::pair<int, int>;

constexpr double kFillSigmas[] = {1.0, 1.4, 2.0, 2.8, 4.0};
constexpr size_t kFillN = sizeof kFillSigmas / sizeof kFillSigmas[0];

double angleDiff(double a, double b) {  // between two undirected lines, rad
  double d = std::fmod(std::abs(a - b), M_PI);
  return std::min(d, M_PI - d);
}

// Whether the saddle's two edge directions match the grid steps u and v (either way round).
bool edgesAlong(const Saddle& s, cv::Point2f u, cv::Point2f v, double tol_deg) {
  const double au = std::atan2(u.y, u.x), av = std::atan2(v.y, v.x), tol = tol_deg * M_PI / 180;
  return (angleDiff(s.dir[0], au) < tol && angleDiff(s.dir[1], av) < tol) ||
         (angleDiff(s.dir[1], au) < tol && angleDiff(s.dir[0], av) < tol);
}

struct Node {
  cv::Point2f p;
  int cand = -1;  // index into the candidates, -1: found from the prediction alone
};

struct Grower {
  const cv::Mat& img;
  const std::vector<Saddle>& s;
  const Index& index;
  const GridOptions& opt;
  std::vector<char>& used;
  const std::vector<Derivatives>& ders;  // of img, at kFillSigmas
  float z;  // noise of img (1 sigma); contrast thresholds are multiples of it
  std::map<Key, Node> grid;
  int pol0 = 1;
  cv::Point2f ustep, vstep;  // the seed's grid steps (px), for the handedness

  bool fitAround(Key k, int max_d, cv::Matx33d& H, Key exclude = {INT32_MIN, INT32_MIN}) const {
    for (int d = 2; d <= max_d; ++d) {
      std::vector<cv::Point2d> g, px;
      for (int dj = -d; dj <= d; ++dj)
        for (int di = -d; di <= d; ++di) {
          const Key q{k.first + di, k.second + dj};
          if (q == exclude) continue;
          auto it = grid.find(q);
          if (it == grid.end()) continue;
          g.emplace_back(q.first, q.second);
          px.emplace_back(it->second.p);
        }
      if (g.size() < 4 && d < max_d) continue;
      H = fitGridMap(g, px);
      if (H(2, 2) != 0) return true;
    }
    return false;
  }

  // Square S(i, j), between corners (i, j) and (i + 1, j + 1), is bright.
  bool bright(int i, int j) const { return (((i + j) % 2 + 2) % 2 == 0) == (pol0 > 0); }

  // The grid line between adjacent positions a and b (at pa, pb) separates the squares on its two
  // sides: sampled at three points along it, a quarter of the step to each side, the difference
  // must have the sign the chessboard's parity gives, everywhere.
  bool edgeBetween(Key a, cv::Point2f pa, Key b, cv::Point2f pb) const {
    if (b < a) std::swap(a, b), std::swap(pa, pb);
    const cv::Point2f d = pb - pa;
    const cv::Point2f n = 0.25f * cv::Point2f(-d.y, d.x);  // a quarter step, rotated +90 deg in the image
    // Beside a u-line (b = a + (1, 0)) lie S(i, j) towards +v and S(i, j-1); beside a v-line
    // (b = a + (0, 1)) S(i, j) towards +u and S(i-1, j). Whether +v (+u) is the +n side depends
    // on the grid's handedness in the image (the seed's steps).
    const bool along_u = b.first != a.first;
    const cv::Point2f other = along_u ? vstep : ustep;
    const bool sij_on_plus = (n.x * other.x + n.y * other.y) > 0;
    const float want = (bright(a.first, a.second) == sij_on_plus) ? 1.f : -1.f;
    for (float t : {0.3f, 0.5f, 0.7f}) {
      const cv::Point2f m = pa + t * d;
      const float diff = sample(img, m.x + n.x, m.y + n.y) - sample(img, m.x - n.x, m.y - n.y);
      if (!(diff * want > 2 * z)) return false;
    }
    return true;
  }

  // The four arms of corner k at p (grid steps u, v there): each, from 0.15 to 0.45 of the step,
  // separates the two squares beside it with the contrast sign the parity gives. Arms leaving the
  // image are not judged; at least three must be.
  bool armsOk(Key k, cv::Point2f p, cv::Point2f u, cv::Point2f v) const {
    const int i = k.first, j = k.second;
    struct Arm {
      cv::Point2f e, side;  // direction, towards the first square
      bool first_bright;
    };
    const Arm arms[4] = {{u, v, bright(i, j)}, {-u, v, bright(i - 1, j)}, {v, u, bright(i, j)}, {-v, u, bright(i, j - 1)}};
    int judged = 0;
    for (const Arm& a : arms) {
      float sum = 0;
      int n = 0;
      for (float t : {0.15f, 0.3f, 0.45f}) {
        const cv::Point2f m = p + t * a.e, o = 0.25f * a.side;
        const float d = sample(img, m.x + o.x, m.y + o.y) - sample(img, m.x - o.x, m.y - o.y);
        if (std::isfinite(d)) sum += d, ++n;
      }
      if (n < 3) continue;
      ++judged;
      if (!((a.first_bright ? 1.f : -1.f) * sum / float(n) > 2.5f * z)) return false;
    }
    return judged >= 3;
  }

  // Whether a corner at p fits position k (grid steps u, v there): its dark/bright arrangement
  // alternates as the parity says, every grid line to a known neighbour is an edge between squares
  // of the right colours, and so is the first part of all four arms (which a false corner on the
  // board's rim fails).
  bool fits(Key k, cv::Point2f p, cv::Point2f u, cv::Point2f v) const {
    const int expect = ((k.first + k.second) % 2 == 0) ? pol0 : -pol0;
    if (!(arrangement(img, p, u, v) * float(expect) > 2 * z)) return false;
    for (const Key& n : {Key{k.first + 1, k.second}, Key{k.first - 1, k.second}, Key{k.first, k.second + 1},
                         Key{k.first, k.second - 1}}) {
      auto it = grid.find(n);
      if (it != grid.end() && !edgeBetween(k, p, n, it->second.p)) return false;
    }
    return armsOk(k, p, u, v);
  }

  // Accepts a corner for position k: the nearest free candidate within radius_frac of the local
  // spacing whose edges run along the grid's lines, or else the saddle point found by refining
  // the prediction itself (a corner the candidate search missed: low contrast, the image border).
  bool tryAt(Key k, double radius_frac) {
    cv::Matx33d H;
    if (!fitAround(k, 4, H)) return false;
    const cv::Point2d c = applyMap(H, {double(k.first), double(k.second)});
    const cv::Point2d cu = applyMap(H, {double(k.first + 1), double(k.second)});
    const cv::Point2d cv_ = applyMap(H, {double(k.first), double(k.second + 1)});
    const cv::Point2f u(float(cu.x - c.x), float(cu.y - c.y)), v(float(cv_.x - c.x), float(cv_.y - c.y));
    const double sp = std::min(std::hypot(u.x, u.y), std::hypot(v.x, v.y));
    if (!(sp >= opt.min_spacing_px * 0.7 && sp <= opt.max_spacing_px * 1.5)) return false;
    const double r = radius_frac * sp;
    int best = -1;
    double bd = r;
    const cv::Point2f cf(float(c.x), float(c.y));
    index.near(cf, r, [&](int i) {
      if (used[size_t(i)]) return;
      const double d = std::hypot(s[size_t(i)].p.x - cf.x, s[size_t(i)].p.y - cf.y);
      if (d < bd) bd = d, best = i;
    });
    if (best >= 0 && edgesAlong(s[size_t(best)], u, v, 20) && fits(k, s[size_t(best)].p, u, v)) {
      grid[k] = Node{s[size_t(best)].p, best};
      used[size_t(best)] = 1;
      return true;
    }
    // From the prediction: Newton on the gradient at a scale from the spacing.
    if (!(cf.x >= 1 && cf.y >= 1 && cf.x <= img.cols - 2 && cf.y <= img.rows - 2)) return false;
    size_t si = 0;
    const double want = std::clamp(0.2 * sp, kFillSigmas[0], kFillSigmas[kFillN - 1]);
    for (size_t q = 1; q < kFillN; ++q)
      if (std::abs(kFillSigmas[q] - want) < std::abs(kFillSigmas[si] - want)) si = q;
    const Derivatives& d = ders[si];
    cv::Point2f p = cf;
    if (!refineSaddle(d.dx, d.dy, d.dxx, d.dxy, d.dyy, p, r)) return false;
    // Not on top of a corner that a candidate already gave.
    for (const auto& [key, node] : grid)
      if (std::hypot(node.p.x - p.x, node.p.y - p.y) < 0.5 * sp) return false;
    if (!fits(k, p, u, v)) return false;
    grid[k] = Node{p, -1};
    return true;
  }

  void grow() {
    std::map<Key, int> fails;
    for (int round = 0; round < 400; ++round) {
      int imin = INT32_MAX, imax = INT32_MIN, jmin = INT32_MAX, jmax = INT32_MIN;
      for (const auto& g : grid) {
        imin = std::min(imin, g.first.first), imax = std::max(imax, g.first.first);
        jmin = std::min(jmin, g.first.second), jmax = std::max(jmax, g.first.second);
      }
      // Frontier: unknown positions near known ones, inside the largest allowed span.
      std::vector<std::pair<int, Key>> front;
      for (int j = jmin - 2; j <= jmax + 2; ++j)
        for (int i = imin - 2; i <= imax + 2; ++i) {
          const Key k{i, j};
          if (grid.count(k)) continue;
          if (std::max(imax, i) - std::min(imin, i) + 1 > opt.max_span ||
              std::max(jmax, j) - std::min(jmin, j) + 1 > opt.max_span)
            continue;
          int n1 = 0, n2 = 0;
          for (int dj = -2; dj <= 2; ++dj)
            for (int di = -2; di <= 2; ++di)
              if (grid.count({i + di, j + dj})) (std::abs(di) + std::abs(dj) == 1 ? n1 : n2)++;
          if (n1 == 0 && n2 < 3) continue;
          // Jumps over a gap fill holes; the grid grows outwards only from adjacent corners.
          if (n1 == 0 && (i < imin || i > imax || j < jmin || j > jmax)) continue;
          auto f = fails.find(k);
          const int priority = 10 * n1 + n2;
          if (f != fails.end() && f->second >= priority) continue;  // nothing new around it
          front.emplace_back(priority, k);
        }
      if (front.empty()) break;
      std::sort(front.begin(), front.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
      bool added = false;
      for (const auto& [priority, k] : front) {
        const bool adjacent = priority >= 10;
        if (tryAt(k, adjacent ? 0.3 : 0.2)) {
          added = true;
          break;  // refit with the new corner before the next one
        }
        fails[k] = priority;
      }
      if (!added) break;
    }
  }

  // Drops corners that their neighbours do not predict (within 0.2 spacing).
  int prune() {
    std::vector<Key> bad;
    for (const auto& g : grid) {
      cv::Matx33d H;
      if (!fitAround(g.first, 3, H, g.first)) {
        bad.push_back(g.first);
        continue;
      }
      const cv::Point2d c = applyMap(H, {double(g.first.first), double(g.first.second)});
      const cv::Point2d cu = applyMap(H, {double(g.first.first + 1), double(g.first.second)});
      const cv::Point2d cv_ = applyMap(H, {double(g.first.first), double(g.first.second + 1)});
      const double sp = std::min(std::hypot(cu.x - c.x, cu.y - c.y), std::hypot(cv_.x - c.x, cv_.y - c.y));
      const cv::Point2f p = g.second.p;
      if (std::hypot(p.x - c.x, p.y - c.y) > 0.2 * sp) bad.push_back(g.first);
    }
    for (const auto& k : bad) {
      if (grid[k].cand >= 0) used[size_t(grid[k].cand)] = 0;
      grid.erase(k);
    }
    return int(bad.size());
  }
};

}  // namespace

std::vector<Grid> growGrids(const cv::Mat& unit, const std::vector<Saddle>& s, const GridOptions& opt, int max_grids) {
  std::vector<Grid> out;
  if (s.size() < 4) return out;
  const Index index(s, unit.size(), 8.0);
  cv::Mat light;
  cv::GaussianBlur(unit, light, cv::Size(), 1.0, 1.0, cv::BORDER_REFLECT);
  const float z = float(std::max(smoothedNoise(light), 1e-4));
  std::vector<char> used(s.size(), 0);  // claimed by a finished grid
  std::vector<Derivatives> ders;
  for (double sg : kFillSigmas) ders.push_back(derivatives(light, sg));
  int tried = 0;
  for (size_t seed = 0; seed < s.size() && tried < opt.seeds; ++seed) {
    if (used[seed]) continue;
    ++tried;
    const Saddle& a = s[seed];
    // Nearest neighbour along each edge direction.
    int nb[2] = {-1, -1};
    for (int l = 0; l < 2; ++l) {
      const cv::Point2f d(std::cos(a.dir[l]), std::sin(a.dir[l]));
      double bd = opt.max_spacing_px;
      index.near(a.p, opt.max_spacing_px, [&](int i) {
        if (used[size_t(i)] || size_t(i) == seed) return;
        const cv::Point2f q = s[size_t(i)].p - a.p;
        const double n = std::hypot(q.x, q.y);
        if (n < opt.min_spacing_px || n >= bd) return;
        const double cosang = std::abs(q.x * d.x + q.y * d.y) / n;
        if (cosang < std::cos(15 * M_PI / 180)) return;
        bd = n, nb[l] = i;
      });
    }
    if (nb[0] < 0 || nb[1] < 0) continue;
    const cv::Point2f u = s[size_t(nb[0])].p - a.p, v = s[size_t(nb[1])].p - a.p;
    const double nu = std::hypot(u.x, u.y), nv = std::hypot(v.x, v.y);
    if (nu / nv > 3 || nv / nu > 3) continue;
    // The fourth corner of the first square.
    const cv::Point2f diag = a.p + u + v;
    int d4 = -1;
    double bd = 0.25 * std::min(nu, nv);
    index.near(diag, bd, [&](int i) {
      if (used[size_t(i)]) return;
      const double dd = std::hypot(s[size_t(i)].p.x - diag.x, s[size_t(i)].p.y - diag.y);
      if (dd < bd) bd = dd, d4 = i;
    });
    if (d4 < 0 || d4 == int(seed) || d4 == nb[0] || d4 == nb[1]) continue;
    const float a0 = arrangement(light, a.p, u, v);
    if (std::abs(a0) < 3 * z) continue;
    const int pol = a0 > 0 ? 1 : -1;
    if (!(arrangement(light, s[size_t(nb[0])].p, u, v) * float(-pol) > 2 * z &&
          arrangement(light, s[size_t(nb[1])].p, u, v) * float(-pol) > 2 * z &&
          arrangement(light, s[size_t(d4)].p, u, v) * float(pol) > 2 * z))
      continue;
    std::vector<char> local = used;
    Grower g{light, s, index, opt, local, ders, z, {}, pol, u, v};
    g.grid[{0, 0}] = Node{a.p, int(seed)}, g.grid[{1, 0}] = Node{s[size_t(nb[0])].p, nb[0]};
    g.grid[{0, 1}] = Node{s[size_t(nb[1])].p, nb[1]}, g.grid[{1, 1}] = Node{s[size_t(d4)].p, d4};
    for (int k : {int(seed), nb[0], nb[1], d4}) local[size_t(k)] = 1;
    g.grow();
    if (g.prune() > 0) g.grow();
    g.prune();
    if (g.grid.size() < 6) continue;
    Grid grid;
    grid.parity = pol;
    std::vector<double> sp;
    for (const auto& [k, node] : g.grid) {
      grid.corners[k] = node.p;
      auto r = g.grid.find({k.first + 1, k.second});
      if (r != g.grid.end()) sp.push_back(cv::norm(r->second.p - node.p));
      auto dn = g.grid.find({k.first, k.second + 1});
      if (dn != g.grid.end()) sp.push_back(cv::norm(dn->second.p - node.p));
    }
    if (sp.empty()) continue;
    std::nth_element(sp.begin(), sp.begin() + long(sp.size() / 2), sp.end());
    grid.spacing_px = sp[sp.size() / 2];
    for (const auto& [k, node] : g.grid)
      if (node.cand >= 0) used[size_t(node.cand)] = 1;
    out.push_back(std::move(grid));
  }
  std::sort(out.begin(), out.end(), [](const Grid& a, const Grid& b) { return a.corners.size() > b.corners.size(); });
  if (int(out.size()) > max_grids) out.resize(size_t(max_grids));
  return out;
}

}  // namespace rc::calibration::detail
