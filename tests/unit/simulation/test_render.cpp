// Renderers: thermal and RGB images against closed forms, projected geometry and a ray-casting
// reference; radiometry in images (angles, sky, distance), footprint blur, noise, victims.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <rc/simulation/render.hpp>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::sim::CameraModel;
using rc::sim::Renderer;
using rc::sim::Scene;
using rc::sim::ThermalSensor;

const std::string kScenes = RC_SCENES_DIR;
constexpr double kPi = 3.14159265358979323846;

// Camera (x right, y down, z forward) at eye looking at target, image rows upright (world z up).
Isometry3d lookAt(const Vector3d& eye, const Vector3d& target) {
  const Vector3d z = (target - eye).normalized();
  const Vector3d x = z.cross(Vector3d::UnitZ()).normalized();
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

ThermalSensor exactSensor(int samples = 3) {
  ThermalSensor s;
  s.netd_c = 0;
  s.offset_sigma_c = 0;
  s.samples_per_axis = samples;
  return s;
}

std::shared_ptr<const Scene> parse(const std::string& text) {
  return std::make_shared<const Scene>(Scene::parse(text, "test.scene"));
}

struct Thermal {
  CameraModel m = CameraModel::thermal();
  std::vector<float> c;
  float at(int u, int v) const { return c[static_cast<std::size_t>(v) * m.width + u]; }
};

Thermal thermal(Renderer& r, const Isometry3d& T, const ThermalSensor& s = exactSensor(),
                std::int64_t stamp = 0, const CameraModel& m = CameraModel::thermal()) {
  Thermal f;
  f.m = m;
  f.c.resize(static_cast<std::size_t>(m.width) * m.height);
  r.renderThermal(T, m, s, stamp, f.c.data());
  return f;
}

// The reading of the ray through pixel px (camera model m at T), by exact ray casting and the
// reference appearance: what the renderer must give with one sample per pixel and no noise.
double referenceReading(const Scene& s, const Isometry3d& T, const CameraModel& m,
                        const Vector2d& px) {
  const rc::sim::Radiometry rad;
  const Vector3d d = T.linear() * m.ray(px);
  const auto hit = s.cast(T.translation(), d, 1e6);
  if (!hit) return rad.temperatureC(rc::sim::environmentRadiance(s.environment(), rad, d));
  const auto a = rc::sim::appearanceAt(s, *hit);
  const double cos_i = std::abs(hit->normal.dot(d));
  const Vector3d mirror = d - 2 * d.dot(hit->normal) * hit->normal;
  return rc::sim::apparentTemperatureC(rad, a.temperature_c, a.emissivity, cos_i,
                                       rc::sim::environmentRadiance(s.environment(), rad, mirror));
}

int srgb8(double linear) {
  const double c = std::clamp(linear, 0.0, 1.0);
  const double e = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1 / 2.4) - 0.055;
  return static_cast<int>(std::lround(255 * e));
}

// ---------------------------------------------------------------------------------------------
// Thermal: geometry and values

const char* kPatchScene =
    "environment ambient 20\n"
    "material wall temperature 20 emissivity 0.9\n"
    "material hot temperature 35 emissivity 0.98\n"
    "plane name wall point 3 0 0 normal -1 0 0 material wall\n"
    "box name patch centre 2.95 0 0 size 0.1 0.6 0.4 material hot\n";

TEST(RenderThermal, WarmPatchAtKnownDistanceAppearsAtTheProjectedPixels) {
  Renderer r(parse(kPatchScene));
  const Isometry3d T = lookAt(Vector3d::Zero(), Vector3d::UnitX());
  const Thermal f = thermal(r, T);
  const CameraModel& m = f.m;
  // The patch's front face x = 2.9, |y| <= 0.3, |z| <= 0.2 projects to this pixel rectangle.
  const double u0 = m.cx - m.fx * 0.3 / 2.9, u1 = m.cx + m.fx * 0.3 / 2.9;
  const double v0 = m.cy - m.fy * 0.2 / 2.9, v1 = m.cy + m.fy * 0.2 / 2.9;
  const rc::sim::Radiometry rad;
  int inside = 0, outside = 0, edge = 0;
  for (int v = 0; v < m.height; ++v)
    for (int u = 0; u < m.width; ++u) {
      const bool in = u - 0.5 >= u0 && u + 0.5 <= u1 && v - 0.5 >= v0 && v + 0.5 <= v1;
      const bool out = u + 0.5 <= u0 || u - 0.5 >= u1 || v + 0.5 <= v0 || v - 0.5 >= v1;
      if (in) {
        // Closed form at the pixel centre's incidence (the footprint mean differs by < 1e-4).
        const Vector3d ray = m.ray({double(u), double(v)});
        const double expected =
            rc::sim::apparentTemperatureC(rad, 35, 0.98, ray.z(), rad.radiance(20));
        ASSERT_NEAR(f.at(u, v), expected, 0.01) << u << " " << v;
        ++inside;
      } else if (out) {
        ASSERT_NEAR(f.at(u, v), 20.0, 1e-3) << u << " " << v;  // wall at ambient: exactly 20
        ++outside;
      } else {
        // A pixel across the outline reads between the two.
        EXPECT_GT(f.at(u, v), 20.0 - 1e-3);
        EXPECT_LT(f.at(u, v), 34.8);
        ++edge;
      }
    }
  EXPECT_GT(inside, 60 * 40);
  EXPECT_GT(outside, 60000);
  EXPECT_LT(edge, 2 * (75 + 52) + 8);  // one ring of pixels around the outline
}

TEST(RenderThermal, ReadingDoesNotDependOnDistance) {
  Renderer r(parse(kPatchScene));
  const Thermal near = thermal(r, lookAt(Vector3d::Zero(), Vector3d::UnitX()));
  const Thermal far = thermal(r, lookAt(Vector3d(-3, 0, 0), Vector3d::UnitX()));
  // The centre pixels see the patch from 2.9 m and 5.9 m along almost the same ray.
  EXPECT_NEAR(near.at(160, 120), far.at(160, 120), 2e-3);
  EXPECT_GT(far.at(160, 120), 34.0);
}

TEST(RenderThermal, NoiseIsNetdAndFramesAreReproducible) {
  Renderer r(
      parse("environment ambient 20\nmaterial w temperature 25 emissivity 1\n"
            "plane point 2 0 0 normal -1 0 0 material w\n"));
  const Isometry3d T = lookAt(Vector3d::Zero(), Vector3d::UnitX());
  ThermalSensor s;  // NETD 0.1, offset sigma 0.5, seed 1
  const Thermal a = thermal(r, T, s, 1000), b = thermal(r, T, s, 1000), c = thermal(r, T, s, 2000);
  EXPECT_EQ(a.c, b.c);  // same seed and stamp: the same frame
  EXPECT_NE(a.c, c.c);
  auto stats = [](const Thermal& f, double& mean, double& sd) {
    mean = 0;
    for (float v : f.c) mean += v;
    mean /= f.c.size();
    sd = 0;
    for (float v : f.c) sd += (v - mean) * (v - mean);
    sd = std::sqrt(sd / (f.c.size() - 1));
  };
  double ma, sa, mc, sc;
  stats(a, ma, sa);
  stats(c, mc, sc);
  // 76,800 pixels: the sample sd is within 1 % of sigma (3 standard errors), the mean within
  // 4 * 0.1 / sqrt(76800) = 0.0015 of truth + offset.
  EXPECT_NEAR(sa, 0.1, 0.003);
  EXPECT_NEAR(sc, 0.1, 0.003);
  EXPECT_NEAR(ma, 25.0 + s.offsetC(), 0.0015);
  EXPECT_NEAR(mc, ma, 0.002);  // the offset is the camera's, the same in every frame
  EXPECT_GT(std::abs(s.offsetC()), 1e-3);
  ThermalSensor other = s;
  other.seed = 7;
  double mo, so;
  stats(thermal(r, T, other, 1000), mo, so);
  EXPECT_NEAR(mo - ma, other.offsetC() - s.offsetC(), 0.002);
}

TEST(RenderThermal, NonUniformityIsVignettingFixedPatternAndDrift) {
  // A black wall at 25 degC fills the view (emissivity 1: the same reading at every angle).
  Renderer r(
      parse("environment ambient 20\nmaterial w temperature 25 emissivity 1\n"
            "plane point 2 0 0 normal -1 0 0 material w\n"));
  const Isometry3d T = lookAt(Vector3d::Zero(), Vector3d::UnitX());
  EXPECT_FALSE(exactSensor().nonUniform());
  EXPECT_EQ(exactSensor().driftC(123456789), 0.0);
  // Vignetting alone: the corners read vignetting_c lower (to within the half pixel between the
  // corner pixel's centre and the image corner), the principal point unchanged; radial.
  ThermalSensor v = exactSensor();
  v.vignetting_c = -1.5;
  const Thermal f = thermal(r, T, v);
  const CameraModel& m = f.m;
  const double rx = std::max(m.cx, m.width - m.cx), ry = std::max(m.cy, m.height - m.cy);
  auto expected = [&](int u, int w) {
    const double dx = u + 0.5 - m.cx, dy = w + 0.5 - m.cy;
    return 25.0 - 1.5 * (dx * dx + dy * dy) / (rx * rx + ry * ry);
  };
  EXPECT_NEAR(f.at(160, 120), 25.0, 1e-3);
  for (auto [u, w] : {std::pair{0, 0}, {319, 239}, {0, 120}, {200, 30}}) EXPECT_NEAR(f.at(u, w), expected(u, w), 1e-4);
  EXPECT_NEAR(f.at(0, 0), 25.0 - 1.5, 0.05);  // the corner pixel's centre is 0.7 px in from the corner
  // Fixed pattern alone: a per-pixel offset of sd fixed_pattern_sigma_c, the same in every frame.
  ThermalSensor p = exactSensor();
  p.fixed_pattern_sigma_c = 0.2;
  const Thermal a = thermal(r, T, p, 1000), b = thermal(r, T, p, 5000000);
  EXPECT_EQ(a.c, b.c);
  double mean = 0, sd = 0;
  for (float x : a.c) mean += x;
  mean /= a.c.size();
  for (float x : a.c) sd += (x - mean) * (x - mean);
  sd = std::sqrt(sd / (a.c.size() - 1));
  EXPECT_NEAR(sd, 0.2, 0.006);  // 76,800 draws: 3 standard errors of the sd
  EXPECT_NEAR(mean, 25.0, 0.003);
  // Drift: linear since the last flat-field correction, back to 0 at each one, a new rate after.
  ThermalSensor d = exactSensor();
  d.drift_sigma_c_per_min = 0.5;
  d.ffc_interval_s = 60;
  EXPECT_EQ(d.driftC(0), 0.0);
  const double r1 = d.driftC(10'000'000) / 10.0;  // degC/s in the first interval
  EXPECT_NEAR(d.driftC(30'000'000), 30.0 * r1, 1e-12);
  EXPECT_NEAR(d.driftC(60'000'000), 0.0, 1e-12);
  const double r2 = d.driftC(70'000'000) / 10.0;
  EXPECT_NE(r1, r2);
  const Thermal g = thermal(r, T, d, 30'000'000);
  EXPECT_NEAR(g.at(100, 100), 25.0 + 30.0 * r1, 1e-4);
  // Over many intervals the rates have sd drift_sigma_c_per_min / 60.
  double s2 = 0;
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const double rate = d.driftC(std::int64_t(k) * 60'000'000 + 1'000'000) / 1.0;
    s2 += rate * rate;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), 0.5 / 60.0, 0.5 / 60.0 * 0.05);  // 4000 draws: 5 % is ~4.5 SE
  // Validation names the field.
  ThermalSensor bad = exactSensor();
  bad.fixed_pattern_sigma_c = -1;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = exactSensor();
  bad.ffc_interval_s = 0;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(RenderThermal, CameraEmissivitySettingRecoversTheSurfaceTemperature) {
  Renderer r(
      parse("environment ambient 20\nmaterial w temperature 45 emissivity 0.8\n"
            "plane point 2 0 0 normal -1 0 0 material w\n"));
  ThermalSensor s = exactSensor();
  s.assumed_emissivity = 0.8;
  s.assumed_reflected_c = 20;
  const Thermal f = thermal(r, lookAt(Vector3d::Zero(), Vector3d::UnitX()), s);
  EXPECT_NEAR(f.at(160, 120), 45.0, 0.01);  // near normal incidence
  EXPECT_LT(thermal(r, lookAt(Vector3d::Zero(), Vector3d::UnitX())).at(160, 120), 43);
}

// ---------------------------------------------------------------------------------------------
// Thermal: glancing angle, emissivity and the sky

// A 2 m x 2 m plate centred 2 m ahead of the camera, turned by yaw (about z) or pitch (about y).
std::string plateScene(double eps, double t_c, const std::string& env, const std::string& turn) {
  return "environment " + env + "\nmaterial p temperature " + std::to_string(t_c) + " emissivity " +
         std::to_string(eps) + "\nbox name plate centre 2 0 0 size 0.01 2 2 " + turn +
         " material p\n";
}

double centreReading(const std::string& text, double& reference) {
  const auto scene = parse(text);
  Renderer r(scene);
  const Isometry3d T = lookAt(Vector3d::Zero(), Vector3d::UnitX());
  const Thermal f = thermal(r, T, exactSensor(1));
  reference = referenceReading(*scene, T, f.m, {160, 120});
  return f.at(160, 120);
}

TEST(RenderThermal, HighEmissivityReadsTheSameTo40DegreesAndDeviatesBeyond60) {
  auto reading = [](double eps, double angle_deg) {
    double ref;
    const double t = centreReading(
        plateScene(eps, 40, "ambient 20", "yaw " + std::to_string(angle_deg) + "deg"), ref);
    EXPECT_NEAR(t, ref, 0.02) << "renderer vs closed form, eps " << eps << " at " << angle_deg;
    return t;
  };
  const double hi0 = reading(0.95, 0), hi20 = reading(0.95, 20), hi40 = reading(0.95, 40);
  const double hi60 = reading(0.95, 60), hi65 = reading(0.95, 65), hi75 = reading(0.95, 75);
  EXPECT_NEAR(hi0, 39.08, 0.02);  // eps 0.95 at 40 degC before 20 degC surroundings
  EXPECT_NEAR(hi20, hi0, 0.05);   // half a NETD
  EXPECT_NEAR(hi40, hi0, 0.15);   // 1.5 NETD
  EXPECT_LT(hi60, hi0 - 0.8);     // ~1 degC low at 60 deg
  EXPECT_LT(hi65, hi0 - 1.4);
  EXPECT_LT(hi75, hi0 - 4.0);
  EXPECT_NEAR(reading(0.98, 40), reading(0.98, 0), 0.1);
  // Aluminium (eps 0.1) reads mostly the surroundings: 40 degC shows as ~22 whatever the angle.
  const double lo0 = reading(0.1, 0), lo40 = reading(0.1, 40);
  EXPECT_LT(lo0, 23.0);
  EXPECT_LT(lo40, 23.0);
}

TEST(RenderThermal, LowEmissivityReadingChangesWithTheViewUnderASkyButHighDoesNot) {
  // Outdoors (air 18, clear sky -25 at the zenith), plates at air temperature. Facing the camera
  // squarely they mirror the horizon (ambient); leaning back 40 deg they mirror the sky at 80 deg
  // elevation: the camera sees the same plate from a 40 deg glancing angle.
  auto reading = [](double eps, double lean_deg) {
    double ref;
    const double t = centreReading(
        plateScene(eps, 18, "ambient 18 sky -25", "rpy 0 " + std::to_string(lean_deg) + "deg 0"),
        ref);
    EXPECT_NEAR(t, ref, 0.05) << "renderer vs closed form, eps " << eps << " lean " << lean_deg;
    return t;
  };
  const double lo0 = reading(0.1, 0), lo40 = reading(0.1, 40);
  const double hi0 = reading(0.95, 0), hi40 = reading(0.95, 40);
  EXPECT_NEAR(lo0, 18, 0.05);
  EXPECT_NEAR(hi0, 18, 0.05);
  EXPECT_LT(lo40, lo0 - 25);  // aluminium shows the cold sky: reads far below its 18 degC
  EXPECT_LT(std::abs(hi40 - hi0), 0.1 * std::abs(lo40 - lo0));
  EXPECT_LT(std::abs(hi40 - hi0), 3.0);
}

// ---------------------------------------------------------------------------------------------
// Thermal: footprint integration

TEST(RenderThermal, FootprintIntegrationBlursAnEdgeOverOnePixel) {
  // A wall whose temperature steps from 40 degC (y > 0) to 20 degC (y < 0) at y = 0, eps 1;
  // the camera 2 m away is shifted so that the step falls 1/3 of the way into pixel column 160.
  const auto scene = parse(
      "environment ambient 20\n"
      "material w temperature 20 temperature_field checker temperature2 40 texture_size 4 "
      "emissivity 1\n"
      "plane point 2 0 0 normal -1 0 0 material w\n");
  Renderer r(scene);
  const CameraModel m = CameraModel::thermal();
  const double edge_u = 159.5 + 1.0 / 3;  // left 1/3 of pixel 160 is warm
  const double yc = 2 * (edge_u - m.cx) / m.fx;
  const Isometry3d T = lookAt({0, yc, 2}, {1, yc, 2});
  const rc::sim::Radiometry rad;
  const double mix = rad.temperatureC((rad.radiance(40) + 2 * rad.radiance(20)) / 3);
  const Thermal f3 = thermal(r, T, exactSensor(3));
  for (int v = 60; v < 180; v += 17) {
    EXPECT_NEAR(f3.at(158, v), 40, 1e-3);
    EXPECT_NEAR(f3.at(159, v), 40, 1e-3);
    EXPECT_NEAR(f3.at(160, v), mix, 0.01);  // 3 of its 9 samples are warm
    EXPECT_NEAR(f3.at(161, v), 20, 1e-3);
    int between = 0;
    for (int u = 0; u < m.width; ++u) between += f3.at(u, v) > 20.01 && f3.at(u, v) < 39.99;
    EXPECT_EQ(between, 1) << "row " << v;
  }
  // 4 x 4 samples: one column of four is warm.
  const Thermal f4 = thermal(r, T, exactSensor(4));
  EXPECT_NEAR(f4.at(160, 120), rad.temperatureC((rad.radiance(40) + 3 * rad.radiance(20)) / 4),
              0.01);
  // One sample per pixel: a hard edge (the centre of 160 is on the cold side).
  const Thermal f1 = thermal(r, T, exactSensor(1));
  EXPECT_NEAR(f1.at(159, 120), 40, 1e-3);
  EXPECT_NEAR(f1.at(160, 120), 20, 1e-3);
}

TEST(RenderReference, CurvedSurfacesWithAndWithoutPatternsEqualTheReference) {
  // The renderer computes a sphere's or cylinder's surface coordinates (atan2, asin) only where a
  // pattern reads them: a checker temperature or colour on them must still show, a uniform one
  // must not depend on them. Thermal with one sample per pixel and RGB against exact ray casting.
  const auto scene = parse(
      "environment ambient 20\n"
      "material wall temperature 20 emissivity 0.9\n"
      "material chk temperature 22 temperature_field checker temperature2 38 texture_size 0.05 "
      "emissivity 0.95 rgb 0.9 0.9 0.9 rgb2 0.1 0.1 0.1 texture checker\n"
      "material warm temperature 33 emissivity 0.97 rgb 0.7 0.4 0.3\n"
      "plane point 4 0 0 normal -1 0 0 material wall\n"
      "sphere centre 2.5 -0.45 0 radius 0.3 material chk\n"
      "cylinder base 2.5 0.45 -0.5 radius 0.25 height 1.0 material chk\n"
      "sphere centre 2.2 0 0.45 radius 0.15 material warm\n"
      "cylinder base 2.2 0 -0.7 radius 0.1 height 0.4 material warm\n");
  Renderer r(scene);
  const Isometry3d T = lookAt({0, 0.05, 0.1}, {3, 0, 0});
  const CameraModel tm = CameraModel::thermal();
  const Thermal f = thermal(r, T, exactSensor(1), 0, tm);
  const CameraModel cm = CameraModel::webcam();
  std::vector<std::uint8_t> bgr(cm.width * cm.height * 3);
  r.renderRgb(T, cm, bgr.data(), rc::sim::RgbOptions{1, 1.0});
  std::vector<rc::sim::Light> lights = scene->environment().lights;
  if (lights.empty()) lights.push_back(rc::sim::Light{});
  int bad_t = 0, bad_c = 0, curved_t = 0, curved_c = 0, warm_cells = 0, cold_cells = 0;
  for (int v = 0; v < tm.height; v += 3)
    for (int u = 0; u < tm.width; u += 3) {
      const Vector3d d = T.linear() * tm.ray({double(u), double(v)});
      const auto hit = scene->cast(T.translation(), d, 1e6);
      if (!hit || std::holds_alternative<rc::sim::Plane>(scene->primitives()[hit->primitive].shape)) continue;
      ++curved_t;
      const double ref = referenceReading(*scene, T, tm, {double(u), double(v)});
      bad_t += std::abs(f.at(u, v) - ref) > 0.02;
      if (hit->material == scene->findMaterial("chk")) (ref > 30 ? warm_cells : cold_cells)++;
    }
  for (int v = 0; v < cm.height; v += 4)
    for (int u = 0; u < cm.width; u += 4) {
      const Vector3d d = T.linear() * cm.ray({double(u), double(v)});
      const auto hit = scene->cast(T.translation(), d, 1e6);
      if (!hit || std::holds_alternative<rc::sim::Plane>(scene->primitives()[hit->primitive].shape)) continue;
      ++curved_c;
      double shade = scene->environment().ambient_light;
      for (const auto& l : lights) {
        const Vector3d dir = l.kind == rc::sim::Light::Kind::Point ? Vector3d((l.vector - hit->point).normalized())
                                                                   : l.vector.normalized();
        shade += l.intensity * std::max(0.0, hit->normal.dot(dir));
      }
      const Eigen::Vector3d expected = rc::sim::appearanceAt(*scene, *hit).albedo.cast<double>() * shade;
      const std::uint8_t* px = &bgr[3 * (v * cm.width + u)];
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && std::abs(px[c] - srgb8(expected[2 - c])) <= 1;
      bad_c += !same;
    }
  ASSERT_GT(curved_t, 300);
  ASSERT_GT(curved_c, 300);
  EXPECT_GT(warm_cells, 50);  // both checker cells show on the curved faces
  EXPECT_GT(cold_cells, 50);
  // Cell borders and rims may go either way between the raster and the ray (as above).
  EXPECT_LE(bad_t, curved_t / 50);
  EXPECT_LE(bad_c, curved_c / 50);
}

TEST(RenderThermal, DepthEdgesBlendForegroundAndBackground) {
  // A warm post in front of a wall; its left edge at 1/2 of a pixel: the pixel reads halfway in
  // radiance with 2 x 2 samples.
  const auto scene = parse(
      "environment ambient 20\nmaterial wall temperature 20 emissivity 1\n"
      "material warm temperature 40 emissivity 1\n"
      "plane point 4 0 0 normal -1 0 0 material wall\n"
      "box name post centre 2 -1 0 size 0.2 2 4 material warm\n");
  Renderer r(scene);
  const CameraModel m = CameraModel::thermal();
  // The post's face x = 1.9 spans y <= 0; its edge y = 0 at column 160.0 - 0.5 + 0.5.
  const double yc = 1.9 * (160.0 - m.cx) / m.fx;
  const Thermal f = thermal(r, lookAt({0, yc, 0}, {1, yc, 0}), exactSensor(2));
  const rc::sim::Radiometry rad;
  EXPECT_NEAR(f.at(160, 120), rad.temperatureC((rad.radiance(40) + rad.radiance(20)) / 2), 0.01);
  EXPECT_NEAR(f.at(159, 120), 20, 1e-3);
  EXPECT_NEAR(f.at(161, 120), 40, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// RGB

TEST(RenderRgb, CheckerCellsAppearAtTheProjectedPlaces) {
  const auto scene = parse(
      "environment ambient_light 1\nlight direction 0 0 1 intensity 0\n"
      "material c rgb 0.8 0.8 0.8 rgb2 0.05 0.05 0.05 texture checker texture_size 0.1\n"
      "plane point 2 0 0 normal -1 0 0 material c\n");
  Renderer r(scene);
  const Isometry3d T = lookAt({0, 0.013, 0.021}, {1, 0.013, 0.021});
  CameraModel distorted = CameraModel::webcam();
  distorted.k1 = -0.25;
  distorted.k2 = 0.07;
  distorted.p1 = 0.001;
  for (const CameraModel& m : {CameraModel::webcam(), distorted}) {
    std::vector<std::uint8_t> bgr(m.width * m.height * 3);
    r.renderRgb(T, m, bgr.data());
    const int light = srgb8(0.8), dark = srgb8(0.05);
    int checked = 0, wrong = 0;
    for (int v = 0; v < m.height; ++v)
      for (int u = 0; u < m.width; ++u) {
        // Where the pixel's ray meets the wall: u_wall = -y, v_wall = z (docs/scenes.md).
        const Vector3d d = T.linear() * m.ray({double(u), double(v)});
        const Vector3d p = T.translation() + (2.0 - T.translation().x()) / d.x() * d;
        const double su = -p.y() / 0.1, sv = p.z() / 0.1;
        // Skip pixels within 2.5 footprints (2 m / fx ~ 3.6 mm, more at distorted edges) of a
        // cell boundary.
        const double margin = 2.5 * 2.0 / (m.fx * d.x()) / 0.1 * (m.distorted() ? 1.5 : 1.0);
        if (std::abs(su - std::round(su)) < margin || std::abs(sv - std::round(sv)) < margin)
          continue;
        const bool odd = (static_cast<int>(std::floor(su)) + static_cast<int>(std::floor(sv))) & 1;
        const std::uint8_t* px = &bgr[3 * (v * m.width + u)];
        ++checked;
        for (int c = 0; c < 3; ++c) wrong += std::abs(px[c] - (odd ? dark : light)) > 1;
      }
    EXPECT_GT(checked, m.width * m.height * 2 / 5);
    EXPECT_EQ(wrong, 0) << (m.distorted() ? "distorted" : "pinhole");
  }
}

TEST(RenderRgb, ShadingIsAmbientPlusLambert) {
  const auto scene = parse(
      "environment ambient_light 0.2\nlight direction -1 0 0 intensity 0.5\n"
      "material c rgb 0.5 0.25 1\n"
      "plane point 2 0 0 normal -1 0 0 material c\n");
  Renderer r(scene);
  const CameraModel m = CameraModel::webcam();
  std::vector<std::uint8_t> bgr(m.width * m.height * 3);
  r.renderRgb(lookAt(Vector3d::Zero(), Vector3d::UnitX()), m, bgr.data());
  // Facing the light: 0.2 + 0.5 * 1 = 0.7 times the albedo, then sRGB (BGR order).
  const std::uint8_t* px = &bgr[3 * (240 * 640 + 320)];
  EXPECT_NEAR(px[2], srgb8(0.5 * 0.7), 1);
  EXPECT_NEAR(px[1], srgb8(0.25 * 0.7), 1);
  EXPECT_NEAR(px[0], srgb8(1.0 * 0.7), 1);
}

TEST(RenderRgb, ImagePosterShowsItsTexelsAtTheProjectedPlaces) {
  const auto scene = std::make_shared<const Scene>(Scene::load(kScenes + "/wide-area.scene"));
  Renderer r(scene);
  const CameraModel m = CameraModel::webcam();
  const Isometry3d T = lookAt({5, 3.5, 1.5}, {5, 6.2, 1.5});
  std::vector<std::uint8_t> bgr(m.width * m.height * 3);
  r.renderRgb(T, m, bgr.data());
  // The 160 x 120 poster image is stretched over the 0.8 x 0.6 m face (x 4.6..5.4, z 1.2..1.8):
  // texel (s, t) is at x = 4.6 + 0.8 s, z = 1.8 - 0.6 t. Red disc centre (50, 75), green band
  // (80, 25), white field (80, 45).
  auto pixelOf = [&](double s, double t) {
    const Vector3d p(4.6 + 0.8 * s / 160, 6.19, 1.8 - 0.6 * t / 120);
    const auto px = m.project(T.inverse() * p);
    EXPECT_TRUE(px && m.inImage(*px));
    const int u = static_cast<int>(std::lround(px->x())),
              v = static_cast<int>(std::lround(px->y()));
    return &bgr[3 * (v * m.width + u)];
  };
  const std::uint8_t* red = pixelOf(50, 75);
  EXPECT_GT(red[2], 3 * red[1]);
  EXPECT_GT(red[2], 3 * red[0]);
  const std::uint8_t* green = pixelOf(80, 25);
  EXPECT_GT(green[1], 2 * green[2]);
  const std::uint8_t* white = pixelOf(80, 45);
  EXPECT_GT(white[0], 120);
  EXPECT_NEAR(white[0], white[2], 8);
}

// ---------------------------------------------------------------------------------------------
// Against exact ray casting

struct View {
  const char* scene;
  Vector3d eye, target;
};

TEST(RenderReference, ImagesEqualExactRayCastingAndAppearance) {
  const std::vector<View> views = {
      {"lab-room", {0, 0, 1.0}, {3, 0.5, 0.7}},
      {"lab-room", {0.5, -0.5, 0.6}, {-3, -1, 0.2}},
      {"lab-room", {0, 0, 1.5}, {2.5, 3, 0.4}},
      {"wide-area", {12.5, 0.3, 0.9}, {15.3, -0.6, 0.4}},
      {"wide-area", {13, -2.0, 1.2}, {13, -5, 0.4}},
      {"board", {3.0, 0, 0.6}, {3.0, 1.2, 0.5}},
      {"corridor", {11, 0, 1.0}, {12, 1, 1.0}},
  };
  CameraModel td = CameraModel::thermal();
  td.k1 = -0.2;
  td.k2 = 0.05;
  td.p2 = 0.001;
  CameraModel wd = CameraModel::webcam();
  wd.k1 = -0.25;
  wd.k2 = 0.08;
  std::mt19937_64 rng(5);
  for (const View& view : views) {
    const auto scene =
        std::make_shared<const Scene>(Scene::load(kScenes + "/" + view.scene + ".scene"));
    Renderer r(scene);
    const Isometry3d T = lookAt(view.eye, view.target);
    const auto& env = scene->environment();
    std::vector<rc::sim::Light> lights = env.lights;
    if (lights.empty()) lights.push_back(rc::sim::Light{});
    for (const CameraModel& tm : {CameraModel::thermal(), td}) {
      const Thermal f = thermal(r, T, exactSensor(1), 0, tm);
      std::vector<float> depth(f.c.size());
      std::vector<std::int32_t> prim(f.c.size());
      r.renderDepth(T, tm, depth.data(), prim.data());
      int bad_t = 0, bad_d = 0, n = 0;
      for (int k = 0; k < 1500; ++k, ++n) {
        const int u = static_cast<int>(rng() % tm.width), v = static_cast<int>(rng() % tm.height);
        const double ref = referenceReading(*scene, T, tm, {double(u), double(v)});
        bad_t += std::abs(f.at(u, v) - ref) > 0.02;
        const Vector3d d = T.linear() * tm.ray({double(u), double(v)});
        const auto hit = scene->cast(T.translation(), d, 1e6);
        const std::size_t i = static_cast<std::size_t>(v) * tm.width + u;
        if (!hit) {
          bad_d += prim[i] != -1;
        } else {
          const double z = (hit->point - T.translation()).dot(T.linear().col(2));
          bad_d += prim[i] != hit->primitive || std::abs(depth[i] - z) > 1e-4 * z;
        }
      }
      // Ties where primitives touch may go either way; nothing else may differ.
      EXPECT_LE(bad_t, n / 200) << view.scene << (tm.distorted() ? " distorted" : "");
      EXPECT_LE(bad_d, n / 200) << view.scene << (tm.distorted() ? " distorted" : "");
    }
    for (const CameraModel& cm : {CameraModel::webcam(), wd}) {
      std::vector<std::uint8_t> bgr(cm.width * cm.height * 3);
      r.renderRgb(T, cm, bgr.data());
      int bad = 0, n = 0;
      for (int k = 0; k < 1500; ++k, ++n) {
        const int u = static_cast<int>(rng() % cm.width), v = static_cast<int>(rng() % cm.height);
        const Vector3d d = T.linear() * cm.ray({double(u), double(v)});
        const auto hit = scene->cast(T.translation(), d, 1e6);
        Eigen::Vector3d expected = env.background_rgb.cast<double>();
        if (hit) {
          double shade = env.ambient_light;
          for (const auto& l : lights) {
            const Vector3d dir = l.kind == rc::sim::Light::Kind::Point
                                     ? Vector3d((l.vector - hit->point).normalized())
                                     : l.vector.normalized();
            shade += l.intensity * std::max(0.0, hit->normal.dot(dir));
          }
          expected = rc::sim::appearanceAt(*scene, *hit).albedo.cast<double>() * shade;
        }
        const std::uint8_t* px = &bgr[3 * (v * cm.width + u)];
        bool same = true;
        for (int c = 0; c < 3; ++c) same = same && std::abs(px[c] - srgb8(expected[2 - c])) <= 1;
        bad += !same;
      }
      EXPECT_LE(bad, n / 200) << view.scene << (cm.distorted() ? " distorted" : "");
    }
    // The rasteriser decides nearly everything; ray casts only at curved rims and lens samples
    // between raster cells of different faces.
    EXPECT_LT(double(r.stats().fallback_rays), 0.03 * r.stats().samples) << view.scene;
  }
}

// ---------------------------------------------------------------------------------------------
// Scenes seen by the thermal camera

TEST(RenderScenes, VictimsReadBodyTemperatureAndStandOut) {
  const auto scene = std::make_shared<const Scene>(Scene::load(kScenes + "/wide-area.scene"));
  Renderer r(scene);
  const Isometry3d T = lookAt({12.5, 0.3, 0.9}, {15.3, -0.6, 0.4});
  const Thermal f = thermal(r, T, exactSensor(1));
  std::vector<std::int32_t> prim(f.c.size());
  r.renderDepth(T, f.m, nullptr, prim.data());
  int victim = 0, body_temperature = 0, other = 0;
  for (std::size_t i = 0; i < f.c.size(); ++i) {
    if (prim[i] < 0) continue;
    const std::string& name = scene->primitives()[prim[i]].name;
    if (name.rfind("v2/", 0) == 0) {
      // Skin 34 degC (eps 0.98) and clothes 31 (0.95) read 30.4-33.7 head on, above 29 to 70 deg;
      // rims seen at grazing angles read lower (towards the 20 degC surroundings).
      EXPECT_GE(f.c[i], 20.0) << name;
      EXPECT_LE(f.c[i], 34.0) << name;
      body_temperature += f.c[i] >= 28.0;
      ++victim;
    } else {
      EXPECT_LE(f.c[i], 21.5) << name;
      ++other;
    }
  }
  EXPECT_GT(victim, 500);
  EXPECT_GT(body_temperature, 0.85 * victim);
  EXPECT_GT(other, 10000);
}

TEST(RenderScenes, CalibrationBoardCellsShowInThermalAndRgb) {
  const auto scene = std::make_shared<const Scene>(Scene::load(kScenes + "/board.scene"));
  Renderer r(scene);
  const auto& board =
      std::get<rc::sim::Box>(scene->primitives()[scene->findPrimitive("board")].shape);
  // The thermal camera on the robot as it passes the board, 0.6 m up.
  const Isometry3d T = lookAt({3.0, 0, 0.6}, board.centre);
  const Thermal f = thermal(r, T);  // with noise and offset
  const CameraModel rgb = CameraModel::webcam();
  std::vector<std::uint8_t> bgr(rgb.width * rgb.height * 3);
  r.renderRgb(T, rgb, bgr.data());
  const Vector3d eu = board.R_world_box.col(0), ev = board.R_world_box.col(2),
                 n = -board.R_world_box.col(1);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 8; ++j) {
      const Vector3d p =
          board.centre + 0.0025 * n + (-0.125 + 0.05 * i) * eu + (-0.175 + 0.05 * j) * ev;
      const bool tape = (i + j) % 2;
      const auto pt = f.m.project(T.inverse() * p);
      ASSERT_TRUE(pt && f.m.inImage(*pt));
      const float t =
          f.at(static_cast<int>(std::lround(pt->x())), static_cast<int>(std::lround(pt->y())));
      if (tape)
        EXPECT_GT(t, 15.0) << i << " " << j;  // the board's 22 degC, seen through eps 0.95
      else
        EXPECT_LT(t, -5.0) << i << " " << j;  // aluminium mirrors the cold sky
      const auto pc = rgb.project(T.inverse() * p);
      const std::uint8_t* px = &bgr[3 * (std::lround(pc->y()) * rgb.width + std::lround(pc->x()))];
      // Tape is beige (blue well below red), aluminium grey (blue about red).
      if (tape)
        EXPECT_LT(px[0] + 20, px[2]) << i << " " << j;
      else
        EXPECT_NEAR(px[0], px[2], 8) << i << " " << j;
    }
}

TEST(RenderScenes, BodyWarmerIsAWarmSpotOnTheCorridorWall) {
  const auto scene = std::make_shared<const Scene>(Scene::load(kScenes + "/corridor.scene"));
  Renderer r(scene);
  const Isometry3d T = lookAt({12.01, 0, 1.01}, {12.01, 1, 1.01});
  const Thermal f = thermal(r, T, exactSensor());
  const rc::sim::Radiometry rad;
  const double l20 = rad.radiance(20);
  auto pixelOf = [&](const Vector3d& p) {
    const auto px = f.m.project(T.inverse() * p);
    return Vector2d(std::round(px->x()), std::round(px->y()));
  };
  auto readingAt = [&](const Vector2d& px) { return f.at(int(px.x()), int(px.y())); };
  // At the centre, a half width along the wall, a half width up, and 0.3 m away: the footprint
  // mean equals the reading of the pixel's centre ray (to second order in the pixel size).
  for (const Vector3d& p : {Vector3d(12.0, 1, 1.0), Vector3d(12.05, 1, 1.0),
                            Vector3d(12.0, 1, 1.065), Vector3d(12.3, 1, 1.0)}) {
    const Vector2d px = pixelOf(p);
    EXPECT_NEAR(readingAt(px), referenceReading(*scene, T, f.m, px), 0.05) << p.transpose();
  }
  // 45 degC through eps 0.92 at the centre; 32.5 degC at a half width (the pixel centre is
  // within 1.5 mm of it, where the profile falls 0.35 degC/mm); the wall's 20 away from it.
  EXPECT_NEAR(readingAt(pixelOf({12.0, 1, 1.0})),
              rc::sim::apparentTemperatureC(rad, 45, 0.92, 1, l20), 0.1);
  EXPECT_NEAR(readingAt(pixelOf({12.05, 1, 1.0})),
              rc::sim::apparentTemperatureC(rad, 32.5, 0.92, 1, l20), 0.6);
  EXPECT_NEAR(readingAt(pixelOf({12.3, 1, 1.0})), 20.0, 0.01);
}

// ---------------------------------------------------------------------------------------------
// API

TEST(RenderApi, RefusesBadInputAndResizesOneShotOutputs) {
  EXPECT_THROW(Renderer(nullptr), std::invalid_argument);
  const auto scene = parse(kPatchScene);
  Renderer r(scene);
  CameraModel bad = CameraModel::thermal();
  bad.fx = -1;
  std::vector<float> c(320 * 240);
  EXPECT_THROW(r.renderThermal(Isometry3d::Identity(), bad, ThermalSensor{}, 0, c.data()),
               std::invalid_argument);
  rc::sim::RgbOptions opt;
  opt.samples_per_axis = 9;
  std::vector<std::uint8_t> bgr;
  EXPECT_THROW(rc::sim::renderRgb(*scene, Isometry3d::Identity(), CameraModel::webcam(), bgr, opt),
               std::invalid_argument);
  rc::sim::renderRgb(*scene, lookAt(Vector3d::Zero(), Vector3d::UnitX()), CameraModel::webcam(),
                     bgr);
  EXPECT_EQ(bgr.size(), 640u * 480 * 3);
  std::vector<float> t;
  rc::sim::renderThermal(*scene, lookAt(Vector3d::Zero(), Vector3d::UnitX()),
                         CameraModel::thermal(), t, exactSensor());
  ASSERT_EQ(t.size(), 320u * 240);
  EXPECT_GT(t[120 * 320 + 160], 34);
  // Anti-aliased RGB averages samples: a checker seen from far is mid grey on average.
  rc::sim::RgbOptions aa;
  aa.samples_per_axis = 4;
  rc::sim::renderRgb(*parse("environment ambient_light 1\nlight direction 0 0 1 intensity 0\n"
                            "material c rgb 1 1 1 rgb2 0 0 0 texture checker texture_size 0.002\n"
                            "plane point 2 0 0 normal -1 0 0 material c\n"),
                     lookAt(Vector3d::Zero(), Vector3d::UnitX()), CameraModel::webcam(), bgr, aa);
  double mean = 0;  // in linear colour
  for (std::uint8_t b : bgr) {
    const double e = b / 255.0;
    mean += e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
  }
  mean /= bgr.size();
  EXPECT_NEAR(mean, 0.5, 0.03);
}

}  // namespace
