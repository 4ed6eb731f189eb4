// rc-experiment-corridor --scene etc/scenes/corridor.scene --out FILE.json [--clouds DIR]
// The thermography paper's Thermo-ICP experiment: two sweeps of a featureless corridor, at the
// origin and at (x, y, z, yaw) = (-200 mm, 0, 0, +10 deg) from it, a body warmer on the wall;
// plain ICP (point-to-point) against Thermo-ICP, both from the identity.
#include "sweep_sim.hpp"

#include <rc/io/cloud.hpp>
#include <rc/simulation/scene.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

using namespace rc::reg;

namespace {
std::string vec(const Eigen::Vector3d& v) {
  char b[128];
  std::snprintf(b, sizeof b, "[%.3f, %.3f, %.3f]", v.x(), v.y(), v.z());
  return b;
}
double yawDeg(const Eigen::Matrix4d& T) { return std::atan2(T(1, 0), T(0, 0)) * 180 / M_PI; }
}  // namespace

int main(int argc, char** argv) {
  std::string scene_path = "etc/scenes/corridor.scene", out, clouds;
  double voxel = 0.03, max_range = 6.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--scene") scene_path = argv[i + 1];
    else if (a == "--out") out = argv[i + 1];
    else if (a == "--clouds") clouds = argv[i + 1];
    else if (a == "--voxel") voxel = std::stod(argv[i + 1]);
    else if (a == "--max-range") max_range = std::stod(argv[i + 1]);
    else {
      std::fprintf(stderr, "rc-experiment-corridor: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    auto scene = std::make_shared<const rc::sim::Scene>(rc::sim::Scene::load(scene_path));
    // Origin of the experiment: on the centre line, 0.4 m before the warmer (x = 12 on the north wall).
    const rc::geometry::Isometry3d T_w_r1 = rc::regsim::planarPose(11.6, 0, 0);
    const rc::geometry::Isometry3d T_r1_r2 = rc::regsim::planarPose(-0.2, 0, 10.0 * M_PI / 180);
    const rc::geometry::Isometry3d T_w_r2 = T_w_r1 * T_r1_r2;
    rc::regsim::SweepOptions so;
    so.max_range_m = max_range;  // the corridor's ends (11.6 m and 12.4 m away) stay out of range
    so.seed = 1;
    const auto s1 = rc::regsim::simulateSweep(scene, T_w_r1, so);
    so.seed = 2;
    const auto s2 = rc::regsim::simulateSweep(scene, T_w_r2, so);
    if (!clouds.empty()) {
      rc::io::writePly(clouds + "/corridor_target.ply", s1.io);
      rc::io::writePly(clouds + "/corridor_source.ply", s2.io);
    }
    const PointCloud target = voxelDownsample(s1.cloud, voxel), source = voxelDownsample(s2.cloud, voxel);
    const Eigen::Matrix4d truth = T_r1_r2.matrix();
    Params p;
    p.rejection.max_distance = 0.5;
    p.convergence.max_iterations = 100;
    p.threads = 2;
    p.method = Method::PointToPoint;
    const Result icp = registerClouds(source, target, p);
    p.method = Method::Thermo;
    const Result th = registerClouds(source, target, p);
    const Eigen::Vector3d axis = T_w_r1.linear().transpose() * Eigen::Vector3d::UnitX();  // corridor axis, target frame
    bool icp_deg = false;
    Eigen::Vector3d deg_dir = Eigen::Vector3d::Zero();
    for (const auto& d : icp.degeneracy.directions)
      if (d.is_translation && std::abs(d.translation.dot(axis)) > 0.9) {
        icp_deg = true;
        deg_dir = d.translation;
      }
    if (!icp_deg && !icp.degeneracy.directions.empty()) deg_dir = icp.degeneracy.directions[0].translation;
    const Eigen::Vector3d ti = icp.T_target_source.topRightCorner<3, 1>() * 1000, tt = th.T_target_source.topRightCorner<3, 1>() * 1000;
    const Eigen::Vector3d tr = truth.topRightCorner<3, 1>() * 1000;
    char buf[4096];
    std::snprintf(buf, sizeof buf,
                  "{\n  \"truth_translation_mm\": %s,\n  \"truth_yaw_deg\": %.3f,\n"
                  "  \"icp_translation_mm\": %s,\n  \"icp_yaw_deg\": %.3f,\n  \"icp_error_mm\": %.2f,\n"
                  "  \"icp_rotation_error_deg\": %.3f,\n  \"icp_iterations\": %d,\n"
                  "  \"thermo_translation_mm\": %s,\n  \"thermo_yaw_deg\": %.3f,\n  \"thermo_error_mm\": %.2f,\n"
                  "  \"thermo_yaw_error_deg\": %.3f,\n  \"thermo_rotation_error_deg\": %.3f,\n  \"thermo_iterations\": %d,\n"
                  "  \"thermo_K\": %.6g,\n  \"icp_degenerate\": %s,\n  \"degenerate_direction\": %s,\n"
                  "  \"icp_degeneracy_relative_eigenvalue\": %.3g,\n  \"thermo_degenerate\": %s,\n"
                  "  \"source_points\": %zu,\n  \"target_points\": %zu,\n  \"source_valid_temperatures\": %zu,\n"
                  "  \"voxel_m\": %.3f,\n  \"max_range_m\": %.1f\n}\n",
                  vec(tr).c_str(), 10.0, vec(ti).c_str(), yawDeg(icp.T_target_source), (ti - tr).norm(),
                  rotationErrorDeg(icp.T_target_source, truth), icp.iterations, vec(tt).c_str(), yawDeg(th.T_target_source),
                  (tt - tr).norm(), std::abs(yawDeg(th.T_target_source) - 10.0), rotationErrorDeg(th.T_target_source, truth),
                  th.iterations, th.K, icp_deg ? "true" : "false", vec(deg_dir).c_str(),
                  icp.degeneracy.directions.empty() ? 1.0 : icp.degeneracy.directions[0].relative,
                  th.degeneracy.degenerate ? "true" : "false", source.size(), target.size(), source.validTemperatureCount(), voxel,
                  max_range);
    std::cout << buf;
    std::cerr << "icp degeneracy: " << icp.degeneracy.describe() << "\n";
    if (!out.empty()) {
      std::ofstream o(out);
      o << buf;
      if (!o) throw std::runtime_error("cannot write " + out);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-experiment-corridor: error: %s\n", e.what());
    return 1;
  }
}
