// rc-thermal-coverage: the thermal coverage of a map (rc::fusion::thermalCoverage): the fraction of
// points with a temperature and the fraction of the surface the thermal camera could have seen
// from the path (within range, at most the incidence limit, its pan table's reach) that carries one.
// Prints a JSON object on stdout; tools/rc demo calls it on its map.
#include <rc/cli/args.hpp>
#include <rc/fusion/thermal_coverage.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/geometry/row_major34.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

using namespace rc::fusion;

namespace {

const char* kUsage =
    "usage: rc-thermal-coverage MAP.ply --rig RIG.conf --poses POSES.txt [--max-range M]\n"
    "                           [--incidence-deg D] [--cell M] [--classes OUT.u8]\n"
    "  MAP.ply: x y z and a float 'temperature' (NaN = none), in the map frame.\n"
    "  RIG.conf: the rig file (Rig.Thermal.*: pan table mount, limits, camera field of view).\n"
    "  POSES.txt: the robot's path in the map frame, one pose a line: the 12 numbers of the\n"
    "    3 x 4 matrix T_map_robot, row by row ('#' lines skipped).\n"
    "  --classes: writes one byte per map point: 0 out of the camera's reach, 1 reachable and\n"
    "    with a temperature, 2 reachable without one.\n"
    "  Prints the figures as JSON on stdout.\n";

std::vector<Isometry3d> readPoses(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::vector<Isometry3d> out;
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    rc::geometry::RowMajor34 m;
    for (double& x : m)
      if (!(s >> x)) throw std::runtime_error(path + ":" + std::to_string(ln) + ": needs 12 numbers");
    const Isometry3d T = rc::geometry::fromRowMajor34(m);
    if ((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm() > 1e-4)
      throw std::runtime_error(path + ":" + std::to_string(ln) + ": the rotation is not orthonormal");
    out.push_back(T);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string map_path, rig_path, poses_path, classes_path;
  ThermalCoverageConfig cfg;
  try {
    rc::cli::Args args(argc, argv, kUsage);
    while (args.next()) {
      const std::string& a = args.arg();
      if (a == "--rig") rig_path = args.value();
      else if (a == "--poses") poses_path = args.value();
      else if (a == "--classes") classes_path = args.value();
      else if (a == "--max-range") cfg.max_range_m = args.number();
      else if (a == "--incidence-deg") cfg.max_incidence_rad = args.number() * M_PI / 180;
      else if (a == "--cell") cfg.cell_m = args.number();
      else if (!a.empty() && a[0] == '-') throw std::invalid_argument("unknown option '" + a + "'");
      else if (map_path.empty()) map_path = a;
      else throw std::invalid_argument("more than one map ('" + map_path + "', '" + a + "')");
    }
    if (map_path.empty() || rig_path.empty() || poses_path.empty())
      throw std::invalid_argument("MAP.ply, --rig and --poses are needed");

    auto keys = rc::geometry::PropertiesFile::load(rig_path);
    const auto mount = rc::geometry::readThermalMount(keys);
    rc::fusion::setThermalCamera(cfg, mount);

    const auto cloud = rc::io::readPly(map_path);
    const auto* temp = cloud.find("temperature");
    if (!temp) throw std::runtime_error("'" + map_path + "' has no 'temperature' property");
    std::vector<float> xyz(3 * cloud.size());
    for (size_t i = 0; i < cloud.size(); ++i) {
      xyz[3 * i] = cloud.x[i];
      xyz[3 * i + 1] = cloud.y[i];
      xyz[3 * i + 2] = cloud.z[i];
    }
    std::vector<Isometry3d> views;
    for (const auto& T : readPoses(poses_path)) views.push_back(T * mount.T_robot_pan);
    if (views.empty()) throw std::runtime_error("'" + poses_path + "' holds no pose");
    const auto r = thermalCoverage(xyz, *temp, views, cfg);

    if (!classes_path.empty()) {
      std::ofstream out(classes_path, std::ios::binary);
      out.write(reinterpret_cast<const char*>(r.point_class.data()), std::streamsize(r.point_class.size()));
      if (!out) throw std::runtime_error("cannot write '" + classes_path + "'");
    }
    using rc::io::Json;
    const double deg = 180 / M_PI;
    Json j = Json::object();
    j.set("points", r.points).set("points_with_temperature", r.points_with_temperature);
    j.set("points_fraction", Json::fixed(r.points_fraction(), 4));
    j.set("cells", r.cells).set("cell_m", Json::fixed(cfg.cell_m, 3)).set("seen_cells", r.seen_cells);
    j.set("reachable_cells", r.reachable_cells).set("reachable_seen_cells", r.reachable_seen_cells);
    j.set("reachable_fraction", Json::fixed(r.reachable_fraction(), 4));
    j.set("viewpoints", views.size()).set("viewpoints_used", r.viewpoints_used);
    j.set("max_range_m", Json::fixed(cfg.max_range_m, 2)).set("max_incidence_deg", Json::fixed(cfg.max_incidence_rad * deg, 1));
    j.set("hfov_deg", Json::fixed(cfg.hfov_rad * deg, 2)).set("vfov_deg", Json::fixed(cfg.vfov_rad * deg, 2));
    j.set("tilt_deg", Json::fixed(cfg.tilt_rad * deg, 2));
    j.set("pan_min_deg", Json::fixed(cfg.pan_min_rad * deg, 1)).set("pan_max_deg", Json::fixed(cfg.pan_max_rad * deg, 1));
    std::printf("%s\n", j.dump().c_str());
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rc-thermal-coverage: %s\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-thermal-coverage: %s\n", e.what());
    return 1;
  }
}
