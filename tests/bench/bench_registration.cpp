// bench_registration --scene etc/scenes/lab-room.scene [--voxel M] [--max-distance M]
//   [--iterations N] [--repeat N] [--skip-ours]
// bench_registration --real-pair DIR [--repeat N]
//   The real LiDAR pair (DIR/source.ply, target.ply, T_target_source.txt): for each method the
//   whole process as rc-register runs it with its defaults (read both files, voxel from the data,
//   down-sample, normals or covariances, k-d tree, align from the identity; one thread), its
//   pose error and times (CPU and wall, median of --repeat); also GICP and point-to-plane with
//   small_gicp's settings (0.10 m voxel, fixed 1.0 m gate, no kernel). Prints one JSON object.
// One simulated lab-room sweep pair (~100k points each), the same voxel down-sampling and normals
// for everyone, then ours (rc::reg, 1 and 2 threads) against pcl::IterativeClosestPoint and
// pcl::IterativeClosestPointWithNormals: same maximum correspondence distance, iteration cap and
// step thresholds (PCL's transformation / rotation epsilons set so it can stop early), one thread.
// Times are the median of --repeat runs of the alignment (k-d tree of the target included).
// Prints one JSON object.
#include <rc/io/json.hpp>
#include "sweep_sim.hpp"

#include <rc/io/pcd.hpp>

#include <Eigen/SVD>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

using namespace rc::reg;
using Clock = std::chrono::steady_clock;

// Process CPU time (ms): on a shared, loaded machine wall time mostly measures the neighbours.
double cpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

pcl::PointCloud<pcl::PointNormal>::Ptr toPcl(const PointCloud& c) {
  pcl::PointCloud<pcl::PointNormal>::Ptr out(new pcl::PointCloud<pcl::PointNormal>);
  out->resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    auto& p = (*out)[i];
    p.x = c.points[i].x(), p.y = c.points[i].y(), p.z = c.points[i].z();
    p.normal_x = c.normals[i].x(), p.normal_y = c.normals[i].y(), p.normal_z = c.normals[i].z();
    p.curvature = 0;
  }
  return out;
}

pcl::PointCloud<pcl::PointXYZ>::Ptr toPclXyz(const PointCloud& c) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  out->resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) (*out)[i] = pcl::PointXYZ(c.points[i].x(), c.points[i].y(), c.points[i].z());
  return out;
}

struct Run {
  double ms = 0;       // CPU time (one thread: the time on an idle machine)
  double wall_ms = 0;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  int iterations = 0;
};

struct Phases {
  double read_ms = 0, voxel_ms = 0, align_ms = 0, cpu_ms = 0, wall_ms = 0;
  double voxel_m = 0;
  size_t source_points = 0, target_points = 0;
  Result r;
};

// One whole run: read, voxel (chosen from the data or given), down-sample, registration
// (normals or covariances, k-d tree and the alignment happen inside registerClouds).
Phases wholeProcess(const std::string& dir, const Params& p, double voxel_given) {
  Phases ph;
  const double c0 = cpuMs();
  const auto t0 = Clock::now();
  auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  PointCloud src = fromIoCloud(rc::io::readCloud(dir + "/source.ply"));
  PointCloud tgt = fromIoCloud(rc::io::readCloud(dir + "/target.ply"));
  const auto t1 = Clock::now();
  ph.voxel_m = voxel_given >= 0 ? voxel_given : chooseVoxel(src.size() > tgt.size() ? src : tgt);
  if (ph.voxel_m > 0) src = voxelDownsample(src, ph.voxel_m), tgt = voxelDownsample(tgt, ph.voxel_m);
  const auto t2 = Clock::now();
  ph.r = registerClouds(src, tgt, p);
  const auto t3 = Clock::now();
  ph.cpu_ms = cpuMs() - c0;
  ph.read_ms = ms(t0, t1), ph.voxel_ms = ms(t1, t2), ph.align_ms = ms(t2, t3), ph.wall_ms = ms(t0, t3);
  ph.source_points = src.size(), ph.target_points = tgt.size();
  return ph;
}

int realPair(const std::string& dir, int repeat) {
  Eigen::Matrix4d truth;
  {
    std::ifstream in(dir + "/T_target_source.txt");
    for (int i = 0; i < 16; ++i) in >> truth(i / 4, i % 4);
    if (!in) throw std::runtime_error("cannot read " + dir + "/T_target_source.txt");
    // 6 significant digits: use the nearest rotation (as the test does).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(truth.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    truth.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  }
  struct Case {
    std::string name;
    Method method;
    bool small_gicp_settings;
  };
  const std::vector<Case> cases = {{"gicp", Method::Gicp, false},     {"p2plane", Method::PointToPlane, false},
                                   {"p2p", Method::PointToPoint, false}, {"gicp_small_gicp_settings", Method::Gicp, true},
                                   {"p2plane_small_gicp_settings", Method::PointToPlane, true}};
  using rc::io::Json;
  Json out = Json::object();
  out.set("data", dir).set("repeat", repeat).set("threads", 1);
  for (size_t c = 0; c < cases.size(); ++c) {
    Params p;
    p.method = cases[c].method;
    p.convergence.max_iterations = 50;  // rc-register's default
    double voxel = -1;                  // from the data
    if (cases[c].small_gicp_settings) {
      voxel = 0.10;
      p.rejection.max_distance = 1.0;
      p.rejection.adaptive = false;
      p.kernel.type = Kernel::None;
    }
    std::vector<Phases> runs;
    for (int k = 0; k < repeat; ++k) runs.push_back(wholeProcess(dir, p, voxel));
    auto med = [&](double Phases::*f) {
      std::vector<double> v;
      for (auto& r : runs) v.push_back(r.*f);
      return median(v);
    };
    const Phases& last = runs.back();
    out.set(cases[c].name,
            Json::object()
                .set("rotation_error_deg", Json::fixed(rotationErrorDeg(last.r.T_target_source, truth), 5))
                .set("translation_error_mm", Json::fixed(1e3 * translationError(last.r.T_target_source, truth), 3))
                .set("seconds", Json::fixed(med(&Phases::cpu_ms) / 1e3, 4))
                .set("wall_seconds", Json::fixed(med(&Phases::wall_ms) / 1e3, 4))
                .set("read_ms", Json::fixed(med(&Phases::read_ms), 2))
                .set("voxel_ms", Json::fixed(med(&Phases::voxel_ms), 2))
                .set("registration_ms", Json::fixed(med(&Phases::align_ms), 2))
                .set("voxel_m", Json::fixed(last.voxel_m, 4))
                .set("source_points", last.source_points)
                .set("target_points", last.target_points)
                .set("iterations", last.r.iterations)
                .set("converged", bool(last.r.converged))
                .set("final_gate_m", Json::fixed(last.r.final_gate_m, 4))
                .set("fitness", Json::fixed(last.r.fitness, 4)));
  }
  std::printf("%s\n", out.dump().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = "etc/scenes/lab-room.scene";
  double voxel = 0.05, maxd = 0.3;
  int iters = 50, repeat = 3, lines = 100;
  bool skip_ours = false, skip_pcl = false;
  std::string real_pair;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return std::string(i + 1 < argc ? argv[++i] : ""); };
    if (a == "--scene") scene_path = next();
    else if (a == "--voxel") voxel = std::stod(next());
    else if (a == "--max-distance") maxd = std::stod(next());
    else if (a == "--iterations") iters = std::stoi(next());
    else if (a == "--repeat") repeat = std::stoi(next());
    else if (a == "--lines") lines = std::stoi(next());
    else if (a == "--skip-ours") skip_ours = true;
    else if (a == "--skip-pcl") skip_pcl = true;
    else if (a == "--real-pair") real_pair = next();
    else {
      std::fprintf(stderr, "bench_registration: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    if (!real_pair.empty()) return realPair(real_pair, repeat);
    auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
    // Two sweeps from the lab-room run: 0.5 m apart with a 0.2 rad turn.
    const auto T_w_a = rc::regsim::planarPose(-1.8, 0.6, -0.20);
    const auto T_w_b = rc::regsim::planarPose(-1.3, 0.45, 0.0);
    rc::regsim::SweepOptions so;
    so.lines = lines;
    so.seed = 11;
    const auto sa = rc::regsim::simulateSweep(scene, T_w_a, so);
    so.seed = 12;
    const auto sb = rc::regsim::simulateSweep(scene, T_w_b, so);
    const Eigen::Matrix4d truth = (T_w_a.inverse() * T_w_b).matrix();  // T_target_source, target = a
    PointCloud target = voxelDownsample(sa.cloud, voxel), source = voxelDownsample(sb.cloud, voxel);
    estimateNormals(target, 12, 1);
    estimateNormals(source, 12, 1);
    Params p;
    p.rejection.max_distance = maxd;
    p.rejection.max_normal_angle_rad = 0;  // PCL does not reject on normals
    p.rejection.adaptive = false;          // PCL's fixed gate, no kernel: like for like
    p.kernel.type = Kernel::None;
    p.convergence.max_iterations = iters;
    p.convergence.translation_eps = 1e-5;
    p.convergence.rotation_eps = 1e-5;
    p.convergence.relative_rmse_eps = 1e-6;
    p.report_degeneracy = false;  // alignment only, as PCL
    auto ours = [&](Method m, int threads) {
      Params q = p;
      q.method = m;
      q.threads = threads;
      std::vector<double> t, tc;
      Run r;
      for (int k = 0; k < repeat; ++k) {
        const auto t0 = Clock::now();
        const double c0 = cpuMs();
        Registration reg(q);
        reg.setTarget(target);
        const Result res = reg.align(source);
        tc.push_back(cpuMs() - c0);
        t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        r.T = res.T_target_source;
        r.iterations = res.iterations;
      }
      r.ms = median(tc);
      r.wall_ms = median(t);
      return r;
    };
    auto pclRun = [&](bool normals) {
      std::vector<double> t, tc;
      Run r;
      for (int k = 0; k < repeat; ++k) {
        Eigen::Matrix4f T;
        const auto t0 = Clock::now();
        const double c0 = cpuMs();
        if (normals) {
          auto src = toPcl(source), tgt = toPcl(target);
          pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
          icp.setInputSource(src);
          icp.setInputTarget(tgt);
          icp.setMaxCorrespondenceDistance(maxd);
          icp.setMaximumIterations(iters);
          icp.setTransformationEpsilon(1e-10);  // squared translation step: 1e-5 m
          icp.setTransformationRotationEpsilon(std::cos(1e-5));
          icp.setEuclideanFitnessEpsilon(1e-6);
          pcl::PointCloud<pcl::PointNormal> out;
          icp.align(out);
          T = icp.getFinalTransformation();
          r.iterations = icp.nr_iterations_;
        } else {
          auto src = toPclXyz(source), tgt = toPclXyz(target);
          pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
          icp.setInputSource(src);
          icp.setInputTarget(tgt);
          icp.setMaxCorrespondenceDistance(maxd);
          icp.setMaximumIterations(iters);
          icp.setTransformationEpsilon(1e-10);
          icp.setTransformationRotationEpsilon(std::cos(1e-5));
          icp.setEuclideanFitnessEpsilon(1e-6);
          pcl::PointCloud<pcl::PointXYZ> out;
          icp.align(out);
          T = icp.getFinalTransformation();
          r.iterations = icp.nr_iterations_;
        }
        tc.push_back(cpuMs() - c0);
        t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        r.T = T.cast<double>();
      }
      r.ms = median(tc);
      r.wall_ms = median(t);
      return r;
    };
    using rc::io::Json;
    Json out = Json::object();
    auto err = [&](const Run& r, const std::string& name) {
      out.set(name + "_ms", Json::fixed(r.ms, 3))
          .set(name + "_wall_ms", Json::fixed(r.wall_ms, 3))
          .set(name + "_iterations", r.iterations)
          .set(name + "_rotation_error_deg", Json::fixed(rotationErrorDeg(r.T, truth), 5))
          .set(name + "_translation_error_m", Json::fixed(translationError(r.T, truth), 6));
    };
    out.set("source_points_raw", sb.cloud.size()).set("target_points_raw", sa.cloud.size())
        .set("source_points", source.size()).set("target_points", target.size())
        .set("voxel_m", Json::fixed(voxel, 3)).set("max_distance_m", Json::fixed(maxd, 3))
        .set("iteration_cap", iters).set("repeat", repeat);
    if (!skip_ours) {
      err(ours(Method::PointToPoint, 1), "ours_p2p");
      err(ours(Method::PointToPlane, 1), "ours_p2plane");
      err(ours(Method::PointToPlane, 2), "ours_p2plane_2threads");
    }
    if (!skip_pcl) {
      err(pclRun(false), "pcl_p2p");
      err(pclRun(true), "pcl_p2plane");
    } else {
      out.set("pcl_skipped", true);
    }
    std::printf("%s\n", out.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_registration: error: %s\n", e.what());
    return 1;
  }
}
