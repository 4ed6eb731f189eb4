#pragma once
// The laser's placement on the robot (laser_mount_placement.hpp) from a drive, as
// `rc-calibrate laser-placement` runs it (the wide-area experiment forms its pairs in process with
// the same PlacementMotions): the hand-eye pairs collected from the mapper's results, and the rig
// corrected by the estimate.
//
// Pairs: for every sweep the mapper takes, the odometry's pose of the robot at the sweep's start
// is kept; an accepted sequential registration (not a loop closure) of sweep j against keyframe
// i's local map gives one pair: odometry T_i^-1 T_j (A) and the registration's T_target_source (B).
// Each pair is taken between the two sweeps' mean-stamp frames (MotionPair::target_start_mid,
// source_start_mid): the odometry's motion from a sweep's start to the mean stamp of its beams,
// interpolated in the odometry stream given with addOdometry (as the wide-area experiment does).
//
// Correction: with the estimate X (B X = X A: the sweeps' frame as placed, from the true robot's)
// the head moves to X^-1 T_robot_head, and with it every mount calibrated against the laser (the
// RGB camera, the thermal camera's pan table), which keeps their relation to the laser.
#include <rc/calibration/laser_mount_placement.hpp>

#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace rc::calibration {

class PlacementMotions {
 public:
  // One odometry reading (T_odom_robot at stamp_us), as the fusion is fed it. Readings out of
  // stamp order are put in order; a non-finite pose throws CalibrationError (InvalidInput).
  void addOdometry(int64_t stamp_us, const Eigen::Isometry3d& T_odom_robot);
  // The odometry's pose at stamp_us: interpolated between the readings around it (translation
  // linear, rotation slerp), the first or last reading outside them. Identity with none.
  Eigen::Isometry3d odometryAt(int64_t stamp_us) const;
  // A sweep the mapper took, in the order taken: its id and T_world_robot_odometry at its start.
  void addSweep(int sweep_id, const Eigen::Isometry3d& T_world_robot_odometry);
  // The sweep's beams' stamps (and its start): its motion start -> mean stamp from the odometry
  // added so far (odometryAt(start)^-1 odometryAt(mean)), used by the pairs that involve it.
  // Without it (no beams, or no odometry yet) the sweep's pairs take it at its start (identity).
  void addSweepStamps(int sweep_id, int64_t start_us, const std::vector<int64_t>& stamps_us);
  // An accepted sequential registration of sweep `source_id` against the local map of keyframe
  // `target_id` (T_target_source). Both sweeps must have been added (else false, nothing kept).
  bool addRegistration(int source_id, int target_id, const Eigen::Isometry3d& T_target_source);
  // One rc::mapping::Mapper::addSweep result (rc::mapping::AddResult): its sweep, and its
  // registration when accepted and not a loop closure. A template so that rc_calibration does
  // not link the mapper.
  template <class AddResult>
  void addMapperResult(const AddResult& r) {
    addSweep(r.pose.sweep_id, r.pose.T_world_robot_odometry);
    addRegistrationOf(r);
  }
  // The same with the fused sweep the mapper was given (rc::fusion::FusedCloud: start_us and
  // its points' stamps_us), so that the pairs are taken between mean-stamp frames.
  template <class AddResult, class FusedCloud>
  void addMapperResult(const AddResult& r, const FusedCloud& c) {
    addSweep(r.pose.sweep_id, r.pose.T_world_robot_odometry);
    addSweepStamps(r.pose.sweep_id, c.start_us, c.stamps_us);
    addRegistrationOf(r);
  }
  const std::vector<MotionPair>& pairs() const { return pairs_; }
  int sweeps() const { return int(odometry_.size()); }
  int rejected() const { return rejected_; }  // sequential registrations the mapper refused
  int loops() const { return loops_; }        // loop-closure registrations (not pairs)
  // Totals over the pairs' odometry: the rotation angle (rad) and the translation (m).
  double turnedRad() const;
  double drivenM() const;
  void clear();

 private:
  template <class AddResult>
  void addRegistrationOf(const AddResult& r) {
    if (!r.report) return;
    if (r.report->loop) ++loops_;
    else if (!r.report->accepted) ++rejected_;
    else addRegistration(r.pose.sweep_id, r.report->target_sweep_id, r.report->outcome.T_target_source);
  }
  std::map<int, Eigen::Isometry3d> odometry_;                    // sweep id -> T_world_robot at its start
  std::map<int, Eigen::Isometry3d> start_mid_;                   // sweep id -> T_start_mid
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> odom_stream_;  // (stamp_us, T_odom_robot), in stamp order
  std::vector<MotionPair> pairs_;
  int rejected_ = 0, loops_ = 0;
};

// The mounts that move with the laser's placement (robot frame).
struct LaserPlacedMounts {
  Eigen::Isometry3d T_robot_head = Eigen::Isometry3d::Identity();  // Rig.RobotFromHead
  Eigen::Isometry3d T_robot_rgb = Eigen::Isometry3d::Identity();   // Rig.Camera.RobotFromCamera (body)
  Eigen::Isometry3d T_robot_pan = Eigen::Isometry3d::Identity();   // Rig.Thermal.RobotFromPan
};

// Every mount moved by C on the robot (C * T). With C = X^-1 this corrects the placement error X.
LaserPlacedMounts placeMounts(const LaserPlacedMounts& mounts, const Eigen::Isometry3d& C);

// A rig file (etc/rigs/*.conf, rc::geometry::PropertiesFile) corrected by X: `out_path` gets
// every line of `in_path` as it is, with Rig.RobotFromHead, Rig.Camera.RobotFromCamera and
// Rig.Thermal.RobotFromPan set to placeMounts(before, X^-1) (in place where the file has them,
// appended where it leaves them at their defaults), and `comment` (one '#' line each) at the top.
// out_path may be in_path. Throws rc::geometry::RigError naming the file and key for an
// unreadable rig, std::runtime_error when out_path cannot be written.
struct RigCorrection {
  LaserPlacedMounts before, after;
};
RigCorrection correctRigFile(const std::string& in_path, const std::string& out_path, const Eigen::Isometry3d& X,
                             const std::vector<std::string>& comment = {});

// Writes `out_path` as every line of the rig file `in_path`, with each key of `values` set to its
// value (in place where the file has it, once; appended where it does not) and `comment` (one '#'
// line each) at the top. out_path may be in_path. Throws rc::geometry::RigError when in_path cannot
// be read, std::runtime_error when out_path cannot be written. (correctRigFile and
// rc-calibrate pan-bundle write their estimates through it.)
void rewriteRigKeys(const std::string& in_path, const std::string& out_path,
                    const std::vector<std::pair<std::string, std::string>>& values,
                    const std::vector<std::string>& comment = {});

}  // namespace rc::calibration
