// rc-pan-coverage: the fast coverage-only estimate of a scanning plan on a generated building
// (pan_plan_coverage.hpp; docs/thermal-coverage.md, "A fast estimate").
// Usage: rc-pan-coverage --root REPO (--seed N | --scene FILE --path FILE) [--rig FILE]
//          [--drive-speed V] [--turn-rate W]
//          [--pan track|swing] [--beam-step K (2)] [--fallback S (2.5)] [--view-wait S]
//          [--classes OUT.bin] [--out FILE.json]
//   --seed N: rc::sim::generateBuilding(seed N) with the generator's path (BuildingConfig);
//   --view-wait S: BuildingConfig::view_wait_s for it;
//        rc-pan-coverage --map DUMP [--out FILE.json]   (a victims run's --coverage-dump: the measure
//          and the diagnosis on its map)
//   --diagnose S: the reachable voxels seen / not seen by height, path distance, azimuth, normal,
//          and whether a frame within S s of their chunk saw them;
//   --classes: per voxel 4 floats x y z class (0 out of reach, 1 reachable and seen, 2 not seen).
#include "pan_plan_coverage.hpp"

#include <rc/io/json.hpp>
#include <rc/simulation/actuator.hpp>
#include <rc/simulation/building_generator.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <array>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <sys/resource.h>
#include <unistd.h>

namespace {

// The reachable voxels, seen and not, by height, by distance from the path, by azimuth from the
// nearest path pose's heading, and (not seen) whether a frame within the diagnosis margin saw them.
struct Diagnosable {
  const std::vector<float>& xyz;
  const std::vector<std::uint8_t>& point_class;
  const std::vector<Eigen::Isometry3d>& path;
  const std::vector<std::uint8_t>* late;     // may be null
  const std::vector<std::uint8_t>* normals;  // may be null
};

rc::io::Json diagnose(const Diagnosable& e) {
  std::vector<Eigen::Vector3d> poses;  // x, y, yaw, 0.2 m apart
  for (const auto& T : e.path) {
    const Eigen::Vector3d q(T.translation().x(), T.translation().y(), std::atan2(T.linear()(1, 0), T.linear()(0, 0)));
    if (poses.empty() || (poses.back().head<2>() - q.head<2>()).norm() > 0.2 ||
        std::fabs(std::remainder(poses.back().z() - q.z(), 2 * M_PI)) > 0.3)
      poses.push_back(q);
  }
  const std::vector<double> z_edges = {0.0, 0.15, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.7, 9};
  const std::vector<double> d_edges = {0.0, 0.75, 1.25, 2.0, 3.0, 4.0, 6.0, 99};
  const std::vector<double> az_edges = {0, 30, 60, 90, 120, 150, 181};
  std::vector<std::array<long, 3>> by_z(z_edges.size() - 1), by_d(d_edges.size() - 1), by_az(az_edges.size() - 1);
  long late = 0, unseen = 0;
  std::array<std::array<long, 3>, 4> by_normal{};  // 0 none, 1 up/down, 2 standing, 3 both
  auto bin = [](const std::vector<double>& edges, double v) {
    for (size_t i = 0; i + 1 < edges.size(); ++i)
      if (v < edges[i + 1]) return i;
    return edges.size() - 2;
  };
  for (size_t i = 0; i < e.point_class.size(); ++i) {
    const int c = e.point_class[i];
    if (c == 0) continue;
    const Eigen::Vector3d p(e.xyz[3 * i], e.xyz[3 * i + 1], e.xyz[3 * i + 2]);
    double best = 1e9, az = 0;
    for (const auto& q : poses) {
      const double d = (p.head<2>() - q.head<2>()).norm();
      if (d < best) {
        best = d;
        az = std::fabs(std::remainder(std::atan2(p.y() - q.y(), p.x() - q.x()) - q.z(), 2 * M_PI)) * 180 / M_PI;
      }
    }
    const int k = c == 1 ? 1 : 2;
    ++by_z[bin(z_edges, p.z())][k];
    ++by_d[bin(d_edges, best)][k];
    ++by_az[bin(az_edges, az)][k];
    if (e.normals) ++by_normal[(*e.normals)[i] & 3][k];
    if (c == 2) {
      ++unseen;
      if (e.late) late += (*e.late)[i];
    }
  }
  auto table = [](const std::vector<double>& edges, const std::vector<std::array<long, 3>>& h) {
    rc::io::Json t = rc::io::Json::array();
    for (size_t i = 0; i < h.size(); ++i) {
      const long n = h[i][1] + h[i][2];
      t.push(rc::io::Json::object().set("from", edges[i]).set("to", edges[i + 1]).set("seen", h[i][1]).set("not_seen", h[i][2])
                 .set("fraction_seen", n ? rc::io::Json(double(h[i][1]) / double(n)) : rc::io::Json(nullptr)));
    }
    return t;
  };
  return rc::io::Json::object().set("by_height_m", table(z_edges, by_z)).set("by_path_distance_m", table(d_edges, by_d))
      .set("by_azimuth_deg", table(az_edges, by_az))
      .set("by_normal", rc::io::Json::object().set("up_or_down", rc::io::Json::array().push(by_normal[1][1]).push(by_normal[1][2]))
                            .set("standing", rc::io::Json::array().push(by_normal[2][1]).push(by_normal[2][2]))
                            .set("both", rc::io::Json::array().push(by_normal[3][1]).push(by_normal[3][2]))
                            .set("neither", rc::io::Json::array().push(by_normal[0][1]).push(by_normal[0][2]))).set("not_seen_voxels", unseen).set("not_seen_but_in_a_frame_within_margin", late);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::map<std::string, std::string> a;
    for (int i = 1; i + 1 < argc; i += 2) a[argv[i]] = argv[i + 1];
    if (argc % 2 == 0) throw std::invalid_argument("options come in pairs: --key value");
    auto get = [&](const std::string& k, const std::string& d) { return a.count(k) ? a.at(k) : d; };
    const std::set<std::string> known = {"--root", "--seed", "--scene", "--path", "--rig", "--pan", "--beam-step",
                                         "--map", "--max-s", "--sweep-margin", "--fallback", "--view-wait", "--drive-speed", "--turn-rate", "--classes", "--out", "--diagnose"};
    for (const auto& kv : a)
      if (!known.count(kv.first)) throw std::invalid_argument("unknown option " + kv.first);
    const std::string root = get("--root", ".");
    if (a.count("--map")) {
      // The victims experiment's --coverage-dump: the measure and its diagnosis on a real map.
      std::ifstream in(a.at("--map"), std::ios::binary);
      uint64_t n = 0, nv = 0;
      if (!in.read(reinterpret_cast<char*>(&n), sizeof n)) throw std::runtime_error("cannot read " + a.at("--map"));
      std::vector<float> xyz(3 * n), t(n);
      in.read(reinterpret_cast<char*>(xyz.data()), std::streamsize(xyz.size() * sizeof(float)));
      in.read(reinterpret_cast<char*>(t.data()), std::streamsize(t.size() * sizeof(float)));
      in.read(reinterpret_cast<char*>(&nv), sizeof nv);
      std::vector<Eigen::Isometry3d> views(nv);
      for (auto& T : views) in.read(reinterpret_cast<char*>(T.matrix().data()), 16 * sizeof(double));
      if (!in) throw std::runtime_error(a.at("--map") + ": truncated");
      auto keys = rc::geometry::PropertiesFile::load(get("--rig", root + "/etc/rigs/rotating.conf"));
      rc::fusion::ThermalCoverageConfig ccfg;
      rc::fusion::setThermalCamera(ccfg, rc::geometry::readThermalMount(keys));
      const auto r = rc::fusion::thermalCoverage(xyz, t, views, ccfg);
      if (a.count("--classes")) {
        std::ofstream o(a.at("--classes"), std::ios::binary);
        for (size_t i = 0; i < t.size(); ++i) {
          const float q[4] = {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], float(r.point_class[i])};
          o.write(reinterpret_cast<const char*>(q), sizeof q);
        }
      }
      rc::io::Json j = rc::io::Json::object();
      j.set("points", r.points).set("points_with_temperature", r.points_with_temperature).set("reachable_cells", r.reachable_cells)
          .set("cells", r.cells).set("reachable_surface_seen", r.reachable_fraction())
          .set("diagnosis", diagnose({xyz, r.point_class, views, nullptr, nullptr}));
      if (a.count("--out")) rc::io::writeJsonFile(a.at("--out"), j);
      std::cout << j.dump() << "\n";
      return 0;
    }
    const std::string rig_file = get("--rig", root + "/etc/rigs/rotating.conf");
    std::string scene_file = get("--scene", ""), path_text;
    double area = NAN;
    std::filesystem::path tmp_dir;  // a generated building's scene file, removed at the end
    struct Remove {
      std::filesystem::path& dir;
      ~Remove() {
        std::error_code ec;
        if (!dir.empty()) std::filesystem::remove_all(dir, ec);
      }
    } remove_tmp{tmp_dir};
    if (a.count("--seed")) {
      rc::sim::BuildingConfig bc;
      bc.seed = std::stoull(a.at("--seed"));
      bc.view_wait_s = std::stod(get("--view-wait", std::to_string(bc.view_wait_s)));
      bc.drive_speed_m_s = std::stod(get("--drive-speed", std::to_string(bc.drive_speed_m_s)));
      bc.turn_rate_rad_s = std::stod(get("--turn-rate", std::to_string(bc.turn_rate_rad_s)));
      const std::string name = "building-" + a.at("--seed");
      const auto b = rc::sim::generateBuilding(bc, name);
      const auto dir = std::filesystem::temp_directory_path() / ("rc-pan-coverage-" + std::to_string(::getpid()));
      std::filesystem::create_directories(dir);
      tmp_dir = dir;
      scene_file = (dir / (name + ".scene")).string();
      std::ofstream(scene_file) << b.scene_text;
      path_text = b.path_text;
      area = b.floor_area_m2;
    } else {
      if (scene_file.empty() || !a.count("--path")) throw std::invalid_argument("--seed N or --scene FILE --path FILE is required");
      std::ifstream in(a.at("--path"));
      if (!in) throw std::runtime_error("cannot read " + a.at("--path"));
      std::stringstream ss;
      ss << in.rdbuf();
      path_text = ss.str();
    }
    rc::experiments::CoverageEstimateConfig cfg;
    cfg.beam_step = std::stoi(get("--beam-step", "2"));
    cfg.fallback_margin_s = std::stod(get("--fallback", "2.5"));
    cfg.late_margin_s = std::stod(get("--diagnose", "0"));
    cfg.max_s = std::stod(get("--max-s", "1e9"));
    cfg.sweep_frames_margin_s = std::stod(get("--sweep-margin", "0.5"));
    auto keys = rc::geometry::PropertiesFile::load(rig_file);
    const auto table = rc::geometry::readRig(keys).actuator;
    const auto th = rc::geometry::readThermalMount(keys);
    const std::int64_t t0_us = 1'000'000;
    const std::string pan = get("--pan", "track");
    std::function<double(std::int64_t)> pan_at;
    rc::io::Json plan = rc::io::Json::object();
    if (pan == "track") {
      const auto p = rc::experiments::trackingPan(th, table.max_accel_rad_s2, M_PI / cfg.table_speed_rad_s);
      pan_at = rc::experiments::trackingPanActuator(p, th, t0_us);
      plan.set("mode", "track").set("speed_rad_s", p.speed_rad_s).set("delay_s", p.delay_s);
    } else if (pan == "swing") {
      auto servo = std::make_shared<rc::sim::ActuatorModel>([&] {
        rc::sim::ActuatorConfig ac = rc::sim::ActuatorConfig::nodding();
        ac.min_angle_rad = th.pan_min_rad;
        ac.max_angle_rad = th.pan_max_rad;
        ac.max_speed_rad_s = th.pan_max_speed_rad_s;
        ac.max_accel_rad_s2 = th.pan_max_accel_rad_s2;
        ac.encoder_resolution_rad = 0;
        return ac;
      }());
      servo->sweep(t0_us, -1.2, 1.2, 1.0);
      pan_at = [servo](std::int64_t t) { return servo->angleAt(t); };
      plan.set("mode", "swing");
    } else {
      throw std::invalid_argument("--pan must be track or swing");
    }
    const auto w0 = std::chrono::steady_clock::now();
    const auto e = rc::experiments::estimateCoverage(scene_file, path_text, rig_file, pan_at, t0_us, cfg);
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double cpu = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec) + double(ru.ru_stime.tv_sec) +
                       1e-6 * double(ru.ru_stime.tv_usec);
    if (a.count("--classes")) {
      std::ofstream o(a.at("--classes"), std::ios::binary);
      for (size_t i = 0; i < e.voxel_t.size(); ++i) {
        const float q[4] = {e.voxel_xyz[3 * i], e.voxel_xyz[3 * i + 1], e.voxel_xyz[3 * i + 2], float(e.coverage.point_class[i])};
        o.write(reinterpret_cast<const char*>(q), sizeof q);
      }
    }
    rc::io::Json j = rc::io::Json::object();
    j.set("seed", a.count("--seed") ? rc::io::Json(std::stod(a.at("--seed"))) : rc::io::Json(nullptr))
        .set("floor_area_m2", std::isfinite(area) ? rc::io::Json(area) : rc::io::Json(nullptr))
        .set("pan", plan).set("beam_step", cfg.beam_step).set("fallback_s", cfg.fallback_margin_s)
        .set("sweep_frames_margin_s", cfg.sweep_frames_margin_s)
        .set("simulated_s", e.simulated_s).set("sweeps", e.sweeps).set("keyframes", e.keyframes)
        .set("points", e.points).set("points_with_temperature", e.points_with_t).set("points_fallback", e.points_fallback)
        .set("voxels", e.voxel_t.size())
        .set("voxels_with_temperature", e.coverage.points_with_temperature)
        .set("reachable_cells", e.coverage.reachable_cells).set("cells", e.coverage.cells)
        .set("reachable_surface_seen", e.coverage.reachable_fraction())
        .set("cpu_s", cpu)
        .set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count());
    if (cfg.late_margin_s > 0)
      j.set("diagnosis", diagnose({e.voxel_xyz, e.coverage.point_class, e.path, &e.voxel_late, &e.voxel_normals}));
    if (a.count("--out")) rc::io::writeJsonFile(a.at("--out"), j);
    std::cout << j.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-pan-coverage: " << e.what() << "\n";
    return 1;
  }
}
