// rc-register SOURCE TARGET [options]: registers two clouds (PLY or PCD) and prints T_target_source,
// convergence, fitness, RMSE, time and the degeneracy report. See docs/registration.md.
#include <rc/io/pcd.hpp>
#include <rc/registration/registration.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

namespace {

// rc-register's settings without options: the library's defaults (rc::reg::Params{}).
rc::reg::Params cliDefaults() { return rc::reg::Params{}; }

std::string num(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}

const char* kernelName(rc::reg::Kernel k) {
  switch (k) {
    case rc::reg::Kernel::None: return "none";
    case rc::reg::Kernel::Huber: return "huber";
    case rc::reg::Kernel::Tukey: return "tukey";
    case rc::reg::Kernel::Cauchy: return "cauchy";
  }
  return "?";
}

// The help. Every default in it is read from the code that applies it: Params{} and AutoVoxel{},
// and the method rules of registration.hpp (usesPlaneMetric, defaultGateFloor,
// adaptiveKernelScale, normalNeighbours), evaluated for each method.
std::string usage() {
  using namespace rc::reg;
  const Params d = cliDefaults();
  const AutoVoxel v;
  auto with = [&](Method m) {
    Params p = d;
    p.method = m;
    return p;
  };
  // Which methods follow the plane-metric rules, and which the others.
  std::vector<std::string> plane_v, other_v;
  for (Method m : {Method::PointToPlane, Method::Gicp, Method::PointToPoint, Method::Thermo})
    (usesPlaneMetric(with(m)) ? plane_v : other_v).push_back(methodName(m));
  auto join = [](const std::vector<std::string>& v) {
    std::string out;
    for (size_t i = 0; i < v.size(); ++i) out += (i == 0 ? "" : i + 1 == v.size() ? " and " : ", ") + v[i];
    return out;
  };
  const std::string plane = join(plane_v), other = join(other_v);
  const double g = d.rejection.max_distance;
  // The kernel's adaptive scale as a fraction of the gate, for each group.
  auto fraction = [&](Method m) {
    const double f = adaptiveKernelScale(with(m), 1.0);
    if (f == 1.0) return std::string("the current gate");
    const double n = std::round(1 / f);
    return std::abs(n * f - 1) < 1e-9 ? "the current gate / " + num(n) : "the current gate x " + num(f);
  };
  std::ostringstream o;
  o << "usage: rc-register SOURCE TARGET [--method p2p|p2plane|gicp|thermo] [--voxel M] [--max-distance M]\n"
       "                   [--min-distance M] [--fixed-gate] [--init 4x4-file] [--json FILE] [--threads N]\n"
       "                   [--max-iterations N] [--kernel none|huber|tukey|cauchy[:SCALE]] [--trim F]\n"
       "                   [--temperature-from-intensity] [--K K] [--k-scale S] [--gradient-weight W]\n"
       "                   [--point-weight W] [--gicp-k K] [--normal-k K] [--eps E] [--quiet]\n"
       "  SOURCE, TARGET   .ply or .pcd clouds; temperature from a 'temperature' property (or from\n"
       "                   'intensity' with --temperature-from-intensity)\n"
    << "  --method M       " << methodName(d.method)
    << " (default), gicp (plane-to-plane, Segal et al.), p2p, thermo\n"
    << "  --voxel M        voxel down-sampling of both clouds before registration (0: none). Default, from\n"
       "                   the data: none if the larger cloud has at most "
    << v.max_points << " points, else the smallest\n"
    << "                   " << num(v.voxel_min_m) << " m x 2^(k/4) (k = 0, 1, ...; at most " << num(v.voxel_max_m)
    << " m) that leaves it at most " << v.max_points << " points\n"
    << "  --max-distance M the first correspondence gate (3-D distance), the largest initial error\n"
       "                   expected (default "
    << num(g) << " m). After each iteration the gate becomes\n"
    << "                   min(gate, max(floor, " << num(d.rejection.sigma_factor)
    << " x 1.4826 x median pair distance)): it never grows\n"
    << "  --min-distance M the adaptive gate's floor (default: " << num(kGateFloorSpacings)
    << " x the target's median point spacing,\n"
    << "                   for " << plane << " at least " << num(kPlaneMetricGateFloorM)
    << " m; never above --max-distance";
  if (defaultGateFloor(with(Method::PointToPlane), 0.0) >= g)
    o << ": with the default\n                   first gate of " << num(g) << " m the gate of " << plane << " stays "
      << num(g) << " m)\n";
  else
    o << ")\n";
  o << "  --fixed-gate     keep --max-distance as a fixed gate (no adaptation)\n"
    << "  --kernel K[:S]   robust kernel on the residuals: none, huber, tukey, cauchy (default "
    << kernelName(d.kernel.type) << ");\n"
    << "                   scale S in m, default adaptive: " << fraction(Method::PointToPlane) << " for " << plane
    << ",\n                   " << fraction(Method::PointToPoint) << " for " << other << "\n"
    << "  --trim F         drop this fraction of the worst pairs (0..0.9; default " << num(d.rejection.trim_fraction)
    << ")\n"
    << "  --max-iterations N  at most N iterations (default " << d.convergence.max_iterations << ")\n"
    << "  --eps E          stop when the update is below E m and E rad (default " << num(d.convergence.translation_eps)
    << " m, " << num(d.convergence.rotation_eps) << " rad)\n"
    << "  --gicp-k K       neighbours for the GICP covariances (>= 3; default " << d.gicp.k << ")\n"
    << "  --normal-k K     neighbours for the normals (default: " << normalNeighbours(with(Method::PointToPlane))
    << " for p2plane and gicp (--gicp-k),\n"
    << "                   " << normalNeighbours(with(Method::PointToPoint)) << " for p2p and thermo)\n"
    << "  --K K            thermo: K in m^2/degC^2 (default " << num(d.thermo.K) << ": from the data)\n"
    << "  --k-scale S      thermo: multiplies the data-chosen K (default " << num(d.thermo.k_scale) << ")\n"
    << "  --gradient-weight W  thermo: weight of the temperature-gradient term (default "
    << num(d.thermo.gradient_weight) << "; 0: off)\n"
    << "  --point-weight W thermo: point-to-point term along degenerate directions (default "
    << num(d.thermo.point_weight) << ")\n"
    << "  --init FILE      initial T_target_source: 16 numbers (row-major 4x4) or 12 (3x4); default identity\n"
       "  --json FILE      also write the result as JSON (T_target_source as 16 row-major numbers)\n"
       "  --threads N      worker threads (1..256; default "
    << d.threads << ")\n"
    << "  --quiet          leave out the clouds' and the method's lines\n"
    << "Pairs whose normals differ by more than " << num(std::round(d.rejection.max_normal_angle_rad * 180 / M_PI))
    << " deg are dropped (when the source cloud has normals).\n";
  return o.str();
}

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double number(const std::string& opt, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (!*v || *end || !std::isfinite(x)) throw Usage(opt + " needs a number, got '" + v + "'");
  return x;
}

Eigen::Matrix4d readInit(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open init file '" + path + "': " + std::strerror(errno));
  std::vector<double> v;
  for (std::string tok; in >> tok;) {
    if (tok[0] == '#') {
      std::getline(in, tok);
      continue;
    }
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (*end || !std::isfinite(x)) throw std::runtime_error("init file '" + path + "': '" + tok + "' is not a number");
    v.push_back(x);
  }
  if (v.size() != 16 && v.size() != 12)
    throw std::runtime_error("init file '" + path + "' must hold 16 (4x4) or 12 (3x4) numbers, has " + std::to_string(v.size()));
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < int(v.size()) / 4; ++i)
    for (int j = 0; j < 4; ++j) T(i, j) = v[size_t(i * 4 + j)];
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
    throw std::runtime_error("init file '" + path + "': the rotation part is not a rotation");
  return T;
}

rc::reg::PointCloud load(const std::string& path, const rc::reg::ImportOptions& o, const char* what) {
  rc::reg::PointCloud pc = rc::reg::fromIoCloud(rc::io::readCloud(path), o);
  if (pc.empty()) throw std::runtime_error(std::string(what) + " '" + path + "' has no (finite) points");
  return pc;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace rc::reg;
  std::vector<std::string> pos;
  Params p = cliDefaults();
  double voxel = -1;
  std::string init_file, json_file;
  bool quiet = false;
  ImportOptions io;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto val = [&]() -> const char* {
        if (i + 1 >= argc) throw Usage(a + " needs a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        std::cout << usage();
        return 0;
      } else if (a == "--method") p.method = methodFromName(val());
      else if (a == "--voxel") voxel = number(a, val());
      else if (a == "--max-distance") p.rejection.max_distance = number(a, val());
      else if (a == "--min-distance") p.rejection.min_distance = number(a, val());
      else if (a == "--fixed-gate") p.rejection.adaptive = false;
      else if (a == "--gicp-k") p.gicp.k = int(number(a, val()));
      else if (a == "--normal-k") p.normal_k = int(number(a, val()));
      else if (a == "--init") init_file = val();
      else if (a == "--json") json_file = val();
      else if (a == "--threads") p.threads = int(number(a, val()));
      else if (a == "--max-iterations") p.convergence.max_iterations = int(number(a, val()));
      else if (a == "--trim") p.rejection.trim_fraction = number(a, val());
      else if (a == "--K") p.thermo.K = number(a, val());
      else if (a == "--k-scale") p.thermo.k_scale = number(a, val());
      else if (a == "--gradient-weight") p.thermo.gradient_weight = number(a, val());
      else if (a == "--point-weight") p.thermo.point_weight = number(a, val());
      else if (a == "--eps") p.convergence.translation_eps = p.convergence.rotation_eps = number(a, val());
      else if (a == "--temperature-from-intensity") io.temperature_from_intensity = true;
      else if (a == "--quiet") quiet = true;
      else if (a == "--kernel") {
        std::string k = val();
        p.kernel.scale = 0;  // adaptive unless given
        const size_t colon = k.find(':');
        if (colon != std::string::npos) p.kernel.scale = number("--kernel scale", k.substr(colon + 1).c_str()), k = k.substr(0, colon);
        if (k == "none") p.kernel.type = Kernel::None;
        else if (k == "huber") p.kernel.type = Kernel::Huber;
        else if (k == "tukey") p.kernel.type = Kernel::Tukey;
        else if (k == "cauchy") p.kernel.type = Kernel::Cauchy;
        else throw Usage("unknown kernel '" + k + "'");
      } else if (!a.empty() && a[0] == '-') throw Usage("unknown option " + a);
      else pos.push_back(a);
    }
    if (pos.size() != 2) throw Usage("need SOURCE and TARGET");
    if (p.threads < 1 || p.threads > 256) throw Usage("--threads must be in 1..256");
    if (!(p.rejection.max_distance > 0)) throw Usage("--max-distance must be > 0");
    if (p.convergence.max_iterations < 1) throw Usage("--max-iterations must be >= 1");
    if (p.rejection.min_distance < 0) throw Usage("--min-distance must be >= 0");
    if (p.gicp.k < 3) throw Usage("--gicp-k must be >= 3");
  } catch (const Usage& e) {
    std::fprintf(stderr, "rc-register: %s\n%s", e.what(), usage().c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-register: %s\n", e.what());
    return 2;
  }
  try {
    const auto t0 = std::chrono::steady_clock::now();
    PointCloud src = load(pos[0], io, "source"), tgt = load(pos[1], io, "target");
    const Eigen::Matrix4d init = init_file.empty() ? Eigen::Matrix4d::Identity() : readInit(init_file);
    const double t_load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const size_t n_src = src.size(), n_tgt = tgt.size();
    if (voxel < 0) voxel = chooseVoxel(n_src > n_tgt ? src : tgt);  // from the data (0: small enough as it is)
    if (voxel > 0) {
      src = voxelDownsample(src, voxel);
      tgt = voxelDownsample(tgt, voxel);
    }
    if (src.size() < 6 || tgt.size() < 6) throw std::runtime_error("fewer than 6 points left after down-sampling; use a smaller --voxel");
    if (p.method == Method::Thermo && (src.validTemperatureCount() == 0 || tgt.validTemperatureCount() == 0))
      std::fprintf(stderr, "rc-register: warning: %s has no valid temperatures; thermo runs as geometry only%s\n",
                   src.validTemperatureCount() == 0 ? "the source" : "the target",
                   io.temperature_from_intensity ? "" : " (--temperature-from-intensity uses 'intensity')");
    p.threads = std::max(1, p.threads);
    const Result r = registerClouds(src, tgt, p, init);
    if (!quiet) {
      std::printf("source %s: %zu points (%zu after voxel %.3g m), %zu valid temperatures\n", pos[0].c_str(), n_src, src.size(), voxel,
                  src.validTemperatureCount());
      std::printf("target %s: %zu points (%zu after voxel %.3g m), %zu valid temperatures\n", pos[1].c_str(), n_tgt, tgt.size(), voxel,
                  tgt.validTemperatureCount());
      std::printf("method %s, correspondence gate %.3g m%s, %d thread(s)%s\n", methodName(p.method).c_str(), p.rejection.max_distance,
                  p.rejection.adaptive ? (" -> " + std::to_string(r.final_gate_m) + " m (adaptive)").c_str() : " (fixed)", p.threads,
                  p.method == Method::Thermo ? (", K " + std::to_string(r.K) + " m^2/degC^2").c_str() : "");
    }
    std::printf("T_target_source =\n");
    for (int i = 0; i < 4; ++i)
      std::printf("  %12.8f %12.8f %12.8f %12.8f\n", r.T_target_source(i, 0), r.T_target_source(i, 1), r.T_target_source(i, 2), r.T_target_source(i, 3));
    std::printf("converged %s (%s), iterations %d\n", r.converged ? "yes" : "no", r.stop_reason.c_str(), r.iterations);
    std::printf("fitness %.4f (%zu inliers), inlier RMSE %.5f m\n", r.fitness, r.inliers, r.inlier_rmse);
    std::printf("time %.3f s (registration), %.3f s (reading)\n", r.seconds, t_load);
    std::printf("degeneracy: %s\n", r.degeneracy.describe().c_str());
    if (!json_file.empty()) {
      rc::io::writeJsonFile(json_file, toJson(r, methodName(p.method)));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-register: error: %s\n", e.what());
    return 1;
  }
}
