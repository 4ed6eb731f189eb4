#pragma once
// rc::fusion: colour and temperature for every laser point of a sweep, measured while the robot
// moves (the thermography paper's fusion, done per beam and per image exposure).
//
// Pipeline (Fuser::fuse does all of it; the stages are public for tests and experiments):
//  1. PoseBuffer: odometry samples T_world_robot(t); the pose at any stamp they bracket
//     (translation linear, rotation slerp).
//  2. Geometry: every beam with a return becomes a point, in the robot frame at the beam's own
//     stamp (KinematicChain + T_robot_head) and in the world frame through the pose at that stamp
//     (motion compensation). Mixed returns at depth edges are flagged from range discontinuities
//     along the line and between lines, and from the laser's echoes where it gives them (a beam
//     with a second echo straddles an edge: EchoMixedRule); surface normals come from the sweep
//     grid's neighbours.
//  3. Each image (RGB or thermal) gets its camera pose at its exposure stamp,
//        T_world_camera = T_world_robot(t_exposure) * T_robot_camera(t_exposure)
//     so a point measured from one place is projected into an image taken from another:
//        T_camera_scanner = T_camera_robotC * T_robotC_world * T_world_robotS * T_robotS_scanner.
//     Points are projected with the calibrated distortion (forward model only), checked against
//     a depth buffer splatted from the sweep itself (occlusion), and checked for the thermal
//     validity rules (glancing angle <= 45 deg, distance <= limit). Among several images the best
//     one wins: the most frontal, then the nearest in time; thermal frames are recorded per point.
//  4. Binarised map and victims (hot threshold, clusters of hot points of human size).
//
// Frames: world = odometry frame (z up); robot x forward, y left, z up; camera optical frame as
// OpenCV (x right, y down, z forward). Units: m, rad, degC, microsecond stamps.
// Library code throws (types below), never prints or aborts.
#include <rc/geometry/camera_model.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/io/cloud.hpp>
#include <rc/io/fused_schema.hpp>

#include <cmath>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::sensors {
struct Sweep;
struct LaserSpec;
}  // namespace rc::sensors

namespace rc::fusion {

using rc::geometry::CameraModel;
using rc::geometry::Isometry3d;
using rc::geometry::KinematicChain;

// ---------------------------------------------------------------------------------------------
// Errors

// Base of everything this library throws.
struct FusionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// Bad input: mismatched lengths, non-finite values where they are not allowed, empty data,
// invalid configuration. The message names the field.
struct InvalidInput : FusionError {
  using FusionError::FusionError;
};
// A stamp outside what the pose buffer covers (PoseBuffer::require).
struct OutOfRange : FusionError {
  using FusionError::FusionError;
};
// A file that is not a fused sweep as docs/fusion-algorithms.md describes (readFusedPly,
// fromIoCloud), or an I/O failure.
struct FormatError : FusionError {
  using FusionError::FusionError;
};

// ---------------------------------------------------------------------------------------------
// Per-point flags: rc/io/fused_schema.hpp (the FusedSweep Flag* bits of interfaces/RcFusion.ice).
using Flag = rc::io::FusedFlag;
using rc::io::FlagGlancing;
using rc::io::FlagHot;
using rc::io::FlagMixedEdge;
using rc::io::FlagOccluded;
using rc::io::FlagRgb;
using rc::io::FlagTemperature;
using rc::io::FlagThermalEdge;
using rc::io::FlagTooFar;

// ---------------------------------------------------------------------------------------------
// 1. Pose buffer

// Time-indexed T_world_robot samples (odometry). Bounded memory: samples older than keep_s
// before the newest one are dropped, and at most max_samples are kept.
class PoseBuffer {
 public:
  // keep_s > 0, max_samples >= 2; throws InvalidInput.
  explicit PoseBuffer(double keep_s = 60.0, size_t max_samples = 200000);

  // Samples must come in increasing stamp order: a sample not newer than the newest is ignored
  // (returns false). Throws InvalidInput if the pose is not finite or its rotation is not
  // orthonormal (within 1e-6).
  bool add(int64_t stamp_us, const Isometry3d& T_world_robot);
  void clear();

  size_t size() const { return samples_.size(); }
  bool empty() const { return samples_.empty(); }
  int64_t earliestUs() const;  // INT64_MAX when empty
  int64_t latestUs() const;    // INT64_MIN when empty
  // True if every stamp in [t0_us, t1_us] can be interpolated.
  bool covers(int64_t t0_us, int64_t t1_us) const;

  // The pose at t (earliest <= t <= latest): translation linear, rotation slerp between the two
  // samples around t; a sample's own pose at its stamp. nullopt outside the covered range.
  std::optional<Isometry3d> at(int64_t t_us) const;
  // The same, throwing OutOfRange (with the stamp and the covered range) outside it.
  Isometry3d require(int64_t t_us) const;

  struct Sample {
    int64_t stamp_us;
    Isometry3d T_world_robot;
  };
  const std::deque<Sample>& samples() const { return samples_; }

 private:
  double keep_s_;
  size_t max_samples_;
  std::deque<Sample> samples_;
};

// ---------------------------------------------------------------------------------------------
// 2. Laser input

// How beams become points in the robot frame. Ranges outside [range_min_m, range_max_m] (and 0,
// "no return") are skipped.
struct LaserRig {
  KinematicChain chain;                                   // laser -> joint -> head
  Isometry3d T_robot_head = Isometry3d::Identity();       // where the head sits on the robot
  double range_min_m = 0.023;
  double range_max_m = 30.0;
  void validate() const;  // throws InvalidInput
};

// One line as the laser3d LaserLine topic carries it.
struct LaserLineData {
  int64_t stamp_us = 0;  // acquisition time of beam 0
  int64_t seq = 0;
  int sweep_id = -1;
  double beam_time_s = 0.025 / 1440.0;  // beam i is measured at stamp_us + i * beam_time_s
  double angle_min_rad = 0;             // azimuth of beam 0 in the laser frame
  double angle_step_rad = 0;
  std::vector<float> ranges_m;  // 0 = no return; NaN is treated as no return
  std::vector<float> intensities;  // empty or as long as ranges_m
  std::vector<float> joint_rad;    // as long as ranges_m
  // Echoes per beam (0..3) of a multi-echo laser (LaserLine.echoCounts); empty = no echo
  // information.
  std::vector<uint8_t> echo_counts;
};

// A sweep as a grid, line-major: element (l, b) at l * beams + b (RcLaser.ice's Sweep).
struct SweepData {
  int sweep_id = -1;
  int lines = 0;
  int beams = 0;
  double beam_time_s = 0.025 / 1440.0;
  double angle_min_rad = 0;
  double angle_step_rad = 0;
  std::vector<int64_t> line_stamps_us;  // lines values, increasing
  std::vector<float> ranges_m;          // lines * beams
  std::vector<float> intensities;       // lines * beams or empty
  std::vector<float> joint_rad;         // lines * beams
  // lines * beams echo counts, or empty (no echo information: append() keeps it only while
  // every line has them).
  std::vector<uint8_t> echo_counts;

  // Appends a line; the first line sets beams and the beam geometry, later ones must match
  // (InvalidInput otherwise, or if its stamp is not after the previous line's).
  void append(const LaserLineData& line);
  void clear();
  int64_t startUs() const;  // stamp of the first beam (InvalidInput if empty)
  int64_t endUs() const;    // stamp of the last beam of the last line
  // Throws InvalidInput naming the field: sizes, beams > 0, finite beam geometry, increasing
  // stamps, finite joint angles.
  void validate() const;

  // From libs/sensors' assembled sweep and the laser's spec.
  static SweepData fromSensors(const rc::sensors::Sweep& sweep, const rc::sensors::LaserSpec& spec);
};

// ---------------------------------------------------------------------------------------------
// 3. Images

// The thermal camera on its pan table: T_robot_camera(pan) = T_robot_pan * Rz(pan) * T_pan_camera
// (T_pan_camera: pan head at angle 0 -> the camera's optical frame).
struct PanMount {
  Isometry3d T_robot_pan = Isometry3d::Identity();
  Isometry3d T_pan_camera = Isometry3d::Identity();
  Isometry3d T_robot_camera(double pan_rad) const;
};

struct RgbImage {
  int64_t stamp_us = 0;  // exposure
  int64_t frame_id = 0;
  CameraModel model;           // intrinsics + distortion
  std::vector<uint8_t> bgr;    // width * height * 3, row-major (OpenCV CV_8UC3)
  Isometry3d T_robot_camera = Isometry3d::Identity();  // optical frame on the robot at exposure
  // If set, used instead of poses.at(stamp_us) * T_robot_camera (e.g. ground truth).
  std::optional<Isometry3d> T_world_camera;
  void validate() const;  // throws InvalidInput
};

struct ThermalImage {
  int64_t stamp_us = 0;
  int64_t frame_id = 0;  // recorded in FusedCloud::thermal_frame_ids
  CameraModel model;
  std::vector<float> temperature_c;  // width * height, row-major; NaN pixels are never used
  Isometry3d T_robot_camera = Isometry3d::Identity();  // e.g. PanMount::T_robot_camera(pan)
  std::optional<Isometry3d> T_world_camera;
  void validate() const;
};

// ---------------------------------------------------------------------------------------------
// Configuration

// What to do when the 2x2 neighbourhood of a thermal sample spans more than thermal_edge_step_c.
enum class ThermalEdgeMode {
  Blend,    // bilinear regardless
  Nearest,  // take the nearest pixel (no invented in-between temperature)
  Reject,   // no temperature from this view (FlagThermalEdge if no other view gives one)
  // Mixed thermal pixels: bilinear, but where the 3 x 3 pixels around the sample span more than
  // thermal_edge_step_c and the sample lies inside the middle of that span (farther than
  // thermal_mixed_band * span from both its ends), the point's footprint straddles a
  // temperature edge: no temperature (FlagThermalEdge). Samples near either end are kept, so
  // only the points in the blurred band of an edge are excluded, not every point near one.
  Mixed,
};

// How mixed returns are found. A neighbour pair (beam j, neighbour n on the line or on the
// adjacent line at the same beam index) is a "jump" if |r_j - r_n| > mixed_jump_m +
// mixed_jump_rel * min(r_j, r_n), or if the neighbour has no return and mixed_no_return_is_jump.
enum class MixedEdgeRule {
  AnyJump,   // a point with a jump to any of its 4 grid neighbours (conservative: both sides
             // of a depth edge are excluded)
  Isolated,  // a point with jumps to both neighbours along the line, or to both neighbours
             // across lines (the in-between mixed pixel only)
  Off,
};

// What a multi-echo laser's echoes say about mixed returns (beams with echo information only;
// without it, and for sweeps without echoes, only MixedEdgeRule applies). A second echo means the
// beam's footprint met two surfaces farther apart than the laser separates echoes: the beam
// straddles a depth edge, whichever surface its range came from.
enum class EchoMixedRule {
  Add,      // a beam with a second echo is mixed, and MixedEdgeRule applies as well (a single
            // echo may still blend surfaces closer than the laser separates)
  Replace,  // a beam with echoes is mixed iff it has a second echo (the neighbour rule only for
            // beams that counted none)
  Off,      // echoes ignored
};

// The defaults are the deployed configuration: the fusion component reads only overrides
// (Fusion.* keys, docs/fusion.md), and the experiments' simulators take their rules from here.
struct FusionConfig {
  // Thermal validity (the paper's rules).
  double max_glancing_rad = rc::io::kThermalMaxGlancingRad;  // 45 deg: angle between the camera ray and the normal
  double thermal_max_distance_m = 8.0;            // camera-to-point distance limit
  // RGB validity.
  double rgb_max_glancing_rad = 85.0 * M_PI / 180.0;
  double rgb_max_distance_m = 30.0;
  // Best view: glancing angles within this are equally frontal, then the nearest in time wins
  // (45 deg: the nearest valid view; odometry is best over short times).
  double frontal_tie_rad = 45.0 * M_PI / 180.0;
  // Images exposed more than this before the sweep's start or after its end are not used.
  double image_time_margin_s = 0.5;

  // Occlusion: depth buffer of cells of zbuffer_cell_px x zbuffer_cell_px pixels (0 = automatic:
  // about twice the sweep's angular point spacing as seen by the camera, at least 2 px). A point
  // is visible if depth <= nearest + occlusion_abs_m + occlusion_rel * depth
  //                                  + depth * cell_angle * min(tan(glancing), 4).
  int zbuffer_cell_px = 0;
  double occlusion_abs_m = 0.05;
  double occlusion_rel = 0.01;

  // Thermal sampling.
  ThermalEdgeMode thermal_edge_mode = ThermalEdgeMode::Blend;
  double thermal_edge_step_c = 4.0;
  double thermal_mixed_band = 0.25;  // ThermalEdgeMode::Mixed, in [0, 0.5)

  // Mixed returns.
  MixedEdgeRule mixed_edge_rule = MixedEdgeRule::Isolated;
  double mixed_jump_m = 0.06;
  double mixed_jump_rel = 0.02;
  bool mixed_no_return_is_jump = false;
  EchoMixedRule echo_mixed_rule = EchoMixedRule::Add;

  // Normals: neighbours farther than normal_max_neighbour_m (or across a jump) are not used.
  double normal_max_neighbour_m = 0.3;
  // The normal's baseline (docs/fusion.md, "Point normals at the 45 deg limit"): along the line
  // the points normal_half_beams beams either side, across lines normal_half_lines lines either
  // side, where both are usable and the two halves (point minus the one before, the one after
  // minus the point) turn by no more than normal_crease_rad (else a crease or a depth edge lies
  // within the baseline: the direct grid neighbours, b -/+ 1 or l -/+ 1, as with 1). 1 and 1
  // (the default): the direct neighbours only, computed in the fuser's SIMD grid kernel. 8 beams
  // (5 cm either side at 1.5 m) and 2 lines: on a plane with 1 cm range noise and the range
  // smoothing, 3.5 % of the points truly seen at 35-45 deg fail the 45 deg rule instead of 13.5 %,
  // but the scalar pass costs about a third of the fusion's speed and raised the buildings'
  // thermal coverage by 0.001 only (docs/fusion.md), so it is an option (Fusion.NormalHalfBeams,
  // Fusion.NormalHalfLines).
  int normal_half_beams = 1;
  int normal_half_lines = 1;
  double normal_crease_rad = 20.0 * M_PI / 180.0;  // in (0, pi/2]

  // Motion compensation: true = each beam and each image at its own stamp's pose; false = the
  // whole sweep and every image at the pose of the sweep's start (odometry ignored).
  bool motion_compensation = true;
  // Per-beam poses are interpolated linearly within line segments whose worst-case error
  // (rotation chord and odometry breakpoints accounted for) stays below this, at range_max_m.
  double pose_tolerance_m = 1e-4;

  // Hot threshold for FlagHot: a value in degC, or NaN for the automatic rule (autoHotThreshold).
  float hot_threshold_c = std::numeric_limits<float>::quiet_NaN();

  // Near-duplicate frame pruning (per camera kind, images in the order given): an image whose
  // camera pose lies within frame_prune_translation_m AND frame_prune_rotation_rad of an image
  // of the same kind and model already kept for this sweep is skipped (it would see the same
  // points from the same place; only the nearest-in-time tie-break could differ). Translation
  // 0 = off (every image is used, the exact result). RGB at 10 fps on a robot at 0.2 m/s: frames
  // 2 cm apart, so 0.10 m keeps one in five. Rotation in (0, pi].
  double frame_prune_translation_m = 0.0;
  double frame_prune_rotation_rad = 3.0 * M_PI / 180.0;

  void validate() const;  // throws InvalidInput naming the field
};

// ---------------------------------------------------------------------------------------------
// Output

// The per-sweep refinement of the thermal camera's orientation from depth edges and what was decided
// (rc/fusion/thermal_alignment.hpp).
struct ThermalAlignment {
  // "applied"; refused: "off", "no_frames", "too_few_edges", "unconstrained", "too_large".
  std::string status = "off";
  bool applied = false;
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();  // rotation vector, camera frame
  Eigen::Vector2d shift_px = Eigen::Vector2d::Zero();      // the image shift at the profiles' mean pixel
  double sigma_px = NAN;        // 1 sigma of that shift, worst direction
  double residual_px = NAN;     // robust scale of the profile offsets after the fit
  double dilation_px[2] = {NAN, NAN};  // the laser outline's dilation in the image: along u, along v (px)
  // With the outline placed from the laser's intensities (ThermalAlignmentConfig::
  // outline_from_intensity): the fitted radius of the laser's spot in the image and the constant
  // offset of the image edge from the laser's outline (px); dilation_px is then NaN.
  double spot_radius_px = NAN, edge_bias_px = NAN;
  // With ThermalAlignmentConfig::fit_beam_offset: the laser outline's fitted offset in the beam's
  // frame (rad: along the scan plane's in-plane normal t and its normal z); NaN otherwise.
  Eigen::Vector2d beam_offset_rad{NAN, NAN};
  std::string outline = "grid";  // how the laser outline was placed: "grid" (half a step) or "intensity"
  int edge_points = 0;          // laser edge points found
  int profiles = 0;             // profiles used in the last fit
  // The last fit's profiles (for diagnostics): the edge point's grid index in the sweep, its
  // grid direction (0 along the line, 1 across lines), the image normal n (pointing away from the
  // near surface), the measured offset along n and the fit's residual there (px).
  struct Profile {
    int grid = -1, axis = 0;
    Eigen::Vector2d n = Eigen::Vector2d::Zero();
    double offset_px = NAN, residual_px = NAN;
    double incidence_rad = NAN;  // the inner neighbour's glancing_rad
    Eigen::Vector3d rotation_row = Eigen::Vector3d::Zero();  // n . J: px per rad of the camera's turn (x, y, z)
    double sigma_px = NAN;        // the offset's a-priori 1 sigma (px)
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // the edge point's projection (px)
    int frame_id = -1;            // the thermal frame measured (the one before the beam with blend_frames)
  };
  std::vector<Profile> profile_list;
  // The correction to right-multiply onto every thermal camera pose (identity unless applied).
  Isometry3d correction() const;
};

// One fused sweep: RcFusion.ice's FusedSweep as a library value. Only beams with a return are
// points; grid_index says which beam each came from.
struct FusedCloud {
  int sweep_id = -1;
  int64_t start_us = 0;  // stamp of the first beam
  int64_t end_us = 0;    // stamp of the last beam
  Isometry3d T_world_robot_start = Isometry3d::Identity();
  Isometry3d T_world_robot_end = Isometry3d::Identity();
  float hot_threshold_c = std::numeric_limits<float>::quiet_NaN();
  int lines = 0, beams = 0;  // the sweep's grid (not stored in the PLY file)

  std::vector<float> xyz_world;   // 3n, odometry world frame
  std::vector<float> xyz_sensor;  // 3n, robot frame at the beam's own stamp
  std::vector<uint8_t> rgb;       // 3n (r, g, b); 0 where FlagRgb is not set
  std::vector<float> temperature_c;  // n; NaN where FlagTemperature is not set
  std::vector<float> intensity;      // n
  std::vector<float> glancing_rad;   // n; thermal ray vs normal of the chosen (or best rejected)
                                     // view; NaN if no thermal view or no normal
  std::vector<int64_t> stamps_us;    // n; beam stamps
  std::vector<uint8_t> flags;        // n; Flag bits
  std::vector<int32_t> thermal_frame_ids;  // n; ThermalImage::frame_id used, -1 none
  std::vector<int32_t> grid_index;   // n; line * beams + beam, -1 unknown (not stored in PLY)
  ThermalAlignment thermal_alignment;  // the pipeline's thermal refinement of this sweep (not stored)

  size_t size() const { return stamps_us.size(); }
  // Resizes every column to n points (new points: NaN temperature/glancing, -1 ids, 0 elsewhere).
  void resize(size_t n);
  // Throws InvalidInput if the columns' lengths differ.
  void validate() const;
};

// Figures of the last fuse().
struct FusionStats {
  size_t beams = 0;          // beams in the sweep
  size_t points = 0;         // beams with a return
  size_t mixed = 0;          // FlagMixedEdge
  size_t mixed_by_echo = 0;  // of which flagged from a second echo (EchoMixedRule)
  size_t rgb_images = 0;     // images given / used (in time and with some point in view)
  size_t rgb_images_used = 0;
  size_t thermal_images = 0;
  size_t thermal_images_used = 0;
  size_t rgb_images_pruned = 0;      // skipped as near-duplicates (frame_prune_*)
  size_t thermal_images_pruned = 0;
  size_t with_rgb = 0;
  size_t with_temperature = 0;
  size_t occluded = 0;
  size_t glancing = 0;
  size_t too_far = 0;
  size_t thermal_edge = 0;
  size_t projections = 0;    // point-image pairs inside the image (candidates)
  size_t projected = 0;      // point-image pairs transformed (what block culling left)
  double seconds_geometry = 0;  // poses, points, edges, normals
  double seconds_images = 0;    // projection, depth buffers, assignment
  double seconds_total = 0;     // CPU time of fuse()
};

// ---------------------------------------------------------------------------------------------
// The fuser: keeps its scratch buffers between sweeps (not thread-safe; one per thread).

// The per-point kernels a Fuser runs. Both sets give byte-identical output (tests/unit/fusion).
enum class FuserKernels {
  Auto,     // Avx512 where avx512KernelsAvailable(), else Generic
  Generic,  // loops vectorised by the compiler (cloned for AVX-512, AVX2, x86-64; picked at load)
  Avx512,   // Generic with hand-written AVX-512 code in six kernels (x86-64 with AVX-512F and DQ)
};
// True if this build is for x86-64 and the CPU has AVX-512F and DQ (checked once per process).
bool avx512KernelsAvailable();

class Fuser {
 public:
  // Throws InvalidInput on an invalid rig or config, or for FuserKernels::Avx512 where
  // avx512KernelsAvailable() is false.
  Fuser(LaserRig rig, FusionConfig config = {}, FuserKernels kernels = FuserKernels::Auto);
  ~Fuser();
  Fuser(Fuser&&) noexcept;
  Fuser& operator=(Fuser&&) noexcept;

  const LaserRig& rig() const;
  const FusionConfig& config() const;
  void setConfig(const FusionConfig& config);  // validates
  FuserKernels kernels() const;                 // the set in use: Generic or Avx512

  // Fuses one sweep with the images given (any of them may be outside the sweep's time window
  // or see none of its points: they are skipped). The poses must cover the sweep (OutOfRange
  // otherwise; images whose stamp the poses do not cover are skipped unless they carry
  // T_world_camera). Throws InvalidInput on bad input (see SweepData/RgbImage/ThermalImage::
  // validate). An empty sweep (no returns) gives an empty cloud. Sets FlagHot with
  // config.hot_threshold_c or, if NaN, autoHotThreshold of the sweep's temperatures.
  FusedCloud fuse(const SweepData& sweep, const PoseBuffer& poses,
                  const std::vector<const RgbImage*>& rgb,
                  const std::vector<const ThermalImage*>& thermal);
  FusedCloud fuse(const SweepData& sweep, const PoseBuffer& poses,
                  const std::vector<RgbImage>& rgb, const std::vector<ThermalImage>& thermal);
  // The same into `out`, reusing its memory (a stream of sweeps then allocates nothing).
  void fuse(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
            const std::vector<const ThermalImage*>& thermal, FusedCloud& out);

  // For chunked fusion (fuseChunked): fuses `sweep` as fuse() does but without the binarisation
  // (no FlagHot), and appends to `out` the points of the sweep's lines [first_line, end_line),
  // their grid_index moved by grid_offset. The points of `out` stay as they are; its header
  // fields become the sweep's (as fuse() sets them). When `out` ends with at least as many points
  // as the sweep has in its lines before first_line (consecutive chunks of one sweep), the points
  // are written in place and not copied. Returns the number of points appended; throws as fuse(),
  // and InvalidInput for lines outside the sweep (out is then as it was).
  size_t fuseAppend(const SweepData& sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                    const std::vector<const ThermalImage*>& thermal, int first_line, int end_line,
                    int32_t grid_offset, FusedCloud& out);
  // The thermal fallback of chunked fusion (ChunkConfig::thermal_fallback_margin_s), right after
  // fuseAppend(sweep, poses, rgb, thermal0, ..., out): the points that call appended to `out` with
  // neither FlagTemperature nor FlagMixedEdge take the temperature that fuse(sweep, poses, {},
  // thermal) would give them, from the image pass alone over that call's geometry (its sweep's
  // points, context lines included, and so the same depth buffers; nothing of it is computed
  // again). Where that gives a point a temperature, its temperature_c, thermal_frame_ids and the
  // thermal flags (FlagTemperature, FlagGlancing, FlagTooFar, FlagThermalEdge, FlagOccluded) are
  // replaced by those; its other columns (glancing_rad included) and every other point stay.
  // `poses` must be the fuseAppend call's. lastStats() is then this pass's (seconds_geometry 0).
  // Returns the number of points given a temperature. May be called again with other images.
  // Throws InvalidInput if the last call (setConfig included) was not a fuseAppend or `out` does
  // not end with the points it appended (the size differs), and as fuse() for bad images.
  size_t fuseThermalFallback(const PoseBuffer& poses, const std::vector<const ThermalImage*>& thermal, FusedCloud& out);

  // Stage 2 alone: points, flags FlagMixedEdge, no colour or temperature.
  FusedCloud geometry(const SweepData& sweep, const PoseBuffer& poses);
  // Unit surface normals (world frame) of the last geometry()/fuse() cloud, 3n; NaN where the
  // grid gives none.
  const std::vector<float>& normals() const;

  const FusionStats& lastStats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------------------
// 4. Binarised map and victims

enum class HotThresholdMethod {
  // clamp(median + k * 1.4826 * MAD, lo, hi): hot = clearly above the background (rooms at
  // ~20 degC give lo = 28; bodies at 30-37 stand out).
  BackgroundRelative,
  // Otsu's threshold on a 0.1 degC histogram of the valid temperatures.
  Otsu,
  // Decided from the sweep's temperature histogram (decideHotThreshold): the cold-minority split
  // (halfway between Otsu's class means) if Otsu's threshold lies below the median (the scene's
  // minority is colder than its background, e.g. the board's aluminium reflecting the sky: warm
  // tape vs cold metal) AND the colder class's mean lies more than k_mad robust sigmas
  // (k_mad * 1.4826 * MAD) below the median, the margin a hot point needs above it; else
  // BackgroundRelative (the minority is warmer: people, machines, in rooms whose floor, walls and
  // ceiling differ by a degree or two, which Otsu would split between two of them).
  Auto,
};

struct HotThresholdConfig {
  HotThresholdMethod method = HotThresholdMethod::Auto;
  double k_mad = 6.0;
  double clamp_lo_c = 28.0;
  double clamp_hi_c = 34.0;
  void validate() const;
};

// What the automatic rule decided for a set of temperatures, and from what (to log it).
struct HotThresholdDecision {
  enum class Rule { Background, Otsu, ColdMinority };
  float threshold_c = NAN;
  Rule rule = Rule::Background;
  float median_c = NAN, mad_c = NAN;  // of the valid temperatures
  float otsu_c = NAN;                 // Otsu's threshold (NaN for BackgroundRelative)
  double class_mean_c[2] = {NAN, NAN};  // Otsu's classes: below, above
  double cold_fraction = NAN;         // share below Otsu's threshold
  double ashman_d = NAN;              // Otsu's classes' separation sqrt(2)|m1-m0|/sqrt(s0^2+s1^2)
  double cold_margin_c = NAN;         // median - the colder class's mean
  double background_spread_c = NAN;   // k_mad * 1.4826 * MAD: the margin it must exceed (Auto)
  size_t samples = 0;
  const char* ruleName() const;       // "background", "otsu", "cold_minority"
};
// The hot threshold and how it was decided (cfg.method). Throws InvalidInput if fewer than 10
// finite values remain.
HotThresholdDecision decideHotThreshold(const std::vector<float>& temperatures_c, const HotThresholdConfig& cfg = {});

// The automatic hot threshold of a set of temperatures (NaN entries ignored). Throws
// InvalidInput if fewer than 10 finite values remain.
float autoHotThreshold(const std::vector<float>& temperatures_c, const HotThresholdConfig& cfg = {});
// Sets FlagHot (and hot_threshold_c) for points with a valid temperature >= threshold_c; clears
// it elsewhere. threshold_c NaN: autoHotThreshold of the cloud. Returns the threshold used.
float binarise(FusedCloud& cloud, float threshold_c, const HotThresholdConfig& cfg = {});

// The body behind a victim's hot cluster (VictimConfig::body). From a camera ~0.85 m up, the 45 deg
// glancing rule keeps only the near parts of a lying person, so the hot cluster's mean is biased
// towards the camera. The laser sees the whole visible body at any angle: around the cluster, the
// local floor is fitted (a plane through the lowest points), and the cluster grows over the laser
// points that stand above that floor and below the cluster's top (plus a margin), that are not
// confidently cold (a valid temperature below the sweep's hot threshold - cold_margin_c; never one
// warmer than the room), and whose 2D cell holds no taller structure (walls, boxes, shelves; a
// sitting person's warm torso is no structure); a flat cover over one end of the body is cut off.
// The body model (BodyModel) spans people from children to tall adults in every posture of
// docs/scenes.md; with `complete` on, a grown body shorter along its main axis than the body its
// width implies (width_per_stature, at least min_stature_m) with one end bounded by observed floor
// and the other not (hidden: occluder or no data) is completed towards the hidden end.
// The victim's centre is then the centre of that body box (x, y) and half its top above the floor.
// People as the laser and the thermal camera see them: standing height (stature) from a small
// child to a tall adult; lying on the back or the belly, on the side, curled or sitting against a
// wall (docs/scenes.md, "Victims"); partly covered. Body extents scale with stature.
struct BodyModel {
  double min_stature_m = 1.0;       // children
  double max_stature_m = 1.95;      // tall adults
  double width_per_stature = 0.33;  // a lying body's width with the arms / its stature
  // No posture stands higher than sitting: the head's top at 0.51 x stature (1.0 m for 1.95 m);
  // an estimated body whose top is above this (plus 0.1 m) is no victim (a warm wall, a window).
  double sitting_top_per_stature = 0.51;
  // Every posture of every stature is thicker than this across its main axis (a curled child's
  // visible head: ~0.13 m); an estimated body thinner than this is no victim (a warm strip on a
  // wall, a pipe, a halo of a warm body on the wall behind it).
  double min_width_m = 0.08;
  // A lying child's top stands 0.13 m above the floor; an estimated body whose top is lower than
  // this is no victim (a sun-warmed floor patch, a spill).
  double min_top_m = 0.08;
  // Every posture rests on the floor with a warm part low (lying: all of it; sitting: the pelvis
  // and the torso from the floor up): a cluster whose lowest hot point stands higher than this
  // above the fitted floor is no victim (a laptop or a lamp on a table 0.75 m high).
  double max_hot_bottom_m = 0.45;
  // Every posture shows the camera warm surface above the floor (the body's top, its side): a
  // cluster whose hot points' 90th-percentile height above the fitted floor is below this is a
  // warm floor (a sun-warmed patch, a spill) and the things its body grew into, not a victim
  // ("hot_on_floor"). 0 turns the rule off. 0.026: half the lowest of any true victim found on
  // tuning 1001-1030 (1013 v1, a curled child half covered: 0.052 m; docs/victims.md).
  double min_hot_p90_m = 0.026;
  // Every posture rests on a floor the laser sees around the body: a hot cluster whose body could
  // not be estimated (no floor fitted within VictimBodyConfig::search_m and 0.6 m below it: a
  // sun-warmed window pane on a wall, a warm thing on a shelf) is no victim (require_body; with
  // the body estimate on). Tuning 1012: a sun-warmed window 0.9-2.0 m up, 0.32 m deep with the
  // drift of one sweep, passed the width rule; every true victim found on tuning 1001-1012 had
  // a body estimate.
  bool require_body = true;
  // Completion towards a hidden end (VictimBodyConfig's step 5, docs/victims.md). Off: the victims experiment
  // (docs/victims.md) scores the centre of the visible body, and completion moved it by up to
  // the whole hidden share (a cover over the legs reads as a hidden end).
  bool complete = false;
  void validate() const;  // throws InvalidInput
};

// The posture a body's oriented extent suggests (classifyPosture; docs/victims.md).
enum class Posture { Unknown, Lying, Side, Curled, Sitting };
const char* postureName(Posture p);  // "unknown", "lying", "side", "curled", "sitting"
// length: along the main axis, width: across, height: top above the floor (m). Lying covers on
// the back and prone (the laser cannot tell them apart).
Posture classifyPosture(double length_m, double width_m, double height_m);

struct VictimBodyConfig {
  bool enabled = true;
  double search_m = 1.2;          // horizontal margin around the hot cluster's box
  double floor_band_m = 0.035;    // points up to this above the fitted floor are floor
  int min_floor_points = 30;      // fewer: no body estimate (centre = hot mean)
  double top_margin_m = 0.08;     // body points at most this above the hot cluster's top
  double grow_radius_m = 0.07;    // region growing link distance
  double cold_margin_c = 3.0;
  // A cold front competes with the body's growth (step 3): points at the room's temperature
  // (a valid temperature at most cold_front_above_background_c above the neighbourhood's median)
  // in the body's height band and outside structure cells grow at the same time over points
  // without a temperature; each such point goes to the front reaching it first. A cover of debris
  // or furniture over part of a body is not grown into the body through its untempered top (every
  // body surface is warmer than the room: clothes 24+ degC in rooms of ~20). Off: it equally
  // cuts a body whose untempered part touches a cold thing (a crate at its feet) before the
  // body's own front arrives, which the footprint guard below prevents. On: on tuning buildings
  // 1001-1004 it lowered every detectable victim's error (docs/victims.md, "Tuning").
  bool cold_front = true;
  double cold_front_above_background_c = 2.0;
  // The cold front of a cold thing (its cold points linked within grow_radius_m) claims only
  // untempered points inside the thing's footprint (the 2D box of its cold points, widened by
  // grow_radius_m): a cover's top lies between its own cold faces, a body next to a cold crate
  // lies outside the crate's box.
  bool cold_front_footprint = true;
  // Clothes at the room's temperature (the generator's go down to 24 degC, a room is ~23) are a
  // cold thing to the cold front, whose points lie all over the body's own surface: the front
  // takes the body's untempered points and the body stops at its hot part (tuning 1021 v4, prone,
  // clothes reading 23.3 degC: a 0.55 m body of 1.85 m). short_regrow grows a body shorter along
  // its main axis than BodyModel::min_stature_m again from the seeds without the cold front (the
  // cold points still out), finishes it the same way (leak rules, cover trim) and keeps it if it
  // is longer and at most BodyModel::max_stature_m long. Off: on tuning 1001-1030 it found 30 of 30
  // detectable victims (27 off) and mended 1021 v4 (0.46 -> 0.13 m), but grew three detectable
  // short bodies into their covers (1016 v5 0.05 -> 0.33 m; p95 0.19 -> 0.28 m; docs/victims.md,
  // "Tuning, session 20"). A study (--short-regrow 1).
  bool short_regrow = false;
  // Warmer than the room (a valid temperature more than cold_front_above_background_c above the
  // neighbourhood's median) is never "confidently cold" (cold_margin_c below the sweep's hot
  // threshold, which the background rule puts at 28-34 degC): clothes of 24-26 degC are body.
  bool warm_is_body = true;
  // The room's temperature for the rules above (the neighbourhood's median valid temperature) is
  // at most the median of the floor band's valid temperatures (when min_floor_points of them have
  // one): where a body's clothes hold most of the neighbourhood's temperatures (a large body
  // around a small hot cluster, the face), the overall median is the clothes', and the clothes
  // would count as the room (docs/victims.md). Off: not yet measured on the tuning buildings
  // (it lets a body grow further into warm surroundings); --background-floor 1 studies it.
  bool background_floor = false;
  // A sitting person's torso stands higher than the hot cluster's top (its legs, its face): a
  // column cell (column_cell_m) holding at least warm_column_points warm points (as above) higher
  // than that top, no point at the room's temperature higher than it and nothing higher than
  // the sitting top (BodyModel: sitting_top_per_stature x max_stature_m + 0.1 m) is body, not
  // structure, and the body grows in it up to that top. A wall, a cupboard or a table leg holds
  // points at the room's temperature or rises higher.
  bool warm_columns = true;
  int warm_column_points = 3;
  // A cover over one end of the body (a blanket, debris, furniture: a box resting on the floor
  // across the body, its top flat and higher than what it covers) is cut off the body: at an end
  // of the body's main axis, consecutive slices (cover_slice_m along the axis, cells of
  // cover_slice_m across) whose cell tops spread at most cover_flat_m (80th - 20th percentile),
  // their median tops within cover_rise_m of the outermost one's, together at least
  // cover_min_length_m long and at least cover_min_width times the body's width across, rising at
  // least cover_rise_m above the median top of the 3 slices of body next to them, with at least
  // cover_min_rest_m of body left. The generator's covers rise 3-12 cm above what they cover.
  bool cover_trim = true;
  // A flat run at an end that is at least cover_wider_m wider across than the body beyond it (the
  // 90th percentile of the other slices' widths) is a cover too, risen above it or not: the
  // generator's covers span the body's whole width + 8 cm, and no end of a body is wider than
  // the rest of it. Next to a sitting person's covered legs stands the torso, higher, so the rise
  // rule alone kept the blanket (docs/victims.md).
  bool cover_wide = true;
  double cover_wider_m = 0.04;
  // A region grown past max_extent_m (VictimConfig) leaked into something else (furniture next to
  // the body, seen at glancing angles: no temperature). With warm_regrow it is grown again from
  // the same seeds over the warm points only (a valid temperature warmer than the room, as
  // warm_is_body says) and the untempered points within grow_radius_m of them, and that region is
  // the body if it stays within max_extent_m; else (or off) the hot points alone are the body.
  bool warm_regrow = true;
  double cover_slice_m = 0.04;
  double cover_flat_m = 0.03;
  double cover_min_length_m = 0.15;
  double cover_min_width = 0.8;
  double cover_rise_m = 0.02;
  double cover_min_rest_m = 0.3;
  double column_cell_m = 0.08;    // structure test cells
  double column_top_m = 1.9;      // points above this (above the floor) are ceiling: ignored
  BodyModel model;                // the sizes and shapes of people (postures, completion)
  double min_elongation = 1.6;    // main-axis length / width needed to trust the axis
  double end_probe_m = 0.35;      // how far beyond each end floor evidence is looked for
  int min_end_floor_points = 8;   // floor points beyond an end that bound it
  double open_end_ratio = 0.25;   // ... and at least this share of the other end's
  // Attached to a wall: a hot point whose column cell (column_cell_m) also holds laser points
  // just above the cluster's top (within wall_band_m above top + top_margin_m) sits on a surface
  // that goes on upwards: a wall, a cupboard's face. A cluster with more than max_wall_share of
  // its hot points there is no victim (a warm patch on a wall, a halo of a warm body in front
  // registered onto the wall behind it). A body under a table is not (the table top is higher).
  double wall_band_m = 0.3;
  double max_wall_share = 0.5;    // 1 turns the rule off
  void validate() const;          // throws InvalidInput
};

// Victims: hot points are grouped by Euclidean clustering (points closer than cluster_radius_m
// are connected; voxel grid + union-find), and a cluster is a victim if it is of human size and
// temperature.
struct VictimConfig {
  double cluster_radius_m = 0.12;
  int min_points = 30;          // hot points in the cluster (all sweeps together)
  double min_extent_m = 0.25;   // the box's largest side at least this (a hand or a cup is not a
                                // victim; the visible part of a person is larger); a smaller
                                // cluster counts if its estimated body is at least
                                // 0.5 x body.model.min_stature_m long (docs/victims.md)
  double max_extent_m = 2.2;    // every side at most this
  double max_height_m = 2.0;    // vertical side at most this
  // Temperature: mean in [min_mean_c, max_mean_c] (skin 33-35 and clothes 30-32 degC, read a
  // little lower through emissivity), peak <= max_peak_c (rejects generators, exhausts, pumps).
  double min_mean_c = 28.0;
  double max_mean_c = 36.0;  // skin 30-35 degC (+1 degC of sensor offset and drift); a 38 degC pet read 36.8, a 40 degC pump 36.9-37.0
  double max_peak_c = 45.0;
  // A hot point of a victim is at least this warm, whatever its sweep's threshold (degC). A
  // sweep with a cold minority (an open window at 2-12 degC) gets the cold-minority split
  // (HotThresholdMethod::Auto), 11-18 degC in the generated buildings' rooms of ~20 degC: 10-25 %
  // of the sweeps there flagged the floor, walls and furniture hot, and the room-sized cluster
  // (max_extent) swallowed every body in the 48 sweeps of evidence around it. 28 = the
  // background rule's lower clamp (HotThresholdConfig::clamp_lo_c): such a sweep's hot points are
  // the ones any other sweep of the room calls hot. Used by detectVictims and the body's seeds
  // and cold rule (estimateBody); FlagHot itself (the map) is left as the sweep decided.
  double min_hot_c = 28.0;
  // A body stays warm whenever the camera sees it: a cluster whose hot voxels' valid temperatures,
  // over all the sweeps detected together, are less than this share not confidently cold
  // (Victim::hot.consistency) is no victim ("inconsistent": a warm patch that one view's
  // registration put on a cold thing). 0 turns the rule off. 0.5: fixed before any building was
  // replayed with it; true victims found on tuning 1001-1030 read 0.59 and more (docs/victims.md).
  double min_hot_consistency = 0.5;
  VictimBodyConfig body;        // body extent from the laser geometry (additive; enabled)
  void validate() const;
};

// What a victim's hot points say of it beyond their temperatures (detectVictims).
struct HotEvidence {
  // Their heights above the fitted floor (floor fitted): the median and 90th percentile, and the
  // share above the floor band (VictimBodyConfig::floor_band_m).
  double height_p50_m = 0, height_p90_m = 0, raised_share = 0;
  // Whether it reads warm whenever it is seen: of the points with a valid temperature that any
  // sweep put in the 6 cm voxels holding its hot points, the share not confidently cold (at least
  // min_hot_c - body.cold_margin_c), and how many there were (a body stays warm from every view;
  // a warm patch one view's registration put on a cold thing reads the room's temperature).
  double consistency = 0;
  int observations = 0;
};

struct Victim {
  int id = 0;
  Eigen::Vector3d centroid_world = Eigen::Vector3d::Zero();  // mean of its hot points
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();          // axis-aligned box size, m
  float peak_c = 0;
  float mean_c = 0;
  int points = 0;
  std::vector<int64_t> seen_stamps_us;  // start_us of the sweeps with points in it, increasing
  // Body estimate (VictimBodyConfig); without one (disabled, too few floor points) centre_world =
  // centroid_world and body_min/max = the hot points' box.
  Eigen::Vector3d centre_world = Eigen::Vector3d::Zero();  // best estimate of the body's centre
  Eigen::Vector3d body_min = Eigen::Vector3d::Zero(), body_max = Eigen::Vector3d::Zero();  // AABB
  double floor_z = std::numeric_limits<double>::quiet_NaN();  // fitted floor under centre_world
  int body_points = 0;        // laser points of the grown body
  bool body_estimated = false;
  double completed_m = 0;     // length added towards a hidden end (0: none)
  double wall_share = 0;      // share of its hot points on a surface going on upwards (VictimBodyConfig)
  double hot_bottom_m = 0;    // its lowest hot point above the fitted floor (body estimated)
  HotEvidence hot;
  // Oriented extent of the body (main axis in the plane, across, top above the floor), m; of the
  // hot points when no body was estimated.
  double length_m = 0, width_m = 0, height_m = 0;
  Posture posture = Posture::Unknown;
  std::vector<int32_t> thermal_frame_ids;  // the frames that gave its hot points, increasing
};

// How sure a victim is, each part in [0, 1] (docs/victims.md): temperature (mean and peak inside
// the human band of VictimConfig, with a margin), shape (a body estimate of human size), evidence
// (sweeps that saw it, hot points). value = the geometric mean of the three.
struct VictimConfidence {
  double temperature = 0, shape = 0, evidence = 0, value = 0;
};
VictimConfidence victimConfidence(float mean_c, float peak_c, double length_m, double height_m, bool body_estimated,
                                  int points, size_t sweeps, const VictimConfig& cfg = {});

// Whether an estimated body can be a person (BodyModel, VictimBodyConfig): its top neither above
// a sitting person's (sitting_top_per_stature) nor below min_top_m, at least min_width_m across,
// and at most max_wall_share of its hot points on a wall. Without a body estimate: its hot box at
// least min_width_m across in the plane and, with a fitted floor, not every hot point in its band;
// with BodyModel::require_body (and the body estimate enabled) never.
bool bodyPlausible(const Victim& v, const VictimConfig& cfg = {});
// The rule of bodyPlausible that rejects v ("above_sitting", "below_min_top", "hot_on_floor", "too_thin",
// "hot_bottom_high", "on_wall"; without a body estimate "flat_on_floor", "strip_without_floor",
// "no_body"), or nullptr if it is plausible.
const char* bodyRejection(const Victim& v, const VictimConfig& cfg = {});

// A hot cluster detectVictims did not report, and the rule that dropped it (a diagnostic: why a
// person gave no victim). rule: "min_points" (fewer hot points than min_points), "min_extent",
// "max_extent", "max_height" (the hot box), "min_mean", "max_mean", "max_peak" (temperature), or
// one of bodyRejection's. The body fields of `v` are filled for the body rules only.
struct VictimRejection {
  std::string rule;
  Victim v;                         // the cluster's fields (centroid_world, extent, points, mean/peak)
  Eigen::Vector3d hot_min = Eigen::Vector3d::Zero(), hot_max = Eigen::Vector3d::Zero();  // hot box
};

// Victims among the points with FlagHot set of one or more fused sweeps (in one world frame),
// largest first; ids 0, 1, ... in that order; each candidate must pass bodyPlausible.
std::vector<Victim> detectVictims(const std::vector<const FusedCloud*>& sweeps,
                                  const VictimConfig& cfg = {});
// The same, and every cluster that was not reported with the rule that dropped it (appended to
// *rejected when not null; clusters of fewer than min_points hot points only if they hold at
// least min_rejected_points).
std::vector<Victim> detectVictims(const std::vector<const FusedCloud*>& sweeps, const VictimConfig& cfg,
                                  std::vector<VictimRejection>* rejected, int min_rejected_points = 5);
std::vector<Victim> detectVictims(const FusedCloud& sweep, const VictimConfig& cfg = {});
// The points of a sweep a later detectVictims needs (every point within body.search_m + 0.3 m,
// horizontally, of a hot point): a small cloud to keep per sweep, e.g. to accumulate victims
// across many sweeps after correcting their poses. Columns xyz_world, xyz_sensor, temperature_c,
// flags, stamps_us and thermal_frame_ids are copied (the others resized); the header fields are
// the sweep's.
FusedCloud victimEvidence(const FusedCloud& sweep, const VictimConfig& cfg = {});
// Applies T (e.g. corrected_world <- odometry_world) to xyz_world and the start/end poses.
void transformWorld(FusedCloud& cloud, const Isometry3d& T);

// ---------------------------------------------------------------------------------------------
// Fused sweep files (docs/fusion-algorithms.md, "Fused sweep file")

// FusedCloud <-> rc::io::Cloud with the header lines and vertex properties of the format.
rc::io::Cloud toIoCloud(const FusedCloud& cloud);
// Throws FormatError if the comment lacks `rc-fused-sweep 1` or a header line, or a property is
// missing. lines/beams are 0 and grid_index -1 (not stored); stamps are start_us + round(dt s).
FusedCloud fromIoCloud(const rc::io::Cloud& cloud);
// Binary little-endian PLY; throws FormatError (with the path) on I/O errors.
void writeFusedPly(const std::string& path, const FusedCloud& cloud);
FusedCloud readFusedPly(const std::string& path);
// Binary PCD (rc/io/fused_schema.hpp: x y z rgb temperature intensity flags); throws FormatError.
void writeFusedPcd(const std::string& path, const FusedCloud& cloud);
// PCD for a .pcd name (any case), else PLY.
void writeFusedCloud(const std::string& path, const FusedCloud& cloud);
// Several sweeps as one cloud (an accumulated map): points appended, grid_index -1, the header
// of the first (start) and the last (end, hot threshold), sweep_id -1.
FusedCloud concatenate(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps);

// The 12 numbers (row-major 3x4) of a pose as the header writes them, and back.
std::string poseToHeader(const Isometry3d& T);
Isometry3d poseFromHeader(const std::string& text);  // throws FormatError

}  // namespace rc::fusion
