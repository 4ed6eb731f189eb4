// Ray-casting and simulated-laser throughput on one core; prints JSON.
//   bench_raycast [scene-file] [rays]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <rc/io/json.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/scene.hpp>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : RC_DEFAULT_SCENE;
  const long rays = argc > 2 ? std::stol(argv[2]) : 2000000;
  try {
    auto scene = std::make_shared<rc::sim::Scene>(rc::sim::Scene::load(path));
    const rc::sim::Aabb b = scene->bounds();

    // Origins in free space inside the bounds, directions uniform on the sphere.
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> g(0.0, 1.0);
    const int n_rays = 1 << 16;
    std::vector<Eigen::Vector3d> o, d;
    while (static_cast<int>(o.size()) < n_rays) {
      const Eigen::Vector3d p =
          b.min + (b.max - b.min).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
      if (scene->distanceToSurface(p) < 0.05) continue;
      o.push_back(p);
      d.push_back(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized());
    }

    long hits = 0;
    double checksum = 0;
    auto t0 = Clock::now();
    for (long i = 0; i < rays; ++i) {
      const int k = static_cast<int>(i & (n_rays - 1));
      if (auto h = scene->cast(o[k], d[k], 30.0)) {
        ++hits;
        checksum += h->distance;
      }
    }
    auto t1 = Clock::now();
    const double bvh_rays_s = rays / seconds(t0, t1);

    const long brute_rays = std::max(1L, rays / 20);
    t0 = Clock::now();
    for (long i = 0; i < brute_rays; ++i) {
      const int k = static_cast<int>(i & (n_rays - 1));
      if (auto h = scene->castBruteForce(o[k], d[k], 30.0)) checksum += h->distance;
    }
    t1 = Clock::now();
    const double brute_rays_s = brute_rays / seconds(t0, t1);

    const long dist_queries = std::max(1L, rays / 10);
    t0 = Clock::now();
    for (long i = 0; i < dist_queries; ++i)
      checksum += scene->distanceToSurface(o[i & (n_rays - 1)]);
    t1 = Clock::now();
    const double dist_s = dist_queries / seconds(t0, t1);

    // Full scans from a nodding laser at 0.5 m above the floor, moving during each line.
    auto scans_per_s = [&](rc::sim::LaserModel model, int scans) {
      rc::sim::SimulatedLaser laser(scene, model);
      std::vector<float> r(model.beams), in(model.beams);
      auto pose = [](std::int64_t t_us) {
        const double t = t_us * 1e-6;
        return rc::geometry::fromXyzRpy(0.1 * t, 0.0, 0.5, 0.6 * std::sin(0.5 * t), 0.0, 0.2 * t);
      };
      const auto a = Clock::now();
      for (int s = 0; s < scans; ++s) {
        laser.scan(static_cast<std::int64_t>(s) * 25000, pose, r.data(), in.data());
        checksum += r[540];
      }
      return scans / seconds(a, Clock::now());
    };
    rc::sim::LaserModel def;
    rc::sim::LaserModel thin = def;
    thin.divergence_rad = 0.0;
    const int scans = static_cast<int>(std::max(20L, rays / 8000));
    const double sps_default = scans_per_s(def, scans);
    const double sps_thin = scans_per_s(thin, scans);
    rc::sim::SimulatedLaser probe(scene, def);
    const int sub = probe.subRayCount();

    using rc::io::Json;
    Json j = Json::object();
    j.set("scene", scene->name())
        .set("primitives", scene->primitives().size())
        .set("bvh_items", scene->bvhItemCount())
        .set("bvh_nodes", scene->bvhNodeCount())
        .set("rays", rays)
        .set("hit_fraction", Json::fixed(static_cast<double>(hits) / rays, 4))
        .set("bvh_rays_per_s", Json::fixed(bvh_rays_s, 0))
        .set("brute_force_rays_per_s", Json::fixed(brute_rays_s, 0))
        .set("distance_queries_per_s", Json::fixed(dist_s, 0))
        .set("laser_beams", def.beams)
        .set("laser_sub_rays", sub)
        .set("scans_per_s", Json::fixed(sps_default, 1))
        .set("scan_rays_per_s", Json::fixed(sps_default * def.beams * sub, 0))
        .set("realtime_factor", Json::fixed(sps_default * def.line_period_s, 2))
        .set("scans_per_s_no_divergence", Json::fixed(sps_thin, 1))
        .set("checksum", Json::sig(checksum, 6));
    std::printf("%s\n", j.dump().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_raycast: %s\n", e.what());
    return 1;
  }
  return 0;
}
