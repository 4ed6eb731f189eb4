#include "sim.hpp"

#include <rc/geometry/pose.hpp>
#include <rc/simulation/laser.hpp>

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

namespace rc::novelty_exp {

LabelledCloud simulateMap(const std::shared_ptr<const rc::sim::Scene>& scene, const SweepSettings& s) {
  rc::sim::LaserModel lm;
  lm.range_noise_sigma_m = s.noise_sigma_m;
  lm.sub_rays = s.sub_rays;
  lm.seed = s.seed;
  rc::sim::SimulatedLaser laser(scene, lm);
  struct Stop {
    double x, y, yaw;
  };
  const Stop stops[3] = {{-1.5, -1.0, 0.0}, {0.0, -1.0, 0.0}, {1.0, -1.4, std::atan2(-0.4, 1.0)}};
  const int L = s.lines_per_stop, B = lm.beams;
  std::vector<std::vector<Eigen::Vector3f>> pts(3 * L);
  std::vector<std::vector<int>> lab(3 * L);
  tbb::parallel_for(0, 3 * L, [&](int li) {
    const int st = li / L, k = li % L;
    const double tilt = -1.5 + 3.0 * k / (L - 1);
    const Eigen::Isometry3d T_world_robot = rc::geometry::fromXyzRpy(stops[st].x, stops[st].y, 0, 0, 0, stops[st].yaw);
    const Eigen::Isometry3d T_robot_head = rc::geometry::fromXyzRpy(0.10, 0, 0.45, 0, 0, 0);
    Eigen::Isometry3d T_head_laser = Eigen::Isometry3d::Identity();
    T_head_laser.linear() = rc::geometry::Rx(tilt);
    const Eigen::Isometry3d T = T_world_robot * T_robot_head * T_head_laser;
    const int64_t stamp = 1'000'000 + int64_t(st) * 20'000'000 + int64_t(k) * 25'000;
    for (int i = 0; i < B; ++i) {
      const auto r = laser.beam(T, i, stamp);
      if (r.range_m <= 0) continue;
      const double b = lm.beamAngle(i);
      const Eigen::Vector3d p = T * Eigen::Vector3d(r.range_m * std::cos(b), r.range_m * std::sin(b), 0);
      pts[li].push_back(p.cast<float>());
      lab[li].push_back(r.primitive);
    }
  });
  LabelledCloud out;
  for (int li = 0; li < 3 * L; ++li) {
    out.points.insert(out.points.end(), pts[li].begin(), pts[li].end());
    out.primitive.insert(out.primitive.end(), lab[li].begin(), lab[li].end());
  }
  return out;
}

LabelledCloud cachedMap(const std::string& scene_path, const std::string& cache_dir, const SweepSettings& s) {
  namespace fs = std::filesystem;
  fs::create_directories(cache_dir);
  char name[512];
  std::snprintf(name, sizeof name, "%s_l%d_n%.4f_r%d_s%llu.bin", fs::path(scene_path).stem().c_str(), s.lines_per_stop,
                s.noise_sigma_m, s.sub_rays, (unsigned long long)s.seed);
  const fs::path file = fs::path(cache_dir) / name;
  const uint32_t magic = 0x4e4f5631;  // "NOV1"
  {
    std::ifstream in(file, std::ios::binary);
    uint32_t m = 0;
    uint64_t n = 0;
    if (in && in.read(reinterpret_cast<char*>(&m), 4) && m == magic && in.read(reinterpret_cast<char*>(&n), 8)) {
      LabelledCloud c;
      c.points.resize(n);
      c.primitive.resize(n);
      in.read(reinterpret_cast<char*>(c.points.data()), std::streamsize(n * sizeof(Eigen::Vector3f)));
      in.read(reinterpret_cast<char*>(c.primitive.data()), std::streamsize(n * sizeof(int)));
      if (in) return c;
    }
  }
  auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
  LabelledCloud c = simulateMap(scene, s);
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    const uint64_t n = c.points.size();
    out.write(reinterpret_cast<const char*>(&magic), 4);
    out.write(reinterpret_cast<const char*>(&n), 8);
    out.write(reinterpret_cast<const char*>(c.points.data()), std::streamsize(n * sizeof(Eigen::Vector3f)));
    out.write(reinterpret_cast<const char*>(c.primitive.data()), std::streamsize(n * sizeof(int)));
  }
  fs::rename(tmp, file);
  return c;
}

Eigen::Isometry3d registrationError(uint64_t seed, double rmin, double rmax, double tmin, double tmax) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ULL + 12345);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> u01(0, 1);
  Eigen::Vector3d axis(n01(rng), n01(rng), n01(rng));
  axis.normalize();
  Eigen::Vector3d dir(n01(rng), n01(rng), n01(rng));
  dir.normalize();
  const double ang = (rmin + (rmax - rmin) * u01(rng)) * M_PI / 180.0;
  const double t = tmin + (tmax - tmin) * u01(rng);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(ang, axis).toRotationMatrix();
  T.translation() = t * dir;
  return T;
}

}  // namespace rc::novelty_exp
