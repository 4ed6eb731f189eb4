// rc-experiment-rig: the simulated rig of a seed as assembled (sim_rig.hpp) and as the project's
// calibration estimates it from simulated board captures (sim_calibration.hpp), with the
// estimate's errors against the truth. What the fusion experiments run per seed, on its own:
//
//   rc-experiment-rig --root REPO [--rig etc/rigs/rotating.conf] [--seed N] [--no-rgb] [--out FILE.json]
//                     [--diag-exact-chain]   (the laser's chain and head as drawn: what their error costs)
//                     [--diag-true-thermal-lens] (the pan step with the true thermal lens: what its error costs)
//                     [--thermal-views N] [--pan-bundle-points N] [--pan-prior TILT_RAD SHIFT_M]
//                     [--pan-outline 0|1] [--pan-outline-sigma M RAD] (the laser outlines in the pan bundle)
//                     [--pan-reading-error 0|1] (the pan readings' quantisation marginalised per view)
//                     [--pan-edge-intensity 0|1] (step 4's laser outlines with detectBoardInSweep's
//                                            edges from the intensities off / on; default off)
//                     [--thermal-corners model|subpix] (the thermal corners' sub-pixel step: the X-corner
//                                            model after cornerSubPix, the default, or cornerSubPix alone)
//                     [--pan-directions FROM TO STEP] [--pan-leans-per-direction N] (step 4's capture plan,
//                                            deg in the pan base frame; default -70 70 10, 2)
//                     [--rig-only]           (the figures only, not the three rigs)
//   RC_PAN_DEBUG=1: one line per pan placement on stderr (lean, height, views found, or why none)
#include "sim_calibration.hpp"

#include <rc/cli/args.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/io/json.hpp>

#include <cmath>
#include <iostream>
#include <string>

namespace {

rc::io::Json poseJson(const rc::geometry::Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  return rc::io::Json(std::vector<double>(v.begin(), v.end()));
}

rc::io::Json lensJson(const rc::geometry::CameraModel& m) {
  return rc::io::Json::object()
      .set("fx", m.fx).set("fy", m.fy).set("cx", m.cx).set("cy", m.cy)
      .set("k1", m.k1).set("k2", m.k2).set("p1", m.p1).set("p2", m.p2).set("k3", m.k3);
}

rc::io::Json rigJson(const rc::experiments::SimRig& r) {
  return rc::io::Json::object()
      .set("T_robot_head_xyzrpy", poseJson(r.T_robot_head))
      .set("T_robot_rgb_xyzrpy", poseJson(r.T_robot_rgb))
      .set("T_robot_pan_xyzrpy", poseJson(r.T_robot_pan))
      .set("T_pan_thermal_xyzrpy", poseJson(r.T_pan_thermal))
      .set("rgb", lensJson(r.rgb_model))
      .set("thermal", lensJson(r.thermal_model));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string root = ".", rig_file, out;
    std::uint64_t seed = 1;
    bool rgb = true;
    bool exact_chain = false;  // diagnostic: the laser's chain and head as drawn (no assembly error there)
    bool true_lens = false;    // diagnostic: the pan step with the true thermal lens
    bool rig_only = false;     // print the error figures only, not the rigs
    int bundle_points = -1;    // --pan-bundle-points N (SimCalibrationConfig::pan_bundle_points)
    int thermal_views = -1;    // --thermal-views N (SimCalibrationConfig::thermal_views)
    int pan_outline = -1;      // --pan-outline 0|1 (SimCalibrationConfig::pan_outline)
    int pan_reading_error = -1;  // --pan-reading-error 0|1 (SimCalibrationConfig::pan_reading_error)
    int edge_intensity = -1;     // --pan-edge-intensity 0|1 (SimCalibrationConfig::pan_edge_from_intensity)
    int corner_model = -1;
    double dir_from = NAN, dir_to = NAN, dir_step = NAN;  // --pan-directions
    int leans_per_direction = -1;                        // --pan-leans-per-direction     // --thermal-corners model|subpix (SimCalibrationConfig::thermal_corner_model)
    double outline_sigma_m = -1, outline_sigma_rad = -1;  // --pan-outline-sigma M RAD
    double prior_tilt = -1, prior_shift = -1;  // --pan-prior TILT_RAD SHIFT_M (0 0: none; default SimCalibrationConfig's)
    static const char* const kUsage =
        "usage: rc-experiment-rig --root REPO [--rig etc/rigs/rotating.conf] [--seed N] [--no-rgb] [--out FILE.json]\n"
        "         [--diag-exact-chain] [--diag-true-thermal-lens] [--thermal-views N] [--pan-bundle-points N]\n"
        "         [--pan-prior TILT_RAD SHIFT_M] [--pan-outline 0|1] [--pan-outline-sigma M RAD] [--pan-reading-error 0|1]\n"
        "         [--pan-edge-intensity 0|1]\n"
        "         [--thermal-corners model|subpix] [--pan-directions FROM TO STEP] [--pan-leans-per-direction N]\n"
        "         [--rig-only] | --diag-pan-dump FILE\n"
        "The simulated rig of a seed as assembled and as the project's calibration estimates it, with the\n"
        "estimate's errors against the truth (the header of calibrate_rig.cpp says what each option does).\n";
    rc::cli::Args args(argc, argv, kUsage);
    while (args.next()) {
      const std::string& a = args.arg();
      auto value = [&] { return args.value(); };
      if (a == "--root") root = value();
      else if (a == "--rig") rig_file = value();
      else if (a == "--seed") seed = std::stoull(value());
      else if (a == "--out") out = value();
      else if (a == "--no-rgb") rgb = false;
      else if (a == "--diag-exact-chain") exact_chain = true;
      else if (a == "--diag-true-thermal-lens") true_lens = true;
      else if (a == "--rig-only") rig_only = true;
      else if (a == "--diag-pan-dump") {
        // Diagnostics: step 4's bundle re-run on a dump (RC_PAN_DIAG_DUMP) with parts of its data
        // replaced by the truth, each scored at 70 deg (stderr); nothing else runs.
        rc::experiments::panDiagnosticsFromDump(value());
        return 0;
      }
      else if (a == "--pan-bundle-points") bundle_points = std::stoi(value());
      else if (a == "--thermal-views") thermal_views = std::stoi(value());
      else if (a == "--pan-outline") pan_outline = std::stoi(value());
      else if (a == "--pan-reading-error") pan_reading_error = std::stoi(value());
      else if (a == "--pan-edge-intensity") edge_intensity = std::stoi(value()) != 0;
      else if (a == "--pan-directions") {
        dir_from = std::stod(value());
        dir_to = std::stod(value());
        dir_step = std::stod(value());
        if (!(dir_step > 0) || !(dir_to >= dir_from)) throw std::runtime_error("--pan-directions needs FROM <= TO and STEP > 0");
      }
      else if (a == "--pan-leans-per-direction") leans_per_direction = std::stoi(value());
      else if (a == "--thermal-corners") {
        const std::string v = value();
        if (v != "model" && v != "subpix") throw std::runtime_error("--thermal-corners takes model or subpix, not '" + v + "'");
        corner_model = v == "model";
      }
      else if (a == "--pan-outline-sigma") {
        outline_sigma_m = std::stod(value());
        outline_sigma_rad = std::stod(value());
      }
      else if (a == "--pan-prior") {
        prior_tilt = std::stod(value());
        prior_shift = std::stod(value());
      }
      else throw std::runtime_error("unknown option '" + a + "'");
    }
    if (rig_file.empty()) rig_file = root + "/etc/rigs/rotating.conf";
    namespace ex = rc::experiments;
    const ex::SimRig nominal = ex::nominalRig(rig_file);
    ex::RigTruth truth = ex::assembleRig(nominal, seed);
    if (exact_chain) {
      truth.rig.chain = nominal.chain;
      truth.rig.T_robot_head = nominal.T_robot_head;
    }
    ex::SimCalibrationConfig cc;
    cc.scene_file = root + "/etc/scenes/calib-board.scene";
    cc.rgb = rgb;
    cc.diag_true_thermal_lens = true_lens;
    if (bundle_points >= 0) cc.pan_bundle_points = bundle_points;
    if (thermal_views > 0) cc.thermal_views = thermal_views;
    if (prior_tilt >= 0) cc.pan_prior_tilt_sigma_rad = prior_tilt;
    if (prior_shift >= 0) cc.pan_prior_shift_sigma_m = prior_shift;
    if (pan_outline >= 0) cc.pan_outline = pan_outline != 0;
    if (pan_reading_error >= 0) cc.pan_reading_error = pan_reading_error != 0;
    if (edge_intensity >= 0) cc.pan_edge_from_intensity = edge_intensity;
    if (corner_model >= 0) cc.thermal_corner_model = corner_model != 0;
    if (dir_step > 0) {
      cc.pan_directions_deg.clear();
      for (double d = dir_from; d <= dir_to + 1e-9; d += dir_step) cc.pan_directions_deg.push_back(d);
    }
    if (leans_per_direction > 0) cc.pan_leans_per_direction = leans_per_direction;
    if (outline_sigma_m > 0) cc.pan_outline_sigma_m = outline_sigma_m;
    if (outline_sigma_rad > 0) cc.pan_outline_sigma_rad = outline_sigma_rad;
    const ex::SimCalibration est = ex::calibrateSimulatedRig(nominal, truth, seed, cc);
    const auto e = ex::calibrationErrors(est.rig, truth.rig);
    const auto e0 = ex::calibrationErrors(nominal, truth.rig);
    rc::io::Json j = rc::io::Json::object();
    j.set("seed", seed).set("rig_file", rig_file).set("diag_exact_chain", exact_chain).set("pan_reading_error", cc.pan_reading_error)
        .set("thermal_corners", cc.thermal_corner_model ? "model" : "subpix")
        .set("pan_directions_deg", rc::io::Json(cc.pan_directions_deg))
        .set("pan_leans_per_direction", cc.pan_leans_per_direction);
    j.set("thermal_reprojection_px", est.thermal_reprojection_px)
        .set("thermal_views_found", est.thermal_views_found)
        .set("thermal_views_rendered", est.thermal_views_rendered)
        .set("pan_views", est.pan_views).set("pan_placements", est.pan_placements).set("pan_rms_px", est.pan_rms_px)
        .set("pan_joint_rms_px", est.pan_joint_rms_px).set("pan_joint_rms_plane_m", est.pan_joint_rms_plane_m);
    if (rgb)
      j.set("rgb_reprojection_px", est.rgb_reprojection_px).set("extrinsic_boards", est.extrinsic_boards)
          .set("extrinsic_rms_px", est.extrinsic_rms_px).set("extrinsic_rms_plane_m", est.extrinsic_rms_plane_m);
    auto errs = [&](const ex::CalibrationErrors& x) {
      rc::io::Json o = rc::io::Json::object();
      o.set("thermal_fx_rel", x.thermal_fx_rel).set("thermal_mount_mm", x.thermal_mount_mm)
          .set("thermal_mount_deg", x.thermal_mount_deg).set("thermal_px_at_2m", x.thermal_px_at_2m)
          .set("thermal_chain_px_mean_at_70deg", x.thermal_chain_px_mean).set("thermal_chain_px_max_at_70deg", x.thermal_chain_px_max)
          .set("thermal_chain_px_mean_worst_pan", x.thermal_chain_px_mean_worst_pan)
          .set("thermal_chain_px_mean_vector_at_70deg",
               rc::io::Json::array({x.thermal_chain_px_mean_vector.x(), x.thermal_chain_px_mean_vector.y()}));
      rc::io::Json sub = rc::io::Json::object();
      for (const auto& [k, v] : x.thermal_chain_px_substituted) sub.set(k, v);
      o.set("thermal_chain_px_mean_at_70deg_with_true", sub);
      if (rgb) o.set("rgb_fx_rel", x.rgb_fx_rel).set("rgb_mount_mm", x.rgb_mount_mm).set("rgb_mount_deg", x.rgb_mount_deg).set("rgb_px_at_2m", x.rgb_px_at_2m);
      return o;
    };
    j.set("diag_estimate_error", errs(e)).set("diag_nominal_error", errs(e0));
    j.set("thermal_clock_offset_s", truth.thermal_clock_offset_s);
    j.set("pan_status", est.pan_status).set("pan_camera_sigma_mm", est.pan_camera_sigma_m * 1e3)
        .set("pan_axis_camera_sigma_mm", est.pan_axis_camera_sigma_m * 1e3)
        .set("pan_axis_camera_sigma_mrad", est.pan_axis_camera_sigma_rad * 1e3);
    j.set("pan_axis_status", est.pan_axis_status)
        .set("pan_axis_correction", rc::io::Json(std::vector<double>{est.pan_axis_correction[0], est.pan_axis_correction[1],
                                                                       est.pan_axis_correction[2], est.pan_axis_correction[3]}))
        .set("pan_axis_rms_px", est.pan_axis_rms_px).set("pan_axis_rms_plane_m", est.pan_axis_rms_plane_m)
        .set("pan_axis_outlines", est.pan_axis_outlines).set("pan_axis_rms_outline_mm", est.pan_axis_rms_outline_m * 1e3)
        .set("pan_axis_rms_outline_mrad", est.pan_axis_rms_outline_rad * 1e3)
        .set("pan_axis_reduced_chi2", est.pan_axis_reduced_chi2)
        .set("pan_axis_predicted_px_at_70deg", est.pan_axis_predicted_px_at_70deg);
    if (!rig_only) j.set("diag_true_rig", rigJson(truth.rig)).set("estimated_rig", rigJson(est.rig)).set("nominal_rig", rigJson(nominal));
    if (!out.empty()) rc::io::writeJsonFile(out, j);
    std::cout << j.dump() << "\n";
    return 0;
  } catch (const std::exception& ex) {
    std::cerr << "rc-experiment-rig: " << ex.what() << "\n";
    return 1;
  }
}
