// rc-experiment-perturbation --scene etc/scenes/lab-room.scene [--real CLOUD] [--trials N] --out FILE
// Basin of convergence: N seeded initial perturbations (translation up to 0.5 m, rotation up to
// 30 deg about a random axis) of the true pose of (a) a simulated lab-room sweep pair (p2p, p2plane,
// thermo) and (b) a real scan registered against a cropped, noised, transformed copy of itself
// (p2plane). Every run is coarse to fine (voxel 2v, max distance 1.5 m, then voxel v, 0.3 m).
// Success: within 2 deg and 5 cm of the truth.
#include "sweep_sim.hpp"

#include <rc/cli/args.hpp>
#include <rc/io/json.hpp>
#include <rc/io/pcd.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

using namespace rc::reg;

namespace {

Eigen::Isometry3d perturbation(int seed, double max_t, double max_r_deg) {
  std::mt19937 rng(uint32_t(1000 + seed));
  std::normal_distribution<double> nd(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::Vector3d a(nd(rng), nd(rng), nd(rng)), d(nd(rng), nd(rng), nd(rng));
  a.normalize(), d.normalize();
  Eigen::Isometry3d P = Eigen::Isometry3d::Identity();
  P.linear() = Eigen::AngleAxisd(u(rng) * max_r_deg * M_PI / 180, a).toRotationMatrix();
  P.translation() = d * (u(rng) * max_t);
  return P;
}

struct Pyramid {
  PointCloud coarse_s, coarse_t, fine_s, fine_t;
};

Pyramid pyramid(const PointCloud& s, const PointCloud& t, double v) {
  Pyramid p;
  p.coarse_s = voxelDownsample(s, 2 * v), p.coarse_t = voxelDownsample(t, 2 * v);
  p.fine_s = voxelDownsample(s, v), p.fine_t = voxelDownsample(t, v);
  return p;
}

double successRate(const Pyramid& py, Method m, const Eigen::Matrix4d& truth, int trials, int threads, double* seconds) {
  Params c;
  c.method = m;
  c.threads = threads;
  c.rejection.max_distance = 1.5;
  c.convergence.max_iterations = 40;
  c.kernel = {Kernel::Huber, 0.3};
  c.report_degeneracy = false;
  Params f = c;
  f.rejection.max_distance = 0.3;
  f.convergence.max_iterations = 40;
  f.kernel = {Kernel::Huber, 0.1};
  Registration rc_(c), rf(f);
  rc_.setTarget(py.coarse_t);
  rf.setTarget(py.fine_t);
  int ok = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < trials; ++k) {
    const Eigen::Matrix4d init = (perturbation(k, 0.5, 30) * Eigen::Isometry3d(truth)).matrix();
    const Result a = rc_.align(py.coarse_s, init);
    const Result b = rf.align(py.fine_s, a.T_target_source);
    if (rotationErrorDeg(b.T_target_source, truth) <= 2 && translationError(b.T_target_source, truth) <= 0.05) ++ok;
  }
  *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return double(ok) / trials;
}

}  // namespace

int main(int argc, char** argv) {
  static const char* const kUsage =
      "usage: rc-experiment-perturbation [--scene FILE (etc/scenes/lab-room.scene)] [--real FILE]\n"
      "         [--trials N (100)] [--threads N (2)] [--out FILE.json]\n"
      "Registration's success rate against random start perturbations (docs/registration.md).\n";
  try {
    rc::cli::checkOptions(argc, argv, kUsage, {"--scene", "--real", "--trials", "--threads", "--out"});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-perturbation: %s\n", e.what());
    return 2;
  }
  std::string scene_path = "etc/scenes/lab-room.scene", real, out;
  int trials = 100, threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--scene") scene_path = argv[i + 1];
    else if (a == "--real") real = argv[i + 1];
    else if (a == "--trials") trials = std::stoi(argv[i + 1]);
    else if (a == "--threads") threads = std::stoi(argv[i + 1]);
    else if (a == "--out") out = argv[i + 1];
    else {
      std::fprintf(stderr, "rc-experiment-perturbation: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    using rc::io::Json;
    // Rates and seconds to six significant digits, as the figures have always been written.
    auto num = [](double v) { return Json::sig(v, 6); };
    Json js = Json::object();
    js.set("trials", trials).set("max_perturbation_m", 0.5).set("max_perturbation_deg", 30);
    auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
    const auto T_w_a = rc::regsim::planarPose(-1.8, 0.6, -0.20);
    const auto T_w_b = rc::regsim::planarPose(-1.3, 0.45, 0.0);
    rc::regsim::SweepOptions so;
    so.lines = 200;
    so.seed = 21;
    const auto sa = rc::regsim::simulateSweep(scene, T_w_a, so);
    so.seed = 22;
    const auto sb = rc::regsim::simulateSweep(scene, T_w_b, so);
    const Eigen::Matrix4d truth = (T_w_a.inverse() * T_w_b).matrix();
    const Pyramid py = pyramid(sb.cloud, sa.cloud, 0.05);
    for (Method m : {Method::PointToPoint, Method::PointToPlane, Method::Thermo}) {
      double sec = 0;
      const double r = successRate(py, m, truth, trials, threads, &sec);
      js.set("success_rate_" + methodName(m), num(r)).set("seconds_" + methodName(m), num(sec));
      std::fprintf(stderr, "lab-room %s: %.2f (%.1f s)\n", methodName(m).c_str(), r, sec);
    }
    if (!real.empty()) {
      PointCloud cloud = fromIoCloud(rc::io::readCloud(real));
      if (cloud.size() < 100) throw std::runtime_error("the real scan '" + real + "' has too few points");
      // Target: cropped (the 20 % of the x extent with the largest x removed), noised (1 cm),
      // moved by a known transform.
      std::vector<float> xs;
      for (auto& p : cloud.points) xs.push_back(p.x());
      std::nth_element(xs.begin(), xs.begin() + long(xs.size() * 8 / 10), xs.end());
      const float xcut = xs[xs.size() * 8 / 10];
      PointCloud t;
      std::mt19937 rng(5);
      std::normal_distribution<float> nd(0, 0.01f);
      for (auto& p : cloud.points)
        if (p.x() <= xcut) t.points.push_back(p + Eigen::Vector3f(nd(rng), nd(rng), nd(rng)));
      const Eigen::Isometry3d T_t_s = rc::geometry::fromXyzRpy(0.8, -0.5, 0.1, 0.02, -0.03, 0.35);
      t = transformed(t, T_t_s);
      const Pyramid pr = pyramid(cloud, t, 0.1);
      double sec = 0;
      const double r = successRate(pr, Method::PointToPlane, T_t_s.matrix(), trials, threads, &sec);
      js.set("success_rate_real_p2plane", num(r)).set("seconds_real_p2plane", num(sec)).set("real_points", cloud.size());
      std::fprintf(stderr, "real p2plane: %.2f (%.1f s)\n", r, sec);
    }
    js.set("lab_room_points", Json::array({sb.cloud.size(), sa.cloud.size()}));
    std::printf("%s\n", js.dump().c_str());
    if (!out.empty()) rc::io::writeJsonFile(out, js);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-perturbation: error: %s\n", e.what());
    return 1;
  }
}
