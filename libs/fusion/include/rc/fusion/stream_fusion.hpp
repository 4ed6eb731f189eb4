#pragma once
// Live fusion of streamed sweeps, as the fusion component runs it (and the wide-area experiment
// in process): the SweepAssembler gathers each sweep with its odometry and frames; a ready
// sweep is smoothed (pipeline.hpp), fused chunk by chunk with rc::fusion::Fuser, its partial
// footprints flagged, its temperatures blended between frames in time (thermal_time_blend.hpp)
// and binarised; a short history of fused sweeps is kept and the VictimTracker accumulates the
// victims. Thread-safe: inputs may come from several threads while one thread calls process().
#include <rc/fusion/fusion.hpp>
#include <rc/fusion/pipeline.hpp>
#include <rc/fusion/sweep_assembler.hpp>
#include <rc/fusion/thermal_alignment.hpp>
#include <rc/fusion/victim_tracker.hpp>

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace rc::fusion {

struct StreamFusionConfig {
  FusionConfig fusion;
  HotThresholdConfig hot;
  SmoothConfig smooth;        // range smoothing before fusion
  ChunkConfig chunk;          // chunked fusion
  FootprintConfig footprint;  // partial footprints at depth edges
  // Temperatures blended between the thermal frames before and after each beam (max gap in s;
  // mixed band and edge step follow `fusion`).
  bool time_blend = true;
  double time_blend_max_gap_s = 0.2;
  // The thermal camera's orientation refined per sweep from the laser's depth edges against the
  // thermal image's edges (thermal_alignment.hpp), applied through the time blend's resampling
  // (so only with time_blend); the decision is in FusedCloud::thermal_alignment.
  ThermalAlignmentConfig thermal_alignment;
  // The time blend's ambiguity rule (thermal_time_blend.hpp, TimeBlendConfig::ambiguity_sigma_px):
  // px of registration uncertainty within which a sample's class is not trusted. 0 = off.
  double thermal_ambiguity_sigma_px = 0.0;
  // The pan table's share (TimeBlendConfig::ambiguity_pan_sigma_rad), in counts of the pan
  // encoder: the rule takes thermal_ambiguity_pan_counts * thermal_pan_resolution_rad / sqrt(12)
  // along the image direction a pan turn moves each sample (a reading of one count leaves the
  // true angle uniform within it), about the mount's pan axis (assembly.thermal_mount). 0 = off.
  double thermal_ambiguity_pan_counts = 0.0;
  double thermal_pan_resolution_rad = 2 * 3.14159265358979323846 / 4096;  // the pan encoder's count (rad)
  // The frames a sweep is assembled with: false = within fusion.image_time_margin_s (0.5 s) of
  // it; true = within chunk.thermal_fallback_margin_s (2.5 s) where chunked fusion runs the
  // thermal fallback, so that the fallback reaches as far past a sweep's end as inside it (a sweep
  // then waits for the streams to pass its end + 2.5 s). Off as shipped (docs/thermal-coverage.md).
  bool assemble_fallback_frames = false;
  size_t sweep_history = 8;  // fused sweeps kept for sweep()
  // Every fused sweep's victim evidence (victimEvidence, empty ones included) kept for
  // victimsPlaced(), at most this many sweeps (the oldest are dropped and counted in
  // StreamFusionStatus::victim_evidence_dropped; their victims are then missing from
  // victimsPlaced()). 0 = none kept (victimsPlaced() refuses). 512 sweeps of 5 s: 43 min; the
  // evidence averaged 2.8 MB a sweep on tuning building 1008 (up to 9.5 MB): about 1.4 GB.
  size_t victim_evidence_max = 512;
  SweepAssemblyConfig assembly;
  VictimTrackerConfig victims;
  void validate() const;  // throws InvalidInput naming the field
};

// Every step the live fusion runs on one assembled sweep (StreamFusion::process calls it): range
// smoothing, chunked fusion, partial footprints (on the raw ranges), binarisation, the thermal
// alignment and the time blend. hot_threshold_c NaN = automatic. bench_fusion times this call.
FusedCloud fuseSweep(Fuser& fuser, SweepData sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                     const std::vector<const ThermalImage*>& thermal, const StreamFusionConfig& cfg,
                     float hot_threshold_c);
// The same steps with another fusion in place of the Fuser (bench_fusion's OpenCV baseline).
FusedCloud fuseSweep(const FuseFunction& fuse, SweepData sweep, const PoseBuffer& poses,
                     const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                     const StreamFusionConfig& cfg, float hot_threshold_c);
// ... and the thermal fallback onto each chunk's geometry by `again` (pipeline.hpp).
FusedCloud fuseSweep(const FuseFunction& fuse, const ThermalAgainFunction& again, SweepData sweep,
                     const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                     const std::vector<const ThermalImage*>& thermal, const StreamFusionConfig& cfg,
                     float hot_threshold_c);

struct StreamFusionStatus {
  long long lines = 0, rgb = 0, thermal = 0, odometry = 0;
  int sweeps_fused = 0;
  int last_sweep_id = -1;
  float last_seconds = 0;     // CPU time of the last sweep's fusion
  float hot_threshold_c = 0;  // NaN: automatic
  std::string last_error;
  AssemblyDrops drops;        // what the assembly dropped or went on without, by cause
  int sweeps_failed = 0;      // handed out but not fused (an error, in last_error)
  int victim_evidence_kept = 0;     // sweeps' victim evidence kept for victimsPlaced()
  int victim_evidence_dropped = 0;  // ... dropped, oldest first, at victim_evidence_max
};

class StreamFusion {
 public:
  using Clock = std::chrono::steady_clock;
  // Throws InvalidInput on a bad configuration or rig.
  StreamFusion(LaserRig rig, StreamFusionConfig cfg);

  // Inputs (thread-safe). Each throws InvalidInput on malformed data.
  void addLine(LaserLineData line, Clock::time_point now = Clock::now());
  void sweepReady(int sweep_id, int lines, Clock::time_point now = Clock::now());
  void addRgb(RgbImage image);
  void addThermal(ThermalImage image, double pan_rad);
  void addOdometry(int64_t stamp_us, const Isometry3d& T_odom_robot, const std::string& source, int64_t seq = -1);

  // Fuses every sweep that is ready (or timed out); calls on_fused for each, outside the lock.
  // Returns how many were fused. A sweep that fails is reported in status().last_error.
  int process(Clock::time_point now = Clock::now(), const std::function<void(const FusedCloud&)>& on_fused = {});

  StreamFusionStatus status() const;
  std::shared_ptr<const FusedCloud> last() const;
  std::shared_ptr<const FusedCloud> sweep(int sweep_id) const;
  std::vector<std::shared_ptr<const FusedCloud>> history() const;
  std::vector<TrackedVictim> victims() const;
  // Every kept sweep's victim evidence, oldest first (odometry frame).
  std::vector<std::shared_ptr<const FusedCloud>> keptVictimEvidence() const;
  // The victims in the map frame: trackVictimsPlaced over the kept evidence, each sweep moved by
  // the correction mapCorrections gives it from `placements` (the mapper's pose of every mapped
  // sweep), with this fusion's tracker configuration; *unmatched counts the sweeps the mapper had
  // no pose for (placed by the nearest in time). Runs outside the lock (CPU: a tracker replay).
  // Throws InvalidInput when victim_evidence_max is 0, placements is empty while sweeps were
  // fused, or a pose is not rigid.
  std::vector<TrackedVictim> victimsPlaced(const std::vector<SweepPlacement>& placements, size_t* unmatched = nullptr) const;
  // NaN = automatic; otherwise must be finite in [-100, 500] (InvalidInput). Re-binarises the
  // kept sweeps and recomputes the victims from them.
  void setHotThreshold(float c);
  float hotThreshold() const;
  void setLaserRig(const LaserRig& rig);
  bool hasRig() const;

 private:
  mutable std::mutex mutex_;
  StreamFusionConfig cfg_;
  std::optional<LaserRig> rig_;
  std::unique_ptr<Fuser> fuser_;
  StreamFusionStatus status_;
  SweepAssembler assembler_;
  std::deque<std::shared_ptr<const FusedCloud>> history_;
  std::deque<std::shared_ptr<const FusedCloud>> evidence_log_;  // victim evidence per sweep
  VictimTracker tracker_;
};

}  // namespace rc::fusion
