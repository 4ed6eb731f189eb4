#pragma once
// The fusion component's logic, free of Ice (tested in process): buffers laser lines, RGB and
// thermal frames and odometry by stamp (bounded), decides when a sweep can be fused (its lines
// complete, odometry past its end, and the image streams that exist past its end, or a timeout),
// fuses it with rc::fusion::Fuser, keeps a short history of fused sweeps and accumulates victims
// across sweeps (merged by distance).
#include "pipeline.hpp"

#include <rc/fusion/fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace rc::fusioncomp {

struct CoreConfig {
  rc::fusion::FusionConfig fusion;
  rc::fusion::VictimConfig victims;
  rc::fusion::HotThresholdConfig hot;
  SmoothConfig smooth;  // range smoothing before fusion (pipeline.hpp)
  ChunkConfig chunk;    // chunked fusion (pipeline.hpp)
  FootprintConfig footprint;  // partial footprints at depth edges (pipeline.hpp)
  // Temperatures blended between the thermal frames before and after each beam
  // (rc/fusion/thermal_time_blend.hpp; mixed band and edge step follow `fusion`).
  bool time_blend = true;
  double time_blend_max_gap_s = 0.2;
  // Odometry source: "auto" (gyro3d when present, else wheel), "gyro3d", "wheel", or any name.
  std::string odometry_source = "auto";
  double odometry_keep_s = 120.0;
  double frame_keep_s = 30.0;    // frames older than this before the newest one are dropped
  size_t max_frames = 600;       // per kind
  size_t max_pending_sweeps = 4;  // sweeps waiting for data; older ones are dropped (lastError)
  size_t max_lines_per_sweep = 20000;
  size_t sweep_history = 8;      // fused sweeps kept for getSweep
  double wait_timeout_s = 3.0;   // wall time to wait for frames/odometry after a sweep completes
  double victim_merge_m = 0.5;   // victims of successive sweeps closer than this are one
  double victim_gap_m = 0.5;     // ... or whose boxes come this close and stay of human size together
  // Victim evidence (rc::fusion::victimEvidence: the points around a sweep's hot points) of the
  // last this many sweeps is kept and the victims are detected over all of it together, so a
  // body seen in parts from several places is one body estimate. Victims whose sweeps have all
  // left the window stay as they were last estimated. 0 (or victims.body disabled) = per-sweep
  // detections merged by distance (victim_merge_m, victim_gap_m).
  size_t victim_evidence_sweeps = 48;
  // Mounts (optical frames), used for frames that carry no pose of their own.
  rc::fusion::Isometry3d T_robot_rgb = rc::fusion::Isometry3d::Identity();
  rc::fusion::PanMount thermal_mount;
  // Calibrated intrinsics overriding the ones frames carry (nullopt = the frame's).
  std::optional<rc::fusion::CameraModel> rgb_model, thermal_model;
};

struct CoreStatus {
  long long lines = 0, rgb = 0, thermal = 0, odometry = 0;
  int sweeps_fused = 0;
  int last_sweep_id = -1;
  float last_seconds = 0;
  float hot_threshold_c = 0;  // NaN: automatic
  std::string last_error;
};

// Accumulated victim (world frame of the odometry).
struct TrackedVictim {
  int id = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  float peak_c = 0, mean_c = 0;
  int points = 0;
  std::vector<int64_t> seen_stamps_us;
};

class FusionCore {
 public:
  using Clock = std::chrono::steady_clock;
  // Throws rc::fusion::InvalidInput on a bad configuration.
  FusionCore(rc::fusion::LaserRig rig, CoreConfig cfg);

  // Inputs (thread-safe). Each throws rc::fusion::InvalidInput on malformed data.
  void addLine(rc::fusion::LaserLineData line, Clock::time_point now = Clock::now());
  void sweepReady(int sweep_id, int lines, int64_t start_us, int64_t end_us, Clock::time_point now = Clock::now());
  void addRgb(rc::fusion::RgbImage image);
  void addThermal(rc::fusion::ThermalImage image, double pan_rad);
  void addOdometry(int64_t stamp_us, const rc::fusion::Isometry3d& T_odom_robot, const std::string& source);

  // Fuses every sweep that is ready (or timed out); calls on_fused for each, outside the lock.
  // Returns how many were fused.
  int process(Clock::time_point now = Clock::now(),
              const std::function<void(const rc::fusion::FusedCloud&)>& on_fused = {});

  CoreStatus status() const;
  std::shared_ptr<const rc::fusion::FusedCloud> last() const;
  std::shared_ptr<const rc::fusion::FusedCloud> sweep(int sweep_id) const;
  std::vector<std::shared_ptr<const rc::fusion::FusedCloud>> history() const;
  std::vector<TrackedVictim> victims() const;
  // NaN = automatic; otherwise must be finite in [-100, 500] (InvalidInput). Re-binarises the
  // kept sweeps and recomputes the victims from them.
  void setHotThreshold(float c);
  float hotThreshold() const;
  void setLaserRig(const rc::fusion::LaserRig& rig);
  bool hasRig() const;

 private:
  struct Pending {
    int id = -1;
    std::vector<rc::fusion::LaserLineData> lines;
    int expected_lines = -1;  // from sweepReady
    int64_t end_us = 0;
    std::optional<Clock::time_point> complete_since;
  };
  bool readyLocked(const Pending& p, Clock::time_point now, bool* timed_out) const;
  void mergeVictimsLocked(const std::vector<rc::fusion::Victim>& found, int64_t stamp);
  // Replaces the victims by `found` (detected over the evidence window starting at
  // window_start_us), keeping the ids of those within victim_merge_m of a previous one and the
  // previous victims whose sweeps all lie before the window.
  void updateVictimsLocked(const std::vector<rc::fusion::Victim>& found, int64_t window_start_us);
  bool accumulateEvidence() const;
  std::vector<rc::fusion::Victim> detectOverEvidence(
      const std::vector<std::shared_ptr<const rc::fusion::FusedCloud>>& evidence) const;
  void recomputeVictimsLocked();

  mutable std::mutex mutex_;
  std::optional<rc::fusion::LaserRig> rig_;
  CoreConfig cfg_;
  std::unique_ptr<rc::fusion::Fuser> fuser_;
  std::map<int, Pending> pending_;
  int last_line_sweep_ = -1;
  int64_t last_line_seq_ = -1;  // laser3d's line counter: going back means it restarted
  rc::fusion::PoseBuffer poses_;
  std::string odom_source_;  // the source in use
  std::deque<std::shared_ptr<const rc::fusion::RgbImage>> rgb_;
  std::deque<std::shared_ptr<const rc::fusion::ThermalImage>> thermal_;
  std::deque<std::shared_ptr<const rc::fusion::FusedCloud>> history_;
  std::deque<std::shared_ptr<const rc::fusion::FusedCloud>> evidence_;  // victim evidence per sweep
  std::vector<TrackedVictim> victims_;
  int next_victim_id_ = 0;
  CoreStatus status_;
};

}  // namespace rc::fusioncomp
