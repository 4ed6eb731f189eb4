#pragma once
// Sweep assembly for live fusion: buffers laser lines by sweep, RGB and thermal frames and
// odometry by stamp (all bounded), and decides when a sweep can be fused: its lines complete
// (the announced count, or a line of a later sweep), the odometry and every image stream that has
// delivered something past its end plus the image time margin (the frames in that margin need the
// robot's pose at their stamps); or, after the sweep completed, a wall-clock timeout during which
// every stream it waits for stayed silent (a stream that still delivers, only late, is waited for
// by stamp). It then hands out the sweep's lines with the odometry and the frames around it. What
// it drops or goes on without is counted by cause (AssemblyDrops). Not thread-safe (StreamFusion
// serialises the calls).
#include <rc/fusion/fusion.hpp>

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace rc::fusion {

struct SweepAssemblyConfig {
  // Odometry source: "auto" (gyro3d when present, else wheel), "gyro3d", "wheel", any other
  // name, or "none" (a standing scanner: the robot frame is the world frame).
  std::string odometry_source = "auto";
  double odometry_keep_s = 120.0;  // s of odometry kept
  double frame_keep_s = 30.0;      // frames older than this (s) before the newest one are dropped
  size_t max_frames = 600;         // per kind
  size_t max_pending_sweeps = 4;   // sweeps waiting for data; older ones are dropped (reported)
  size_t max_lines_per_sweep = 20000;
  // Wall time (s) after a sweep completes, and of silence of each stream it still waits for,
  // before it is fused without them (or dropped without odometry).
  double wait_timeout_s = 3.0;
  // Mounts (optical frames), used for frames that carry no pose of their own.
  Isometry3d T_robot_rgb = Isometry3d::Identity();
  PanMount thermal_mount;
  // Calibrated intrinsics overriding the ones frames carry (nullopt = the frame's).
  std::optional<CameraModel> rgb_model, thermal_model;
  void validate() const;  // throws InvalidInput naming the field
};

// Counts of the inputs received (malformed ones included).
struct AssemblyCounts {
  long long lines = 0, rgb = 0, thermal = 0, odometry = 0;
};

// What the assembler dropped or went on without, by cause. "Missed": a gap in the sender's
// counter (laser3d's line seq = the scan's, a camera's frame id, differentialrobot's odometry seq
// of the source in use), so never received (lost in IceStorm, or before). "Late": arrived after
// the sweep it belonged to was handed out. "Out of order": a stamp not after the last one kept.
struct AssemblyDrops {
  long long lines_missed = 0, lines_late = 0, lines_out_of_order = 0, lines_overflow = 0;
  long long rgb_missed = 0, rgb_late = 0, rgb_out_of_order = 0;
  long long thermal_missed = 0, thermal_late = 0, thermal_out_of_order = 0;
  long long odometry_missed = 0, odometry_late = 0;
  long long sweeps_overflow = 0;     // pending sweeps dropped for a newer one (max_pending_sweeps)
  long long sweeps_no_odometry = 0;  // timed out, and the odometry does not cover them: dropped
  long long sweeps_timed_out = 0;    // handed out after the timeout without every stream past their end
  long long total() const {
    return lines_missed + lines_late + lines_out_of_order + lines_overflow + rgb_missed + rgb_late + rgb_out_of_order +
           thermal_missed + thermal_late + thermal_out_of_order + odometry_missed + odometry_late + sweeps_overflow +
           sweeps_no_odometry + sweeps_timed_out;
  }
};

// A sweep ready to fuse, with what it needs.
struct AssembledSweep {
  int id = -1;
  std::vector<LaserLineData> lines;  // in stamp order
  PoseBuffer poses;                  // the odometry around the sweep (a sample either side)
  std::vector<std::shared_ptr<const RgbImage>> rgb;       // within the image margin of the sweep
  std::vector<std::shared_ptr<const ThermalImage>> thermal;
};

class SweepAssembler {
 public:
  using Clock = std::chrono::steady_clock;
  // image_time_margin_s: FusionConfig::image_time_margin_s (images that still count past the
  // sweep's ends). `report` receives each problem met (a dropped sweep, a restart), as text.
  // Throws InvalidInput on a bad configuration.
  SweepAssembler(SweepAssemblyConfig cfg, double image_time_margin_s, std::function<void(const std::string&)> report);

  // Each throws InvalidInput on malformed data. addLine returns true when laser3d restarted (its
  // line counter or its sweep id went back): the pending sweeps were dropped and sweep ids start
  // again.
  bool addLine(LaserLineData line, Clock::time_point now);
  void sweepReady(int sweep_id, int lines, Clock::time_point now);
  void addRgb(RgbImage image);
  void addThermal(ThermalImage image, double pan_rad);
  // seq: the sender's counter (gaps are counted as missed); < 0 when there is none.
  void addOdometry(int64_t stamp_us, const Isometry3d& T_odom_robot, const std::string& source, int64_t seq = -1);

  // The oldest pending sweep if it is ready (or timed out), removed from the pending ones;
  // nullopt when none is. A timed-out sweep whose odometry does not cover it is dropped
  // (reported) and the next one considered.
  std::optional<AssembledSweep> take(Clock::time_point now);
  // The sweep just fused: lines and sweepReady for it (or an older id) are late from now on.
  void markFused(int sweep_id) { last_fused_ = sweep_id; }

  const AssemblyCounts& counts() const { return counts_; }
  const AssemblyDrops& drops() const { return drops_; }
  const SweepAssemblyConfig& config() const { return cfg_; }

 private:
  struct Pending {
    int id = -1;
    std::vector<LaserLineData> lines;
    int expected_lines = -1;  // from sweepReady
    int64_t end_us = 0;
    std::optional<Clock::time_point> complete_since;
  };
  // A stream's progress: when it last delivered (wall time, as last seen by addLine, sweepReady
  // or take, which are given it), its sender's last counter.
  struct Stream {
    Clock::time_point last_arrival{};
    int64_t last_id = -1;
    int64_t late_before_us = INT64_MIN;  // data stamped before this arrive too late
  };
  // Counts a gap in the sender's counter and notes the arrival; returns the gap.
  void arrived(Stream& s, int64_t id, long long& missed);
  bool ready(const Pending& p, Clock::time_point now, bool* timed_out) const;
  bool late(int sweep_id) const { return last_fused_ && sweep_id <= *last_fused_; }

  SweepAssemblyConfig cfg_;
  int64_t margin_us_;
  std::function<void(const std::string&)> report_;
  std::map<int, Pending> pending_;
  std::optional<int> last_fused_;
  int last_line_sweep_ = -1;
  int64_t last_line_seq_ = -1;  // laser3d's line counter: going back means it restarted
  PoseBuffer poses_;
  std::string odom_source_;  // the source in use
  std::deque<std::shared_ptr<const RgbImage>> rgb_;
  std::deque<std::shared_ptr<const ThermalImage>> thermal_;
  AssemblyCounts counts_;
  AssemblyDrops drops_;
  Clock::time_point last_now_{};
  Stream line_stream_, rgb_stream_, thermal_stream_, odom_stream_;
};

}  // namespace rc::fusion
