#pragma once
// The mapping pipeline: fused sweeps in, a consistent trajectory and a global map out.
//
// Each sweep is registered to a local map of the last keyframes, seeded by the odometry motion
// since the previous sweep (or, in mode icp, by no motion and a fan of yaw guesses). A sweep
// that moved or turned enough becomes a keyframe: a pose-graph node with an odometry edge
// (information from the odometry covariance, or the motion model below) and an ICP edge
// (information from the ICP Hessian). In mode icp_odometry_loop, keyframes close to an older
// one in the current estimate are registered to it; a pair whose ICP fitness and RMSE pass is a
// loop edge, and the graph is optimised (Ceres).
//
// Motion within a sweep (deskew): fusion places every beam by the odometry at its stamp, so
// wheels or tracks that slip while the sweep is taken (a flipper climbing an edge moves the
// base at a fraction of the track speed) bend the sweep: its later part lands where the
// odometry, not the robot, went. After a sweep's registration, its time slices are registered
// to the same local map from the sweep's pose, each slice's correction is blended with a prior
// of no correction (information-weighted), and every point is moved by the correction
// interpolated at its stamp; the sweep's pose is the corrected one at its start. A sweep is
// tried only when it fits worse than its neighbours, and the correction is kept only when the
// corrected sweep fits the local map clearly better (DeskewConfig).
#include <rc/mapping/keyframes.hpp>
#include <rc/mapping/pose_graph.hpp>
#include <rc/mapping/registrar.hpp>
#include <rc/mapping/sweep.hpp>
#include <rc/mapping/voxel_map.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rc::mapping {

enum class MapperMode { Icp, Odometry, IcpOdometry, IcpOdometryLoop };
const char* modeName(MapperMode m);
MapperMode parseMode(const std::string& s);  // throws std::invalid_argument naming the choices

struct OdometryMotionModel {
  // Standard deviations of one keyframe-to-keyframe motion of d metres and a turn of a rad.
  double xy_per_m = 0.03;          // along and across the motion
  double xy_min_m = 0.003;
  double yaw_per_rad = 0.03;
  double yaw_per_m = 0.02;
  double yaw_min_rad = 0.002;
  double z_m = 0.01;               // a planar base's z, roll and pitch
  double roll_pitch_rad = 0.005;
  // Covariance (x y z roll pitch yaw) of a motion D in the start frame.
  Matrix6d covariance(const Eigen::Isometry3d& D) const;
  void validate() const;
};

// Correction of the motion within a sweep (the header's "Motion within a sweep").
struct DeskewConfig {
  bool enabled = true;
  double slice_s = 1.0;              // time slices registered on their own, s, > 0
  int min_slice_points = 200;        // a slice with fewer registration points gives no correction
  // 1 sigma of the odometry's translation error within a sweep that a slice's information is
  // weighed against: directions a slice constrains poorly keep the odometry's shape. The
  // attitude is not corrected (the gyro holds it within a sweep).
  double prior_translation_m = 0.05;
  double max_slice_correction_m = 0.3;  // a slice's correction beyond this is a wrong fit, > 0
  // The corrected sweep is kept only if, registered again, its inlier RMSE is at least this
  // share below the rigid sweep's (and its fitness no lower): a sweep that did not bend keeps
  // its shape, [0, 1).
  double min_rmse_gain = 0.05;
  // A sweep over which the odometry moved less than this (and turned less than min_turn_rad)
  // keeps its shape: a standing robot's wheels do not slip.
  double min_motion_m = 0.02;
  double min_turn_rad = 0.05;
  // Slices are registered only for a sweep whose rigid inlier RMSE exceeds this multiple of the
  // median of the last recent_sweeps accepted sequential registrations (a bent sweep fits worse
  // than its neighbours); 0 = every moving sweep (twice the mapper's CPU).
  double trigger_rmse_ratio = 1.1;
  int recent_sweeps = 5;  // >= 1
  void validate() const;  // throws std::invalid_argument naming the field
};

struct MapperConfig {
  MapperMode mode = MapperMode::IcpOdometryLoop;
  RegistrationSettings registration;
  double map_voxel_m = 0.03;     // global map resolution, > 0
  double max_range_m = 0;        // > 0: drop points farther from the sensor frame's origin
  int submap_keyframes = 3;      // local map = the last N keyframes, >= 1
  KeyframeRule keyframes;
  // A registration is accepted when converged with fitness >= min_fitness and RMSE <= max_rmse.
  double min_fitness = 0.3;
  double max_rmse_m = 0.06;
  // Mode icp: yaw offsets (rad) tried around the no-motion guess; the best accepted result wins.
  std::vector<double> icp_yaw_seeds_rad = {0.0, 0.3, -0.3, 0.6, -0.6, 0.9, -0.9, 1.2, -1.2, 1.5, -1.5};
  OdometryMotionModel odometry;
  // ICP edge information = scale * Hessian / max(rmse, floor)^2: neighbouring residuals are
  // correlated, so the raw Hessian is overconfident.
  double icp_information_scale = 0.1;
  double icp_sigma_floor_m = 0.01;
  // Loop closure (mode icp_odometry_loop).
  double loop_radius_m = 1.5;       // candidates within this distance in the current estimate
  int loop_min_gap = 5;             // keyframes between a candidate and the new one
  int loop_max_candidates = 3;      // tried per new keyframe (nearest first)
  double loop_min_fitness = 0.5;
  double loop_max_rmse_m = 0.04;
  double loop_max_correction_m = 0.5;   // ICP may move the estimate at most this much
  double loop_max_correction_rad = 0.35;
  double loop_robust_scale = 3.0;   // Cauchy scale on the whitened loop error
  int optimizer_iterations = 50;
  DeskewConfig deskew;
  // The map's temperature per surface element across the keyframes' voxels (voxel_map.hpp).
  SurfaceTemperatureConfig surface_temperature;
  void validate() const;  // throws std::invalid_argument
};

struct SweepPose {
  int sweep_id = 0;
  int64_t stamp_us = 0;
  bool keyframe = false;
  Eigen::Isometry3d T_world_robot_odometry = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_world_robot = Eigen::Isometry3d::Identity();
};

struct RegistrationReport {
  int source_sweep_id = -1;
  int target_sweep_id = -1;  // the keyframe whose local map was the target
  bool loop = false;
  bool accepted = false;
  RegistrationOutcome outcome;
};

struct AddResult {
  SweepPose pose;
  std::optional<RegistrationReport> report;
  int loop_closures_added = 0;
  bool optimized = false;
  // Deskew: per slice registered, its mean stamp (s since the sweep's start), the correction its
  // registration found and the one applied (translation only, after the prior) (rx ry rz tx ty
  // tz, rad and m, the sweep frame), and its fit; the largest correction of a point (m) relative
  // to the sweep's corrected start pose (0 when no slice gave one).
  struct SliceCorrection {
    double t_s = 0;
    Vector6d found = Vector6d::Zero(), applied = Vector6d::Zero();
    double fitness = 0, rmse_m = 0;
    bool accepted = false;
  };
  std::vector<SliceCorrection> deskew_slices;
  double deskew_max_m = 0;
  // The corrected sweep registered again (its fit), and whether it was kept (it fit better).
  double deskew_rmse_m = 0, deskew_fitness = 0;
  bool deskewed = false;
  std::string warning;  // e.g. "registration rejected: fitness 0.12 < 0.3; kept the odometry guess"
};

class Mapper {
 public:
  // registrar may be null in mode odometry; otherwise it is required (std::invalid_argument).
  Mapper(MapperConfig config, std::shared_ptr<Registrar> registrar);
  // Throws MappingError for an unusable sweep (empty, invalid); the mapper is unchanged then.
  AddResult addSweep(const Sweep& sweep);
  void reset();

  const MapperConfig& config() const { return cfg_; }
  std::vector<SweepPose> poses() const;        // every sweep, in order of arrival
  std::vector<SweepPose> keyframePoses() const;
  int sweepsAdded() const { return int(sweeps_.size()); }
  int keyframes() const { return int(keyframes_.size()); }
  int loopClosures() const { return loops_; }
  int revision() const { return revision_; }  // bumps on every change of poses or map
  const std::optional<RegistrationReport>& lastReport() const { return last_report_; }
  const PoseGraph& graph() const { return graph_; }
  // The global map from the keyframes at their current poses (cached per revision), with the
  // temperature rule of config().surface_temperature.
  const MapPoints& map() const;

 private:
  struct Keyframe {
    int sweep_id = 0;
    int64_t stamp_us = 0;
    Eigen::Isometry3d T_odom = Eigen::Isometry3d::Identity();
    RegistrationCloud reg_cloud;  // down-sampled, sweep frame
    std::shared_ptr<const PreparedCloud> prepared;
    std::shared_ptr<VoxelMap> local_map;  // map voxels, sweep frame
  };
  struct SweepRecord {
    int sweep_id = 0;
    int64_t stamp_us = 0;
    Eigen::Isometry3d T_odom;
    int keyframe = 0;                 // index of the reference keyframe
    Eigen::Isometry3d T_kf_sweep;     // pose relative to it
    bool is_keyframe = false;
  };
  std::shared_ptr<const PreparedCloud> submap(int last_kf, int count_before, int count_after) const;
  Eigen::Isometry3d kfPose(int k) const { return graph_.node(k); }
  Matrix6d icpInformation(const RegistrationOutcome& r) const;
  bool acceptable(const RegistrationOutcome& r, double min_fitness, double max_rmse) const;
  int closeLoops(int n, AddResult& out);
  // Deskew of an accepted sweep (points in its frame, stamps in s since its start): moves pts and
  // returns the correction of the sweep's start pose E(0) (T_now becomes T_now * E(0)).
  Eigen::Isometry3d deskew(std::vector<Eigen::Vector3f>& pts, const std::vector<float>& temps, const std::vector<double>& t_s,
                           const Eigen::Isometry3d& T_kf_sweep, AddResult& out) const;

  MapperConfig cfg_;
  std::shared_ptr<Registrar> reg_;
  std::vector<Keyframe> keyframes_;
  std::vector<SweepRecord> sweeps_;
  PoseGraph graph_;
  Eigen::Isometry3d T_prev_ = Eigen::Isometry3d::Identity(), T_odom_prev_ = Eigen::Isometry3d::Identity();
  int since_kf_ = 0;
  int loops_ = 0;
  int revision_ = 0;
  std::optional<RegistrationReport> last_report_;
  std::vector<double> recent_rmse_m_;  // accepted sequential registrations, newest last (deskew trigger)
  // Local-map cache for sequential registration.
  mutable int submap_for_ = -1;  // keyframe the cached local map ends at
  mutable std::shared_ptr<const PreparedCloud> submap_cache_;
  mutable int map_revision_ = -1;
  mutable MapPoints map_cache_;
};

}  // namespace rc::mapping
