// Simulated camera throughput on one core; prints JSON (ms per frame).
//   bench_render [scene-file] [frames] [image-dir] [x y z]
// The cameras sit at (x, y, z) (default 0.5 m above the origin) and turn a full circle over the
// frames (yaw steps),
// looking 10 deg down: the RGB webcam (640 x 480) and the thermal camera (320 x 240, 50 x 37.5 deg,
// 3 x 3 footprint samples), each also with lens distortion. With an image-dir, the first frame of
// each is written there as PNG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <rc/io/json.hpp>
#include <rc/simulation/render.hpp>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

// Camera (x right, y down, z forward) at p, looking along yaw (about world z) and pitch down.
rc::geometry::Isometry3d cameraPose(const Eigen::Vector3d& p, double yaw, double pitch_down) {
  Eigen::Matrix3d R_body_cam;  // body: x forward, y left, z up
  R_body_cam << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  rc::geometry::Isometry3d T = rc::geometry::Isometry3d::Identity();
  T.linear() = rc::geometry::Rz(yaw) * rc::geometry::Ry(pitch_down) * R_body_cam;
  T.translation() = p;
  return T;
}

struct Figures {
  double mean = 0, p50 = 0, p90 = 0, max = 0, fallback = 0, triangles = 0, raster = 0, shade = 0;
};

template <class F>
Figures timeFrames(rc::sim::Renderer& r, const Eigen::Vector3d& eye, int frames, F&& render) {
  std::vector<double> ms;
  double fallback = 0, triangles = 0, f_raster = 0, f_shade = 0;
  for (int i = 0; i < frames; ++i) {
    const double yaw = 2 * kPi * i / frames;
    const auto t0 = Clock::now();
    render(cameraPose(eye, yaw, 10 * kPi / 180), i);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    const auto& s = r.stats();
    fallback += s.samples ? double(s.fallback_rays) / s.samples : 0.0;
    triangles += s.triangles;
    if (i > 0) {  // the first frame of a camera model also builds its sample tables
      f_raster += s.raster_ms / (frames - 1);
      f_shade += s.shade_ms / (frames - 1);
    }
  }
  Figures f;
  for (double v : ms) f.mean += v / frames;
  std::sort(ms.begin(), ms.end());
  f.p50 = ms[ms.size() / 2];
  f.p90 = ms[std::min(ms.size() - 1, ms.size() * 9 / 10)];
  f.max = ms.back();
  f.fallback = fallback / frames;
  f.triangles = triangles / frames;
  f.raster = frames > 1 ? f_raster : 0;
  f.shade = frames > 1 ? f_shade : 0;
  return f;
}

rc::io::Json figures(const Figures& f) {
  using rc::io::Json;
  return Json::object()
      .set("ms_mean", Json::fixed(f.mean, 2))
      .set("ms_p50", Json::fixed(f.p50, 2))
      .set("ms_p90", Json::fixed(f.p90, 2))
      .set("ms_max", Json::fixed(f.max, 2))
      .set("fps", Json::fixed(1000.0 / f.mean, 1))
      .set("raster_ms", Json::fixed(f.raster, 2))
      .set("shade_ms", Json::fixed(f.shade, 2))
      .set("fallback_ray_fraction", Json::fixed(f.fallback, 5))
      .set("triangles", Json::fixed(f.triangles, 0));
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : RC_DEFAULT_SCENE;
  const int frames = argc > 2 ? std::max(1, std::stoi(argv[2])) : 36;
  const std::string dir = argc > 3 ? argv[3] : "";
  const Eigen::Vector3d eye =
      argc > 6 ? Eigen::Vector3d(std::stod(argv[4]), std::stod(argv[5]), std::stod(argv[6]))
               : Eigen::Vector3d(0, 0, 0.5);
  try {
    auto scene = std::make_shared<rc::sim::Scene>(rc::sim::Scene::load(path));
    rc::sim::Renderer renderer(scene);
    const rc::sim::CameraModel rgb = rc::sim::CameraModel::webcam();
    const rc::sim::CameraModel thermal = rc::sim::CameraModel::thermal();
    rc::sim::CameraModel rgb_d = rgb, thermal_d = thermal;
    rgb_d.k1 = -0.25;
    rgb_d.k2 = 0.08;
    rgb_d.p1 = 0.001;
    rgb_d.p2 = -0.0005;
    thermal_d.k1 = -0.2;
    thermal_d.k2 = 0.05;
    std::vector<std::uint8_t> bgr(rgb.width * rgb.height * 3);
    std::vector<float> celsius(thermal.width * thermal.height);
    rc::sim::ThermalSensor sensor;

    auto rgbFrame = [&](const rc::sim::CameraModel& m, const char* file) {
      return [&, file](const rc::geometry::Isometry3d& T, int i) {
        renderer.renderRgb(T, m, bgr.data());
        if (i == 0 && !dir.empty())
          rc::sim::writeBgrImage(dir + "/" + file, m.width, m.height, bgr.data());
      };
    };
    auto thermalFrame = [&](const rc::sim::CameraModel& m, const char* file) {
      return [&, file](const rc::geometry::Isometry3d& T, int i) {
        renderer.renderThermal(T, m, sensor, i * 125000, celsius.data());
        if (i == 0 && !dir.empty())
          rc::sim::writeThermalImage(dir + "/" + file, m.width, m.height, celsius.data(), 10, 45);
      };
    };
    const Figures f_rgb = timeFrames(renderer, eye, frames, rgbFrame(rgb, "rgb.png"));
    const Figures f_th = timeFrames(renderer, eye, frames, thermalFrame(thermal, "thermal.png"));
    const Figures f_rgb_d = timeFrames(renderer, eye, frames, rgbFrame(rgb_d, "rgb_distorted.png"));
    const Figures f_th_d =
        timeFrames(renderer, eye, frames, thermalFrame(thermal_d, "thermal_distorted.png"));
    std::vector<float> depth(rgb.width * rgb.height);
    const Figures f_depth =
        timeFrames(renderer, eye, frames, [&](const rc::geometry::Isometry3d& T, int) {
          renderer.renderDepth(T, rgb, depth.data(), nullptr);
        });

    // The alternative considered: primary rays through the scene's BVH (visibility only, no
    // shading), for the same frames.
    auto bvhMs = [&](const rc::sim::CameraModel& m, int n) {
      std::vector<Eigen::Vector3d> rays;
      for (int v = 0; v < m.height * n; ++v)
        for (int u = 0; u < m.width * n; ++u)
          rays.push_back(m.ray({(u + 0.5) / n - 0.5, (v + 0.5) / n - 0.5}));
      double total = 0, sink = 0;
      const int k = std::max(1, frames / 6);
      for (int i = 0; i < k; ++i) {
        const auto T = cameraPose(eye, 2 * kPi * i / k, 10 * kPi / 180);
        const auto t0 = Clock::now();
        for (const auto& r : rays)
          if (auto h = scene->cast(T.translation(), T.linear() * r, 1e6)) sink += h->distance;
        total += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      }
      return sink > 0 ? total / k : total / k;
    };
    const double bvh_rgb = bvhMs(rgb, 1), bvh_th = bvhMs(thermal, sensor.samples_per_axis);

    using rc::io::Json;
    Json j = Json::object();
    j.set("scene", scene->name())
        .set("primitives", scene->primitives().size())
        .set("frames", frames)
        .set("thermal_samples_per_pixel", sensor.samples_per_axis * sensor.samples_per_axis)
        .set("rgb_640x480", figures(f_rgb))
        .set("thermal_320x240", figures(f_th))
        .set("rgb_640x480_distorted", figures(f_rgb_d))
        .set("thermal_320x240_distorted", figures(f_th_d))
        .set("depth_640x480", figures(f_depth))
        .set("bvh_primary_rays_only_ms", Json::object()
                                             .set("rgb_640x480", Json::fixed(bvh_rgb, 1))
                                             .set("thermal_320x240", Json::fixed(bvh_th, 1)));
    std::printf("%s\n", j.dump().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
