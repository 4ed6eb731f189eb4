#include <rc/mapping/render.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rc::mapping {

Eigen::Vector2i RgbImage::pixelOf(double x, double y) const {
  return {int(std::floor((x - origin_xy.x()) / metres_per_pixel)), int(std::floor((origin_xy.y() - y) / metres_per_pixel))};
}

void RgbImage::set(int u, int v, uint8_t r, uint8_t g, uint8_t b) {
  if (u < 0 || v < 0 || u >= width || v >= height) return;
  uint8_t* p = &rgb[3 * (size_t(v) * width + u)];
  p[0] = r;
  p[1] = g;
  p[2] = b;
}

void TopViewOptions::validate() const {
  if (!(metres_per_pixel > 0) || !std::isfinite(metres_per_pixel)) throw std::invalid_argument("top view: metres per pixel must be > 0");
  if (margin_px < 0 || max_side_px < 16) throw std::invalid_argument("top view: margin >= 0 and max side >= 16 px");
}

namespace {

void lerpStops(double s, const double (*stops)[3], int n, uint8_t* out) {
  s = std::clamp(std::isfinite(s) ? s : 0.0, 0.0, 1.0) * (n - 1);
  const int i = std::min(int(s), n - 2);
  const double f = s - i;
  for (int c = 0; c < 3; ++c) out[c] = uint8_t(std::lround(255.0 * ((1 - f) * stops[i][c] + f * stops[i + 1][c])));
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

}  // namespace

void heightColour(double s, uint8_t* rgb) {
  // Blue -> cyan -> green -> yellow -> red (low to high), as the paper's height maps.
  static const double stops[][3] = {{0.19, 0.07, 0.60}, {0.0, 0.45, 0.95}, {0.0, 0.80, 0.70},
                                    {0.35, 0.85, 0.20}, {0.98, 0.85, 0.10}, {0.90, 0.20, 0.10}};
  lerpStops(s, stops, 6, rgb);
}

void ironColour(double s, uint8_t* rgb) {
  static const double stops[][3] = {{0.0, 0.0, 0.05}, {0.30, 0.0, 0.55}, {0.75, 0.05, 0.45},
                                    {0.95, 0.40, 0.05}, {1.0, 0.80, 0.10}, {1.0, 1.0, 0.85}};
  lerpStops(s, stops, 6, rgb);
}

RgbImage renderTopView(const MapPoints& map, const TopViewOptions& o) {
  o.validate();
  if (map.size() == 0) throw std::invalid_argument("top view: the map is empty");
  std::vector<double> zs;
  zs.reserve(map.size());
  for (const auto& p : map.xyz) zs.push_back(p.z());
  double z_cut = o.z_cut_m;
  if (!std::isfinite(z_cut)) z_cut = percentile(zs, 0.02) + o.auto_cut_above_floor_m;
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  std::vector<double> shown_z, shown_t;
  for (size_t i = 0; i < map.size(); ++i) {
    const auto& p = map.xyz[i];
    if (p.z() > z_cut) continue;
    lo = lo.cwiseMin(Eigen::Vector2d(p.x(), p.y()));
    hi = hi.cwiseMax(Eigen::Vector2d(p.x(), p.y()));
    shown_z.push_back(p.z());
    if (i < map.temperature_c.size() && std::isfinite(map.temperature_c[i])) shown_t.push_back(map.temperature_c[i]);
  }
  if (shown_z.empty()) throw std::invalid_argument("top view: every point is above the cut height");
  RgbImage img;
  img.metres_per_pixel = o.metres_per_pixel;
  const double span = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  if (span / img.metres_per_pixel > o.max_side_px - 2 * o.margin_px) img.metres_per_pixel = span / (o.max_side_px - 2 * o.margin_px);
  img.origin_xy = Eigen::Vector2d(lo.x() - o.margin_px * img.metres_per_pixel, hi.y() + o.margin_px * img.metres_per_pixel);
  img.width = int(std::ceil((hi.x() - lo.x()) / img.metres_per_pixel)) + 2 * o.margin_px + 1;
  img.height = int(std::ceil((hi.y() - lo.y()) / img.metres_per_pixel)) + 2 * o.margin_px + 1;
  img.rgb.assign(size_t(img.width) * img.height * 3, o.background);
  const double z_lo = std::isfinite(o.z_lo) ? o.z_lo : percentile(shown_z, 0.02);
  const double z_hi = std::isfinite(o.z_hi) ? o.z_hi : percentile(shown_z, 0.98);
  const double t_lo = std::isfinite(o.t_lo) ? o.t_lo : percentile(shown_t, 0.02);
  const double t_hi = std::isfinite(o.t_hi) ? o.t_hi : percentile(shown_t, 0.98);
  // Highest point per pixel.
  std::vector<float> top(size_t(img.width) * img.height, -std::numeric_limits<float>::infinity());
  std::vector<int32_t> who(top.size(), -1);
  std::vector<float> top_valid(top.size(), -std::numeric_limits<float>::infinity());
  std::vector<int32_t> who_valid(top.size(), -1);
  for (size_t i = 0; i < map.size(); ++i) {
    const auto& p = map.xyz[i];
    if (p.z() > z_cut) continue;
    const Eigen::Vector2i px = img.pixelOf(p.x(), p.y());
    if (px.x() < 0 || px.y() < 0 || px.x() >= img.width || px.y() >= img.height) continue;
    const size_t k = size_t(px.y()) * img.width + px.x();
    if (p.z() > top[k]) {
      top[k] = p.z();
      who[k] = int32_t(i);
    }
    if (o.colour == TopViewColour::Temperature && i < map.temperature_c.size() && std::isfinite(map.temperature_c[i]) &&
        p.z() > top_valid[k]) {
      top_valid[k] = p.z();
      who_valid[k] = int32_t(i);
    }
  }
  // By temperature, a pixel shows the highest point that has a valid temperature (surfaces seen
  // only at glancing angles from above would otherwise hide the measured ones below them).
  for (size_t k = 0; k < who.size(); ++k)
    if (who_valid[k] >= 0) {
      who[k] = who_valid[k];
      top[k] = top_valid[k];
    }
  for (size_t k = 0; k < who.size(); ++k) {
    if (who[k] < 0) continue;
    uint8_t* c = &img.rgb[3 * k];
    if (o.colour == TopViewColour::Height) {
      heightColour(z_hi > z_lo ? (top[k] - z_lo) / (z_hi - z_lo) : 0.5, c);
    } else {
      const float t = size_t(who[k]) < map.temperature_c.size() ? map.temperature_c[who[k]] : NAN;
      if (std::isfinite(t)) {
        ironColour(t_hi > t_lo ? (t - t_lo) / (t_hi - t_lo) : 0.5, c);
      } else {
        // No valid temperature: grey shaded by height, so the geometry stays readable.
        const double s = z_hi > z_lo ? std::clamp((top[k] - z_lo) / (z_hi - z_lo), 0.0, 1.0) : 0.5;
        c[0] = c[1] = c[2] = uint8_t(150 + 70 * s);
      }
    }
  }
  return img;
}

void drawTrajectory(RgbImage& img, const std::vector<Eigen::Isometry3d>& poses, uint8_t r, uint8_t g, uint8_t b, int dot) {
  Eigen::Vector2i prev(0, 0);
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector2i p = img.pixelOf(poses[i].translation().x(), poses[i].translation().y());
    if (i > 0) {
      const int n = std::max(std::abs(p.x() - prev.x()), std::abs(p.y() - prev.y()));
      for (int s = 0; s <= n; ++s) {
        const double f = n ? double(s) / n : 0.0;
        img.set(int(std::lround(prev.x() + f * (p.x() - prev.x()))), int(std::lround(prev.y() + f * (p.y() - prev.y()))), r, g, b);
      }
    }
    for (int dv = -dot; dv <= dot; ++dv)
      for (int du = -dot; du <= dot; ++du)
        if (du * du + dv * dv <= dot * dot) img.set(p.x() + du, p.y() + dv, r, g, b);
    prev = p;
  }
}

}  // namespace rc::mapping
