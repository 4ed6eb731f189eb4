#pragma once
// Calibration in the loop: the rig as the project's own calibration (libs/calibration, the steps
// `rc-calibrate` and tools/experiments/calibration run) estimates it from simulated board captures
// of the true (assembled) rig, for one seed. The fusion experiments fuse with this estimate, never
// with the renderer's rig.
//
// The captures (etc/scenes/calib-board.scene: the paper's 0.3 x 0.4 m aluminium/tape board, 5 x 7
// inner corners of 50 mm, three leans of its stand), each rendered or scanned with the TRUE rig:
//  0. the laser's mount on its rotating table (if laser_mount and the rig rotates): the robot parked
//     in the yard at mount_sweeps headings, one full slow turn of the table each (mount_lines
//     lines), the raw beams (range, beam angle, the encoder's reading) given to
//     rc::calibration::selfCalibrateLaserMount (the two half-turns of every surface made to agree);
//     every later step computes the laser's points with the chain it returns;
//  1. thermal intrinsics: thermal_views board views from random hand-held poses (realThermalSensor:
//     NETD, offset, vignetting, fixed pattern, drift), corners, Zhang's method (fixed aspect);
//  2. RGB intrinsics (if rgb): rgb_views views, 2 DN noise, corners in blue minus red, Zhang;
//  3. laser-RGB extrinsics (if rgb): the robot parked at extrinsic_poses poses before the board (the
//     leans in turn); at each a slow sweep of the laser table (the true chain; the sweep's points
//     computed by the ESTIMATED chain, step 0, from the quantised encoder readings, as laser3d
//     computes them with the calibrated chain)
//     and an RGB frame; boards found in both, Tsai's linear method, the pose-only refinement with
//     the plane constraint and the joint refinement;
//  4. thermal pan mount (docs/calibration.md, "Capture procedure for the thermal pan mount"): the
//     board in each of pan_directions_deg (-70..70) at each of pan_leans_deg (35, 10 back), the
//     robot placed so that the live detector finds it at the middle pan angle; thermal frames at five
//     pan angles each (the pan encoder's reading), the board's plane from a laser sweep (the
//     estimated chain); rc::calibration::calibratePanBundle (what rc-calibrate pan-bundle runs):
//     calibratePan with the laser's boards starts the joint refinement (corners +
//     the laser's points on each board's plane, the pan head as the laser's frame), which starts
//     refinePanAxisJoint (the pan base against the laser head, with the drawing's tolerance as a
//     prior, and each placement's laser rectangle's centre and direction: pan_outline). A fit that cannot be trusted (fewer than 3 placements, or its camera 1 sigma beyond
//     pan_max_sigma_*) is refused and the drawing kept (pan_status, pan_axis_status).
// What the estimate takes from the rig file, not from calibration: the table's joint in the laser
// head (its error moves the whole sweep rigidly: the camera calibrations, made against the laser's
// points, absorb it), the laser's mount along and about the table's axis (the same), the head on the
// robot and the pan table's base on the robot (nothing in libs/calibration measures them; their
// assembly errors stay in the estimate, and the pan calibration absorbs what it can of the base's).
#include "sim_rig.hpp"

#include <rc/calibration/laser_mount.hpp>
#include <rc/io/json.hpp>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rc::sim {
class Scene;
}

namespace rc::experiments {

struct SimCalibrationConfig {
  std::string scene_file;  // the calibration yard (etc/scenes/calib-board.scene), required
  bool rgb = true;         // also the RGB intrinsics and the laser-RGB extrinsics
  int thermal_views = 50;  // step 1's hand-held views (25 left 0.02-0.10 px more at 70 deg, seeds 101-102)
  int rgb_views = 30;
  int extrinsic_poses = 9;
  int sweep_lines = 1080;  // lines of each extrinsics sweep (nodding: -1.3..1.3 rad; rotating: half a turn)
  int pan_sweep_lines = 1080;
  std::vector<double> leans_deg{35, 10, -15};  // the board stand's leans (extrinsics)
  bool laser_mount = true;  // step 0 (rotating rigs): false keeps the nominal chain
  int mount_sweeps = 3;     // parked headings, one full turn each
  int mount_lines = 1440;   // lines per turn (36 s at the UTM-30LX's 25 ms: 0.25 deg per line)
  bool pan_axis = true;     // step 4 also fits the pan base against the laser (refinePanAxisJoint)
  // Step 4's capture plan: the board's directions in the pan base frame (deg; the experiments pan
  // over -70..70), each at pan_leans_per_direction of the stand's leans (in turn); the operator
  // accepts a stand height and distance only where the detector finds the board in the live image.
  // Every 10 deg (30 placements): the calibration alone at 70 deg against every 20 deg (16
  // placements), tuning seeds: 104 0.50 -> 0.18 px, 101 0.26 -> 0.35 px (the worst and the mean of
  // the two lower; docs/calibration.md, "The thermal chain at the board").
  std::vector<double> pan_directions_deg{-70, -60, -50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50, 60, 70};
  int pan_leans_per_direction = 2;
  // The stand's leans for step 4 (deg back). Leaned forward (-15) the aluminium mirrors the warm
  // ground instead of the cold sky and the board loses its thermal contrast: the detector finds it
  // in no view (seeds 6 and 101).
  std::vector<double> pan_leans_deg{35, 10};
  bool pan_check_detection = true;
  // The bundle's prior on the pan base against the laser head: the drawing's tolerance (0 = none).
  // The base's tilt and shift across its axis take up the pan table's own (0.29 deg, 2 mm per axis)
  // and the laser head's on the robot (0.17 deg, 2 mm): about 6 mrad and 3 mm.
  double pan_prior_tilt_sigma_rad = 0.006;
  double pan_prior_shift_sigma_m = 0.003;
  // Step 4 is refused (the drawing's camera mount kept, pan_axis_status says why) when the fit's
  // own 1 sigma of the camera pose in the laser frame, at any pan angle over -70..70 deg, exceeds these.
  // The bundle also takes each placement's laser rectangle's centre and in-plane direction
  // (PanAxisOptions::outlines; its size is biased by the conical beam, its centre not), with these
  // sigmas: the outlines' own residuals in the bundle (0.8-1.3 mm, 2.9-3.7 mrad on seeds 101-102).
  bool pan_outline = true;
  double pan_outline_sigma_m = 0.001;
  double pan_outline_sigma_rad = 0.0035;
  int pan_bundle_points = 1500;  // laser points per placement in the pan axis bundle (0 = all)
  // true: the pan bundle takes each view's pan reading as off its true angle by the encoder's
  // quantisation (one error per view, common to its corners: 1 sigma = one count / sqrt(12) of
  // the rig's Rig.Thermal pan resolution), marginalised (PanAxisOptions::pan_reading_sigma_rad);
  // false (the default): the readings as exact. Off until the laser outlines' bias is removed
  // (docs/calibration.md, "Where the bias is"): on, the error at 70 deg falls on tuning seeds
  // 101-102 but its +v grows.
  bool pan_reading_error = false;
  // Step 4's laser outlines (detectBoardInSweep) with BoardDetectOptions::edge_from_intensity set
  // to this (0 | 1; -1 = the library's default, off): what the footprint's correction does.
  int pan_edge_from_intensity = -1;
  double pan_max_sigma_m = 0.005;
  double pan_max_sigma_rad = 0.003;
  // If set, step 4 also writes what it captured to this folder in rc-calibrate pan-bundle's
  // capture format (tools/calibrate/pan_capture.hpp): every frame rendered at a placement the laser
  // swept, the sweep (head frame, the estimated chain), step 1's intrinsics. The fits are unchanged.
  std::string pan_capture_dir;
  // The thermal boards' corners (steps 1 and 4): after cornerSubPix, the blurred X-corner model
  // fit (DetectOptions::corner_model, target.hpp refineChessboardCorners); false: cornerSubPix only.
  bool thermal_corner_model = true;
  // Diagnostics only (they read the truth; never in a headline figure): step 4 with the true thermal
  // lens instead of step 1's.
  bool diag_true_thermal_lens = false;
  void validate() const;   // throws std::invalid_argument naming the field
};

struct SimCalibration {
  SimRig rig;  // the estimate (see above); rgb_model, T_robot_rgb nominal when !rgb
  Eigen::Vector4d laser_mount_correction = Eigen::Vector4d::Zero();  // rx, ry (rad), tx, ty (m): laser_mount.hpp
  Eigen::Vector4d laser_mount_sigma = Eigen::Vector4d::Zero();
  double laser_mount_rms_before_m = 0, laser_mount_rms_after_m = 0;
  int laser_mount_matches = 0;
  Eigen::Vector4d pan_axis_correction = Eigen::Vector4d::Zero();  // rx, ry (rad), tx, ty (m): pan.hpp
  double pan_axis_rms_px = 0, pan_axis_rms_plane_m = 0;
  int pan_axis_outlines = 0;                                    // laser outlines in the bundle
  double pan_axis_rms_outline_m = 0, pan_axis_rms_outline_rad = 0;  // their residuals
  std::string pan_axis_status = "off";  // "fitted", or "refused (...)": the drawn base kept
  double thermal_reprojection_px = 0, rgb_reprojection_px = 0;
  int thermal_views_found = 0, thermal_views_rendered = 0, rgb_views_found = 0;
  int extrinsic_boards = 0;
  double extrinsic_rms_px = 0, extrinsic_rms_plane_m = 0;
  int pan_views = 0, pan_placements = 0;
  std::string pan_status = "off";  // step 4: "fitted", or "refused (...)": the drawing's mount kept
  double pan_camera_sigma_m = 0, pan_camera_sigma_rad = 0;            // the joint fit's own 1 sigma
  double pan_axis_camera_sigma_m = 0, pan_axis_camera_sigma_rad = 0;  // the bundle's, worst over -70..70 deg
  // The bundle's own prediction of the registration error it leaves (no truth used): 64 pan mounts
  // drawn from its covariance (PanJointResult::covariance), each one's thermal_chain_px_mean against
  // the estimate at 70 deg (the board experiment's pan), averaged; and its reduced chi-square.
  double pan_axis_predicted_px_at_70deg = 0;
  double pan_axis_reduced_chi2 = 0;
  double pan_rms_px = 0;                                   // calibratePan's fit (its start)
  double pan_joint_rms_px = 0, pan_joint_rms_plane_m = 0;  // the joint refinement's
};

// Step 0 alone (rotating rigs): the parked full turns in the yard and the laser mount's
// self-calibration from them (`scene`: the yard, loaded from cfg.scene_file when null).
rc::calibration::MountSelfCalibrationResult selfCalibrateSimulatedLaserMount(
    const SimRig& nominal, const RigTruth& truth, std::uint64_t seed, const SimCalibrationConfig& cfg,
    std::shared_ptr<const rc::sim::Scene> scene = nullptr,
    const rc::calibration::MountSelfCalibrationOptions& options = {});

// Throws std::runtime_error (rc::calibration::CalibrationError among them) when a step finds too
// few boards. Deterministic for (truth, seed, cfg).
SimCalibration calibrateSimulatedRig(const SimRig& nominal, const RigTruth& truth, std::uint64_t seed,
                                     const SimCalibrationConfig& cfg);

// Beside a capture written through pan_capture_dir: the simulated rig's true head and thermal
// mount and the calibration in the loop's estimate of the latter, as rig-file lines prefixed
// "truth." and "estimate." (the camera body on the pan head as Rig.Thermal.PanFromCamera, with
// rig_file's Portrait), and the two statuses. For checking rc-calibrate pan-bundle; never read by it.
void writeCaptureTruth(const std::string& path, const std::string& rig_file, std::uint64_t seed, const SimRig& truth,
                       const SimCalibration& calib);

// Diagnostics (they read the truth): step 4's data and truth as written with RC_PAN_DIAG_DUMP=FILE,
// the pan bundle re-run on it with parts replaced by the truth, each scored at 70 deg (stderr).
void panDiagnosticsFromDump(const std::string& path);

// The estimate against the truth (diagnostics; the pipeline never sees them). Camera mounts are
// compared relative to the laser head (what fusion needs), the thermal one at pan angles -60..60 deg
// (worst), and as the error of the image position of a point 2 m in front of the camera (px, worst
// over pan angles and over 9 points across the image).
// laser_shape_mm: the worst distance between the same beams' points (1..5 m, all beam and table
// angles) by the estimated and the true chain after the best rigid alignment (the part of the
// chain's error that bends the sweep, which no camera calibration can absorb).
// thermal_chain_px_*: the registration the fusion gets from the calibration alone: every beam
// (range 1..4 m, beam angles and table angles on a 2.5 deg grid, the same reading through both
// chains) whose true point the true camera sees, projected through the estimated chain and camera
// against through the true ones (head frame), mean and worst, at the pan angle `pan_rad` (the
// board experiment's 70 deg unless set) and worst of the means over -60..60 deg.
struct CalibrationErrors {
  double laser_shape_mm = 0;
  double thermal_chain_px_mean = 0, thermal_chain_px_max = 0;  // at pan_rad
  double thermal_chain_px_mean_worst_pan = 0;                  // worst mean over -60..60 deg
  double thermal_fx_rel = 0, rgb_fx_rel = 0;
  double thermal_mount_mm = 0, thermal_mount_deg = 0;
  double rgb_mount_mm = 0, rgb_mount_deg = 0;
  double thermal_px_at_2m = 0, rgb_px_at_2m = 0;
  Eigen::Vector2d thermal_chain_px_mean_vector = Eigen::Vector2d::Zero();  // at pan_rad: the constant part (u, v)
  // Diagnostic decomposition at pan_rad: thermal_chain_px_mean with one part of the estimate
  // replaced by the truth (the others kept as estimated; the fit's parts compensate each other, so
  // a substitution can also raise the error): "lens" (thermal intrinsics), "camera_on_pan"
  // (T_pan_thermal), "pan_base" (T_robot_pan), "pan_mount" (both), "laser" (chain and head).
  std::vector<std::pair<std::string, double>> thermal_chain_px_substituted;
};
CalibrationErrors calibrationErrors(const SimRig& estimate, const SimRig& truth, double pan_rad = 70 * M_PI / 180);

// The calibration's own figures and, as diag_*, its thermal errors against the truth: the
// "calibration" object the fusion experiments write (each may add its own keys).
rc::io::Json calibrationJson(const SimCalibration& calib, const CalibrationErrors& err);

}  // namespace rc::experiments
