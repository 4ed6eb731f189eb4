#include <rc/fusion/stream_fusion.hpp>
#include <rc/fusion/thermal_time_blend.hpp>

#include "pipeline_detail.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>

namespace rc::fusion {

void StreamFusionConfig::validate() const {
  fusion.validate();
  hot.validate();
  assembly.validate();
  victims.validate();
  thermal_alignment.validate();
  if (sweep_history < 1) throw InvalidInput("StreamFusionConfig.sweep_history must be >= 1");
  if (!(thermal_ambiguity_sigma_px >= 0) || !std::isfinite(thermal_ambiguity_sigma_px))
    throw InvalidInput("StreamFusionConfig.thermal_ambiguity_sigma_px must be >= 0");
  if (!(thermal_ambiguity_pan_counts >= 0) || !std::isfinite(thermal_ambiguity_pan_counts))
    throw InvalidInput("StreamFusionConfig.thermal_ambiguity_pan_counts must be >= 0");
  if (!(thermal_pan_resolution_rad > 0) || !std::isfinite(thermal_pan_resolution_rad))
    throw InvalidInput("StreamFusionConfig.thermal_pan_resolution_rad must be > 0");
  if (!(time_blend_max_gap_s > 0)) throw InvalidInput("StreamFusionConfig.time_blend_max_gap_s must be > 0");
}

namespace {

template <class ChunkedFusion>
FusedCloud fuseSweepWith(const ChunkedFusion& chunked, SweepData sweep, const PoseBuffer& poses,
                         const std::vector<const ThermalImage*>& tp, const StreamFusionConfig& cfg, float hot,
                         const LaserRig* rig = nullptr) {
  // The footprint rule reads the raw ranges and the intensities (the grid only): the ranges are
  // copied before smoothing, the intensities moved over once the fusion is done with the sweep.
  SweepData raw;
  if (cfg.smooth.enabled) {
    raw.lines = sweep.lines;
    raw.beams = sweep.beams;
    raw.ranges_m = sweep.ranges_m;
  }
  smoothRanges(sweep, cfg.smooth);
  FusedCloud cloud = chunked(sweep);  // not binarised (detail::fuseChunkedUnbinarised)
  if (cfg.smooth.enabled) raw.intensities = std::move(sweep.intensities);
  std::vector<std::pair<size_t, float>> stripped;
  detail::flagPartialFootprints(cloud, cfg.smooth.enabled ? raw : sweep, cfg.footprint, &stripped);
  // Binarised once, after the footprints: what fuseChunked's binarisation and a second one after the
  // footprints give. Where the footprints leave too few temperatures for the automatic threshold,
  // that is the threshold of the temperatures before them (the points they took keep no FlagHot).
  try {
    binarise(cloud, hot, cfg.hot);
  } catch (const InvalidInput&) {
    if (!stripped.empty() && std::isnan(hot)) {
      std::vector<float> before;
      size_t k = 0;
      for (size_t i = 0; i < cloud.size(); ++i) {
        if (k < stripped.size() && stripped[k].first == i)
          before.push_back(stripped[k++].second);
        else if (cloud.flags[i] & FlagTemperature)
          before.push_back(cloud.temperature_c[i]);
      }
      try {
        binarise(cloud, autoHotThreshold(before, cfg.hot), cfg.hot);
      } catch (const InvalidInput&) {
        // Too few before them as well: no point is hot.
      }
    }
  }
  if (cfg.time_blend && !tp.empty()) {
    TimeBlendConfig tb;
    tb.max_gap_s = cfg.time_blend_max_gap_s;
    tb.mixed_test = cfg.fusion.thermal_edge_mode == ThermalEdgeMode::Mixed;
    tb.mixed_band = cfg.fusion.thermal_mixed_band;
    tb.edge_step_c = cfg.fusion.thermal_edge_step_c;
    tb.ambiguity_sigma_px = cfg.thermal_ambiguity_sigma_px;
    tb.ambiguity_pan_sigma_rad = cfg.thermal_ambiguity_pan_counts * cfg.thermal_pan_resolution_rad / std::sqrt(12.0);
    // The pan axis (the pan frame's z) in the camera's optical frame: the same at every pan angle.
    tb.pan_axis_camera = (cfg.assembly.thermal_mount.T_pan_camera.linear().transpose() * Eigen::Vector3d::UnitZ()).normalized();
    if (cfg.thermal_alignment.enabled) {
      // The beams' frames for the outline's offset in the beam's frame (needs the laser's rig).
      std::optional<BeamFrames> frames;
      if (cfg.thermal_alignment.fit_beam_offset && rig) frames = beamFrames(sweep, poses, *rig);
      cloud.thermal_alignment =
          alignThermalToDepthEdges(cloud, sweep, poses, tp, cfg.thermal_alignment, frames ? &*frames : nullptr);
      tb.camera_correction = cloud.thermal_alignment.correction();
    }
    blendThermalInTime(cloud, poses, tp, tb);  // FlagHot follows the cloud's threshold
  }
  return cloud;
}

}  // namespace

FusedCloud fuseSweep(Fuser& fuser, SweepData sweep, const PoseBuffer& poses, const std::vector<const RgbImage*>& rp,
                     const std::vector<const ThermalImage*>& tp, const StreamFusionConfig& cfg, float hot) {
  return fuseSweepWith(
      [&](const SweepData& s) { return detail::fuseChunkedUnbinarised(fuser, s, poses, rp, tp, cfg.chunk, nullptr); },
      std::move(sweep), poses, tp, cfg, hot, &fuser.rig());
}

FusedCloud fuseSweep(const FuseFunction& fuse, SweepData sweep, const PoseBuffer& poses,
                     const std::vector<const RgbImage*>& rp, const std::vector<const ThermalImage*>& tp,
                     const StreamFusionConfig& cfg, float hot) {
  return fuseSweepWith(
      [&](const SweepData& s) { return detail::fuseChunkedUnbinarised(fuse, ThermalAgainFunction(), s, poses, rp, tp, cfg.chunk, nullptr); },
      std::move(sweep), poses, tp, cfg, hot);
}

FusedCloud fuseSweep(const FuseFunction& fuse, const ThermalAgainFunction& again, SweepData sweep,
                     const PoseBuffer& poses, const std::vector<const RgbImage*>& rp,
                     const std::vector<const ThermalImage*>& tp, const StreamFusionConfig& cfg, float hot) {
  return fuseSweepWith(
      [&](const SweepData& s) { return detail::fuseChunkedUnbinarised(fuse, again, s, poses, rp, tp, cfg.chunk, nullptr); },
      std::move(sweep), poses, tp, cfg, hot);
}

namespace {
double assemblyMargin(const StreamFusionConfig& c) {
  return c.assemble_fallback_frames && c.chunk.chunk_s > 0
             ? std::max(c.fusion.image_time_margin_s, c.chunk.thermal_fallback_margin_s)
             : c.fusion.image_time_margin_s;
}
}  // namespace

StreamFusion::StreamFusion(LaserRig rig, StreamFusionConfig cfg)
    : cfg_((cfg.validate(), std::move(cfg))),
      // StreamFusionConfig::assemble_fallback_frames (fuseChunked widens the fuser's margin the same way).
      assembler_(cfg_.assembly, assemblyMargin(cfg_), [this](const std::string& e) { status_.last_error = e; }),
      tracker_(cfg_.victims) {
  status_.hot_threshold_c = cfg_.fusion.hot_threshold_c;
  setLaserRig(rig);
}

void StreamFusion::setLaserRig(const LaserRig& rig) {
  rig.validate();
  auto f = std::make_unique<Fuser>(rig, cfg_.fusion);
  std::lock_guard<std::mutex> lock(mutex_);
  rig_ = rig;
  fuser_ = std::move(f);
}

bool StreamFusion::hasRig() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rig_.has_value();
}

void StreamFusion::addLine(LaserLineData line, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  // laser3d restarted: its sweep ids start again, so the old run's sweeps are history no longer.
  if (assembler_.addLine(std::move(line), now)) history_.clear();
}

void StreamFusion::sweepReady(int sweep_id, int lines, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  assembler_.sweepReady(sweep_id, lines, now);
}

void StreamFusion::addRgb(RgbImage image) {
  std::lock_guard<std::mutex> lock(mutex_);
  assembler_.addRgb(std::move(image));
}

void StreamFusion::addThermal(ThermalImage image, double pan_rad) {
  std::lock_guard<std::mutex> lock(mutex_);
  assembler_.addThermal(std::move(image), pan_rad);
}

void StreamFusion::addOdometry(int64_t stamp_us, const Isometry3d& T, const std::string& source, int64_t seq) {
  std::lock_guard<std::mutex> lock(mutex_);
  assembler_.addOdometry(stamp_us, T, source, seq);
}

int StreamFusion::process(Clock::time_point now, const std::function<void(const FusedCloud&)>& on_fused) {
  int done = 0;
  for (;;) {
    std::optional<AssembledSweep> a;
    Fuser* fuser = nullptr;
    float hot = NAN;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!fuser_) return done;
      a = assembler_.take(now);
      if (!a) return done;
      fuser = fuser_.get();
      hot = status_.hot_threshold_c;
    }
    // Fusion outside the lock (only this thread uses the fuser).
    std::shared_ptr<FusedCloud> cloud;
    try {
      SweepData sweep;
      for (const auto& l : a->lines) sweep.append(l);
      sweep.sweep_id = a->id;
      std::vector<const RgbImage*> rp;
      std::vector<const ThermalImage*> tp;
      for (const auto& f : a->rgb) rp.push_back(f.get());
      for (const auto& f : a->thermal) tp.push_back(f.get());
      const auto t_cpu0 = std::clock();
      cloud = std::make_shared<FusedCloud>(fuseSweep(*fuser, std::move(sweep), a->poses, rp, tp, cfg_, hot));
      cloud->sweep_id = a->id;
      const float secs = float(double(std::clock() - t_cpu0) / CLOCKS_PER_SEC);
      // Only this thread changes the tracker: read its evidence, detect outside the lock, then apply.
      std::vector<VictimTracker::CloudPtr> evidence;
      if (tracker_.accumulatesEvidence()) {
        std::lock_guard<std::mutex> lock(mutex_);
        evidence.assign(tracker_.evidence().begin(), tracker_.evidence().end());
      }
      const VictimTracker::Step step = tracker_.prepare(*cloud, std::move(evidence));
      VictimTracker::CloudPtr own = step.evidence;
      if (!own && cfg_.victim_evidence_max > 0) own = std::make_shared<FusedCloud>(rc::fusion::victimEvidence(*cloud, cfg_.victims.detection));
      std::lock_guard<std::mutex> lock(mutex_);
      history_.push_back(cloud);
      while (history_.size() > cfg_.sweep_history) history_.pop_front();
      if (cfg_.victim_evidence_max > 0) {
        evidence_log_.push_back(own);
        while (evidence_log_.size() > cfg_.victim_evidence_max) {
          evidence_log_.pop_front();
          ++status_.victim_evidence_dropped;
        }
        status_.victim_evidence_kept = int(evidence_log_.size());
      }
      assembler_.markFused(a->id);
      tracker_.apply(step, *cloud);
      ++status_.sweeps_fused;
      status_.last_sweep_id = a->id;
      status_.last_seconds = secs;
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      status_.last_error = "sweep " + std::to_string(a->id) + ": " + e.what();
      ++status_.sweeps_failed;
      continue;
    }
    ++done;
    if (on_fused) on_fused(*cloud);
  }
}

StreamFusionStatus StreamFusion::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  StreamFusionStatus s = status_;
  const AssemblyCounts& n = assembler_.counts();
  s.lines = n.lines;
  s.rgb = n.rgb;
  s.thermal = n.thermal;
  s.odometry = n.odometry;
  s.drops = assembler_.drops();
  return s;
}

std::shared_ptr<const FusedCloud> StreamFusion::last() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return history_.empty() ? nullptr : history_.back();
}

std::shared_ptr<const FusedCloud> StreamFusion::sweep(int id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : history_)
    if (c->sweep_id == id) return c;
  return nullptr;
}

std::vector<std::shared_ptr<const FusedCloud>> StreamFusion::history() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {history_.begin(), history_.end()};
}

std::vector<TrackedVictim> StreamFusion::victims() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return tracker_.victims();
}

std::vector<std::shared_ptr<const FusedCloud>> StreamFusion::keptVictimEvidence() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {evidence_log_.begin(), evidence_log_.end()};
}

std::vector<TrackedVictim> StreamFusion::victimsPlaced(const std::vector<SweepPlacement>& placements, size_t* unmatched) const {
  if (cfg_.victim_evidence_max == 0)
    throw InvalidInput("victimsPlaced: no victim evidence is kept (StreamFusionConfig.victim_evidence_max is 0)");
  const auto evidence = keptVictimEvidence();
  return trackVictimsPlaced(evidence, mapCorrections(evidence, placements, unmatched), cfg_.victims);
}

void StreamFusion::setHotThreshold(float c) {
  if (!std::isnan(c) && !(std::isfinite(c) && c >= -100 && c <= 500))
    throw InvalidInput("celsius: must be NaN (automatic) or a temperature in [-100, 500] degC, got " + std::to_string(c));
  std::lock_guard<std::mutex> lock(mutex_);
  status_.hot_threshold_c = c;
  for (auto& h : history_) {
    auto copy = std::make_shared<FusedCloud>(*h);
    try {
      binarise(*copy, c, cfg_.hot);
    } catch (const FusionError&) {
      continue;  // too few temperatures for the automatic rule: keep as it was
    }
    h = copy;
  }
  tracker_.rethreshold(c, history_, cfg_.hot);
  // The kept evidence the same way as the tracker's (VictimTracker::rethreshold): NaN takes the
  // threshold of its sweep in the history if still there, else its own.
  for (auto& e : evidence_log_) {
    float t = c;
    if (std::isnan(t)) {
      t = e->hot_threshold_c;
      for (const auto& h : history_)
        if (h->sweep_id == e->sweep_id) t = h->hot_threshold_c;
    }
    if (!std::isfinite(t)) continue;
    auto copy = std::make_shared<FusedCloud>(*e);
    binarise(*copy, t, cfg_.hot);
    e = copy;
  }
}

float StreamFusion::hotThreshold() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_.hot_threshold_c;
}

}  // namespace rc::fusion
