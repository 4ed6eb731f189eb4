// rc-experiment-laser-mount: the laser mount's self-calibration alone (step 0 of
// tools/experiments/common/sim_calibration.hpp: the robot parked in the calibration yard, full
// turns of its rotating table, rc::calibration::selfCalibrateLaserMount), per seed, scored against
// the seed's assembled rig (a diagnostic: the pipeline never sees the truth).
//
//   rc-experiment-laser-mount --root REPO [--rig etc/rigs/rotating.conf] [--seeds A..B | --seed N]...
//                             [--out FILE.json]
//
// Per seed: the chain's shape error (rc::calibration::chainShapeError: the same beams' points by the
// estimated and the true chain after the best rigid alignment, ranges 1..5 m every 0.5 m), RMS and
// worst, before (the nominal chain) and after; the estimated correction (rx, ry, tx, ty) and the
// true one (the true mount error's four observable components, see laser_mount.hpp); the fit's
// residuals and matches. Then the worst seed.
#include "sim_calibration.hpp"

#include <rc/calibration/laser_mount.hpp>
#include <rc/io/json.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace {

namespace ex = rc::experiments;
namespace cal = rc::calibration;
using rc::io::Json;

// The true mount error E = T_joint_laser_true * T_joint_laser_nominal^-1 without its gauge (a
// rotation about the axis and a shift along it, which commute with the table's rotation): E = G * E4,
// E4 = mountCorrection(c, u, v).
Eigen::Vector4d trueCorrection(const rc::geometry::KinematicChain& nominal, const rc::geometry::KinematicChain& truth,
                               const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  const rc::geometry::Isometry3d E = truth.T_joint_laser * nominal.T_joint_laser.inverse();
  Eigen::Matrix3d B;  // joint frame <- (u, v, axis)
  B << u, v, nominal.axis;
  const Eigen::Matrix3d Rb = B.transpose() * E.linear() * B;
  // Rb = Rz(a) Rx(rx) Ry(ry): Euler angles (2, 0, 1).
  const Eigen::Vector3d e = Rb.eulerAngles(2, 0, 1);
  Eigen::Vector3d abc = e;
  // eulerAngles returns the first angle in [0, pi]; the mount error is small: pick the near solution.
  if (std::abs(abc[1]) > M_PI / 2) abc = Eigen::Vector3d(e[0] - M_PI, M_PI - e[1], e[2] - M_PI);
  auto wrap = [](double a) { return std::atan2(std::sin(a), std::cos(a)); };
  const double a = wrap(abc[0]), rx = wrap(abc[1]), ry = wrap(abc[2]);
  const Eigen::Vector3d t = E.translation() - nominal.axis * nominal.axis.dot(E.translation());
  const Eigen::Vector3d t4 = Eigen::AngleAxisd(-a, nominal.axis) * t;
  return Eigen::Vector4d(rx, ry, t4.dot(u), t4.dot(v));
}

std::vector<std::uint64_t> parseSeeds(const std::string& s) {
  std::vector<std::uint64_t> out;
  const auto dots = s.find("..");
  if (dots == std::string::npos) {
    out.push_back(std::stoull(s));
  } else {
    const auto a = std::stoull(s.substr(0, dots)), b = std::stoull(s.substr(dots + 2));
    if (b < a) throw std::invalid_argument("--seeds A..B needs A <= B");
    for (auto k = a; k <= b; ++k) out.push_back(k);
  }
  return out;
}

Json vec4(const Eigen::Vector4d& c) {
  return Json::array({Json::fixed(c[0] * 1e3, 4), Json::fixed(c[1] * 1e3, 4), Json::fixed(c[2] * 1e3, 4),
                      Json::fixed(c[3] * 1e3, 4)});
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string root = ".", rig_file, out;
    std::vector<std::uint64_t> seeds;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
        return argv[++i];
      };
      if (a == "--root") root = value();
      else if (a == "--rig") rig_file = value();
      else if (a == "--seeds" || a == "--seed") {
        const auto s = parseSeeds(value());
        seeds.insert(seeds.end(), s.begin(), s.end());
      } else if (a == "--out") out = value();
      else if (a == "--help" || a == "-h") {
        std::cout << "usage: rc-experiment-laser-mount --root REPO [--rig FILE] [--seeds A..B | --seed N]... [--out FILE.json]\n";
        return 0;
      } else throw std::invalid_argument("unknown option '" + a + "'");
    }
    if (seeds.empty()) seeds = parseSeeds("1..10");
    if (rig_file.empty()) rig_file = root + "/etc/rigs/rotating.conf";
    const ex::SimRig nominal = ex::nominalRig(rig_file);
    ex::SimCalibrationConfig cc;
    cc.scene_file = root + "/etc/scenes/calib-board.scene";
    Json per = Json::array();
    double worst_rms = 0, worst_max = 0;
    std::uint64_t worst_seed = 0;
    for (const auto seed : seeds) {
      const ex::RigTruth truth = ex::assembleRig(nominal, seed);
      const auto before = cal::chainShapeError(nominal.chain, truth.rig.chain, 0.5);
      const auto r = ex::selfCalibrateSimulatedLaserMount(nominal, truth, seed, cc);
      const auto after = cal::chainShapeError(r.chain, truth.rig.chain, 0.5);
      const Eigen::Vector4d c_true = trueCorrection(nominal.chain, truth.rig.chain, r.u_joint, r.v_joint);
      Json j = Json::object();
      j.set("seed", seed)
          .set("shape_rms_mm_before", Json::fixed(before.rms_m * 1e3, 3))
          .set("shape_max_mm_before", Json::fixed(before.max_m * 1e3, 3))
          .set("shape_rms_mm", Json::fixed(after.rms_m * 1e3, 3))
          .set("shape_max_mm", Json::fixed(after.max_m * 1e3, 3))
          .set("correction_mrad_mm", vec4(r.correction))
          .set("true_correction_mrad_mm", vec4(c_true))
          .set("sigma_mrad_mm", vec4(r.sigma))
          .set("beam_elevation_mrad", Json::fixed(r.beam_elevation_rad * 1e3, 4))
          .set("beam_elevation_sigma_mrad", Json::fixed(r.beam_elevation_sigma_rad * 1e3, 4))
          .set("rms_before_mm", Json::fixed(r.rms_before_m * 1e3, 3))
          .set("rms_after_mm", Json::fixed(r.rms_after_m * 1e3, 3))
          .set("matches", r.matches)
          .set("iterations", r.iterations);
      std::cerr << "seed " << seed << ": shape rms " << after.rms_m * 1e3 << " mm, max " << after.max_m * 1e3
                << " mm (nominal " << before.rms_m * 1e3 << " / " << before.max_m * 1e3 << "); est "
                << (r.correction.head<2>() * 1e3).transpose() << " mrad " << (r.correction.tail<2>() * 1e3).transpose()
                << " mm, true " << (c_true.head<2>() * 1e3).transpose() << " mrad " << (c_true.tail<2>() * 1e3).transpose()
                << " mm; cone " << r.beam_elevation_rad * 1e3 << " mrad; rms " << r.rms_before_m * 1e3 << " -> " << r.rms_after_m * 1e3 << " mm, " << r.matches
                << " matches, " << r.iterations << " it\n";
      if (after.max_m > worst_max) worst_max = after.max_m, worst_seed = seed;
      worst_rms = std::max(worst_rms, after.rms_m);
      per.push(std::move(j));
    }
    Json j = Json::object();
    j.set("rig_file", rig_file).set("per_seed", std::move(per));
    j.set("worst_shape_rms_mm", Json::fixed(worst_rms * 1e3, 3))
        .set("worst_shape_max_mm", Json::fixed(worst_max * 1e3, 3))
        .set("worst_seed", worst_seed);
    if (!out.empty()) rc::io::writeJsonFile(out, j);
    else std::cout << j.dump() << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rc-experiment-laser-mount: " << e.what() << "\n";
    return 1;
  }
}
