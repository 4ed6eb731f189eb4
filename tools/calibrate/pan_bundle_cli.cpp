// rc-calibrate pan-bundle: per placement of a pan-bundle capture (pan_capture.hpp), the board in
// the parked laser's sweep (detectBoardInSweep) and in each thermal frame (detectBoardInImage with
// the thermal intrinsics); placements with a laser board and at least two frames with a board go
// to rc::calibration::calibratePanBundle (calibratePan with the laser's boards, the joint fit with
// the pan head as the laser frame, the pan axis bundle with the drawing's prior and the laser's
// outlines) with the rig file's drawn pan base and camera mount; the rig file is written with
// Rig.Thermal.RobotFromPan = Rig.RobotFromHead * T_head_base and Rig.Thermal.PanFromCamera the
// estimated camera body on the pan head.
#include "pan_bundle_cli.hpp"
#include "cli_status.hpp"
#include "pan_capture.hpp"

#include <rc/calibration/camera_yaml.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/pan_bundle.hpp>
#include <rc/calibration/placement_rig.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>

#include <cctype>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace rc::calibrate_tool {

const char* kPanBundleUsage =
    "       rc-calibrate pan-bundle --capture DIR --rig RIG.conf --out NEW_RIG.conf [--camera THERMAL.yml]\n"
    "                               [--corner-sigma PX] [--plane-sigma M] [--prior TILT_RAD SHIFT_M]\n"
    "                               [--outline-sigma M RAD] [--no-outlines] [--bundle-points N]\n"
    "                               [--max-sigma M RAD] [--no-axis] [--corners model|subpix]\n"
    "                               [--pan-reading-sigma RAD]\n";

namespace {

namespace cal = rc::calibration;
namespace pc = rc::pan_capture;
using Eigen::Isometry3d;

const char* kHelp =
    "usage: rc-calibrate pan-bundle --capture DIR --rig RIG.conf --out NEW_RIG.conf [options]\n"
    "The thermal camera on its pan table against the laser: the pan base's tilt and shift across its\n"
    "axis (Rig.Thermal.RobotFromPan) and the camera on the pan head (Rig.Thermal.PanFromCamera), from a\n"
    "pan-bundle capture (docs/calibration.md: one parked laser sweep and several thermal frames at\n"
    "pan readings per board placement). The fits of the calibration in the loop: calibratePan with the\n"
    "laser's boards, the joint fit (corners + the laser's points on each board's plane), the pan axis\n"
    "bundle (the drawing's tolerance as a prior, the laser's board outlines).\n"
    "NEW_RIG.conf is RIG.conf with those two keys set (every other line kept).\n"
    "  --capture DIR       the capture (DIR/capture.txt, its sweeps and thermal frames)\n"
    "  --rig FILE          the rig file: the drawn pan base, camera mount, head and Portrait\n"
    "  --out FILE          the rig file to write (may be --rig itself)\n"
    "  --camera FILE       the thermal intrinsics (OpenCV YAML; default: the capture's 'intrinsics')\n"
    "  --corner-sigma PX   the corners' noise (default 0.1)\n"
    "  --plane-sigma M     the laser's range noise (default 0.01)\n"
    "  --prior TILT SHIFT  the drawing's tolerance of the pan base against the laser head (default\n"
    "                      0.006 rad, 0.003 m; 0 0: no prior)\n"
    "  --outline-sigma M RAD  the laser rectangle's centre and direction (default 0.001 m, 0.0035 rad)\n"
    "  --no-outlines       the bundle without the laser's outlines (planes only)\n"
    "  --bundle-points N   laser points per placement in the bundle (default 1500, 0 = all)\n"
    "  --max-sigma M RAD   refuse when the camera's 1 sigma in the laser frame exceeds these at any pan\n"
    "                      angle over -70..70 deg (default 0.005 m, 0.003 rad)\n"
    "  --no-axis           the joint fit only: the drawn pan base kept, Rig.Thermal.PanFromCamera written\n"
    "  --pan-reading-sigma RAD  each view's pan reading's own error, one per view, marginalised\n"
    "                      (the encoder's quantisation: one count / sqrt(12), 0.000443 rad for 4096\n"
    "                      counts; default 0: the readings taken as exact, as the calibration in the loop)\n"
    "  --corners MODE      the corners' sub-pixel step: model (default: cornerSubPix, then the blurred\n"
    "                      X-corner model fit, as the calibration in the loop) or subpix (cornerSubPix only)\n"
    "Exit status: 0 written; 2 bad input (one line, nothing written); 3 refused: fewer than 3 usable\n"
    "placements or a camera 1 sigma beyond the bound (nothing written); 1 other errors.\n";

double number(const std::string& key, const std::string& v) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || !end || *end || !std::isfinite(d)) throw InputError(key + " needs a number, got '" + v + "'");
  return d;
}

std::string poseText(const Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  char b[200];
  std::snprintf(b, sizeof b, "%.7f %.7f %.7f %.9f %.9f %.9f", v[0], v[1], v[2], v[3], v[4], v[5]);
  return b;
}

std::string fmtPose(const Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  char b[200];
  std::snprintf(b, sizeof b, "%.4f %.4f %.4f m, roll %.3f pitch %.3f yaw %.3f deg", v[0], v[1], v[2], v[3] * 180 / M_PI,
                v[4] * 180 / M_PI, v[5] * 180 / M_PI);
  return b;
}

// The rig file with `values` set (rc::calibration::rewriteRigKeys); an unreadable rig is bad input.
void writeRig(const std::string& in_path, const std::string& out_path,
              const std::vector<std::pair<std::string, std::string>>& values, const std::vector<std::string>& comment) {
  try {
    rc::calibration::rewriteRigKeys(in_path, out_path, values, comment);
  } catch (const rc::geometry::RigError&) {
    throw InputError("cannot read rig file '" + in_path + "'");
  }
}

int run(int argc, char** argv) {
  std::string capture_dir, rig_path, out_path, camera_path;
  cal::PanBundleOptions opt;
  cal::DetectOptions detect;
  detect.corner_model = true;  // as SimCalibrationConfig::thermal_corner_model
  double reading_sigma = 0;    // --pan-reading-sigma (SimCalibrationConfig::pan_reading_error's default: off)
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--capture") capture_dir = value();
    else if (a == "--rig") rig_path = value();
    else if (a == "--out") out_path = value();
    else if (a == "--camera") camera_path = value();
    else if (a == "--corner-sigma") opt.joint.corner_sigma_px = number(a, value());
    else if (a == "--corners") {
      const std::string m = value();
      if (m != "model" && m != "subpix") throw InputError("--corners takes model or subpix, got '" + m + "'");
      detect.corner_model = m == "model";
    }
    else if (a == "--plane-sigma") opt.joint.plane_sigma_m = number(a, value());
    else if (a == "--prior") {
      opt.prior_tilt_sigma_rad = number(a, value());
      opt.prior_shift_sigma_m = number(a, value());
    } else if (a == "--outline-sigma") {
      opt.outline_sigma_m = number(a, value());
      opt.outline_sigma_rad = number(a, value());
    } else if (a == "--no-outlines") opt.outlines = false;
    else if (a == "--bundle-points") {
      const double n = number(a, value());
      if (n != std::floor(n) || n < 0 || n > 1e7) throw InputError("--bundle-points needs a whole number >= 0");
      opt.bundle_points = int(n);
    } else if (a == "--max-sigma") {
      opt.max_sigma_m = number(a, value());
      opt.max_sigma_rad = number(a, value());
    } else if (a == "--no-axis") opt.axis = false;
    else if (a == "--pan-reading-sigma") {
      reading_sigma = number(a, value());
      if (reading_sigma < 0) throw InputError("--pan-reading-sigma needs a number >= 0");
    }
    else if (!a.empty() && a[0] != '-') throw InputError("unexpected argument '" + a + "'");
    else throw InputError("unknown option '" + a + "' (rc-calibrate pan-bundle --help)");
  }
  if (capture_dir.empty()) throw InputError("--capture DIR is required");
  if (rig_path.empty()) throw InputError("--rig RIG.conf is required");
  if (out_path.empty()) throw InputError("--out NEW_RIG.conf is required");
  try {
    opt.validate();
  } catch (const cal::CalibrationError& e) {
    throw InputError(e.what());
  }

  // The drawing.
  rc::geometry::Rig rig;
  rc::geometry::ThermalMount th;
  try {
    auto keys = rc::geometry::PropertiesFile::load(rig_path);
    rig = rc::geometry::readRig(keys);
    th = rc::geometry::readThermalMount(keys);
  } catch (const rc::geometry::RigError& e) {
    throw InputError(e.what());
  }
  opt.pan_reading_sigma_rad = reading_sigma;
  const Isometry3d T_body_optical = th.camera.T_body_optical();
  const Isometry3d T_head_base0 = rig.T_robot_head.inverse() * th.T_robot_pan;
  const Isometry3d nominal_T_pan_camera = th.camera.T_robot_body * T_body_optical;

  pc::Capture cap;
  try {
    cap = pc::readCapture(capture_dir);
  } catch (const pc::CaptureError& e) {
    throw InputError(e.what());
  }
  if (camera_path.empty()) {
    if (cap.intrinsics.empty())
      throw InputError("no thermal intrinsics: the capture names none ('intrinsics FILE'); give --camera THERMAL.yml");
    camera_path = cap.path(cap.intrinsics);
  }
  rc::geometry::CameraModel camera;
  try {
    camera = cal::cameraModel(cal::readYaml(camera_path));
  } catch (const std::exception& e) {
    throw InputError("thermal intrinsics '" + camera_path + "': " + e.what());
  }
  if (camera.width != th.camera.width || camera.height != th.camera.height)
    std::printf("note: the intrinsics are for %dx%d, the rig file's thermal camera is %dx%d\n", camera.width,
                camera.height, th.camera.width, th.camera.height);
  std::printf("capture %s: %zu placements, %zu thermal frames; board %dx%d inner corners of %.3f m, %.2f x %.2f m\n",
              capture_dir.c_str(), cap.placements.size(), cap.views.size(), cap.board.inner.width,
              cap.board.inner.height, cap.board.square, cap.rect.width, cap.rect.height);
  std::printf("drawn pan base in the laser head frame: %s\n", fmtPose(T_head_base0).c_str());
  std::fflush(stdout);

  // Boards in every sweep and frame.
  std::vector<cal::PanBundlePlacement> used;
  std::vector<int> used_ids;
  for (size_t p = 0; p < cap.placements.size(); ++p) {
    const auto& P = cap.placements[p];
    cal::PanBundlePlacement bp;
    int frames = 0;
    for (const auto& v : cap.views) {
      if (v.placement != P.id) continue;
      ++frames;
      cv::Mat img;
      try {
        img = pc::readThermal(cap.path(v.image));
      } catch (const pc::CaptureError& e) {
        throw InputError(e.what());
      }
      if (img.cols != camera.width || img.rows != camera.height)
        throw InputError("'" + cap.path(v.image) + "' is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                         ", the intrinsics are for " + std::to_string(camera.width) + "x" + std::to_string(camera.height));
      const auto ib = cal::detectBoardInImage(img, cap.board, cap.margin_m, camera, detect);
      if (!ib) continue;
      cal::PanBundleView bv;
      bv.pan_rad = v.pan_rad;
      bv.board = *ib;
      bp.views.push_back(std::move(bv));
    }
    std::printf("[%zu/%zu] placement %d: board in %zu of %d thermal frames", p + 1, cap.placements.size(), P.id,
                bp.views.size(), frames);
    cal::LaserGrid grid;
    try {
      grid = pc::readSweep(cap.path(P.sweep));
    } catch (const pc::CaptureError& e) {
      std::printf("\n");
      throw InputError(e.what());
    }
    if (bp.views.size() < 2) {
      std::printf(", skipped (2 frames with a board needed)\n");
      continue;
    }
    try {
      bp.laser = cal::detectBoardInSweep(grid, cap.rect);
    } catch (const cal::CalibrationError& e) {
      std::printf("; laser: %s, skipped\n", e.what());
      continue;
    }
    std::printf("; laser board %zu points (plane rms %.1f mm, edge rms %.1f mm) at %.2f m\n", bp.laser.inliers.size(),
                bp.laser.plane_rms_m * 1e3, bp.laser.edge_rms_m * 1e3, bp.laser.pose.T_sensor_board.translation().norm());
    std::fflush(stdout);
    used.push_back(std::move(bp));
    used_ids.push_back(P.id);
  }

  const auto r = cal::calibratePanBundle(camera, cap.board, cap.margin_m, rig.T_robot_head, th.T_robot_pan,
                                         nominal_T_pan_camera, used, opt);
  std::printf("%d placements, %d frames used\n", r.placements, r.views);
  std::printf("joint fit: %s\n", r.pan_status.c_str());
  if (r.pan_fitted) {
    std::printf("  start (calibratePan, laser boards as known) corner rms %.3f px\n", r.start_rms_px);
    std::printf("  corner rms %.3f px, plane rms %.2f mm, %d iterations; camera 1 sigma %.2f mm, %.2f mrad\n",
                r.joint_rms_px, r.joint_rms_plane_m * 1e3, r.joint_iterations, r.joint_sigma_m * 1e3,
                r.joint_sigma_rad * 1e3);
  }
  if (opt.axis) {
    std::printf("pan axis bundle: %s\n", r.axis_status.c_str());
    if (r.axis_fitted || r.axis.iterations > 0) {
      const auto& a = r.axis;
      std::printf("  base correction: tilt %+.2f %+.2f mrad, shift %+.2f %+.2f mm\n", a.base_correction[0] * 1e3,
                  a.base_correction[1] * 1e3, a.base_correction[2] * 1e3, a.base_correction[3] * 1e3);
      std::printf("  residuals: corners %.3f px, laser planes %.2f mm, outlines %d: %.2f mm, %.2f mrad; %d iterations\n",
                  a.rms_px, a.rms_plane_m * 1e3, a.outlines, a.rms_outline_m * 1e3, a.rms_outline_rad * 1e3,
                  a.iterations);
      std::printf("  camera 1 sigma in the laser frame (worst over -70..70 deg): %.2f mm, %.2f mrad\n",
                  a.camera_sigma_m * 1e3, a.camera_sigma_rad * 1e3);
      if (!a.pan_error_rad.empty()) {
        double s2 = 0, worst = 0;
        for (double e : a.pan_error_rad) s2 += e * e, worst = std::max(worst, std::abs(e));
        std::printf("  pan reading error (1 sigma %.3f mrad a view, marginalised): the views' %.3f mrad RMS, worst %.3f; "
                    "reduced chi-square %.2f\n",
                    opt.pan_reading_sigma_rad * 1e3, std::sqrt(s2 / double(a.pan_error_rad.size())) * 1e3, worst * 1e3,
                    a.reduced_chi2);
      }
    }
  }
  if (!r.pan_fitted) throw Refused(r.pan_status);
  if (opt.axis && !r.axis_fitted) throw Refused("pan axis bundle " + r.axis_status + " (--no-axis: the joint fit alone)");

  const Isometry3d& T_robot_pan = r.T_robot_pan;
  const Isometry3d T_pan_body = r.T_pan_camera * T_body_optical.inverse();
  std::vector<std::pair<std::string, std::string>> values = {{"Rig.Thermal.PanFromCamera", poseText(T_pan_body)}};
  if (opt.axis) values.insert(values.begin(), {"Rig.Thermal.RobotFromPan", poseText(T_robot_pan)});
  char line[300];
  std::snprintf(line, sizeof line,
                "%d placements, %d frames; corners %.3f px, planes %.2f mm; camera 1 sigma %.2f mm, %.2f mrad", r.placements,
                r.views, opt.axis ? r.axis.rms_px : r.joint_rms_px,
                (opt.axis ? r.axis.rms_plane_m : r.joint_rms_plane_m) * 1e3,
                (opt.axis ? r.axis.camera_sigma_m : r.joint_sigma_m) * 1e3,
                (opt.axis ? r.axis.camera_sigma_rad : r.joint_sigma_rad) * 1e3);
  writeRig(rig_path, out_path, values,
           {std::string(opt.axis ? "Rig.Thermal.RobotFromPan, Rig.Thermal.PanFromCamera" : "Rig.Thermal.PanFromCamera") +
                ": estimated by",
            "rc-calibrate pan-bundle --capture " + capture_dir + " --rig " + rig_path + ":", line});
  if (opt.axis) std::printf("Rig.Thermal.RobotFromPan  %s\n", fmtPose(T_robot_pan).c_str());
  std::printf("Rig.Thermal.PanFromCamera %s\n", fmtPose(T_pan_body).c_str());
  std::printf("wrote %s\n", out_path.c_str());
  return 0;
}

}  // namespace

int panBundle(int argc, char** argv) {
  return runWithExitStatus("pan-bundle", [&] { return run(argc, argv); });
}

}  // namespace rc::calibrate_tool
