#include "core.hpp"

#include <algorithm>
#include <ctime>
#include <cmath>

namespace fu = rc::fusion;

namespace rc::fusioncomp {

FusionCore::FusionCore(fu::LaserRig rig, CoreConfig cfg) : cfg_(std::move(cfg)), poses_(cfg_.odometry_keep_s) {
  cfg_.fusion.validate();
  cfg_.victims.validate();
  cfg_.hot.validate();
  if (!(cfg_.wait_timeout_s >= 0)) throw fu::InvalidInput("wait_timeout_s must be >= 0");
  if (!(cfg_.victim_merge_m > 0)) throw fu::InvalidInput("victim_merge_m must be > 0");
  if (cfg_.sweep_history < 1) throw fu::InvalidInput("sweep_history must be >= 1");
  if (cfg_.odometry_source.empty()) throw fu::InvalidInput("odometry_source must not be empty");
  status_.hot_threshold_c = cfg_.fusion.hot_threshold_c;
  setLaserRig(rig);
}

void FusionCore::setLaserRig(const fu::LaserRig& rig) {
  rig.validate();
  auto f = std::make_unique<fu::Fuser>(rig, cfg_.fusion);
  std::lock_guard<std::mutex> lock(mutex_);
  rig_ = rig;
  fuser_ = std::move(f);
}

bool FusionCore::hasRig() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return rig_.has_value();
}

void FusionCore::addLine(fu::LaserLineData line, Clock::time_point now) {
  if (line.ranges_m.empty() || line.joint_rad.size() != line.ranges_m.size() ||
      (!line.intensities.empty() && line.intensities.size() != line.ranges_m.size()))
    throw fu::InvalidInput("line " + std::to_string(line.seq) + ": rangesM, jointRad (and intensities) must have the same, non-zero length");
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.lines;
  // laser3d restarted (its line counter went back): its sweep ids start again from 0, so the
  // sweeps of the old run are history for getSweep no longer, and unfinished ones are dropped.
  if (line.seq < last_line_seq_) {
    status_.last_error = "laser3d restarted (line " + std::to_string(line.seq) + " after " +
                         std::to_string(last_line_seq_) + "): sweep ids start again";
    pending_.clear();
    history_.clear();
    last_line_sweep_ = -1;
  }
  last_line_seq_ = line.seq;
  const int id = line.sweep_id;
  // A line of a later sweep (or outside any sweep) completes the sweeps before it.
  for (auto& [pid, p] : pending_)
    if ((id < 0 || pid < id) && !p.complete_since) p.complete_since = now;
  if (id >= 0) last_line_sweep_ = std::max(last_line_sweep_, id);
  if (id < 0) return;
  auto it = pending_.find(id);
  if (it == pending_.end()) {
    if (!history_.empty() && id <= history_.back()->sweep_id) return;  // already fused: late line
    if (pending_.size() >= cfg_.max_pending_sweeps) {
      status_.last_error = "dropped sweep " + std::to_string(pending_.begin()->first) + ": its frames or odometry never arrived";
      pending_.erase(pending_.begin());
    }
    it = pending_.emplace(id, Pending{}).first;
    it->second.id = id;
  }
  auto& p = it->second;
  if (p.lines.size() >= cfg_.max_lines_per_sweep) return;
  if (!p.lines.empty() && line.stamp_us <= p.lines.back().stamp_us) return;  // duplicate or out of order
  p.end_us = std::max(p.end_us, int64_t(line.stamp_us + std::llround(line.beam_time_s * 1e6 * double(line.ranges_m.size() - 1))));
  p.lines.push_back(std::move(line));
  if (p.expected_lines >= 0 && int(p.lines.size()) >= p.expected_lines && !p.complete_since) p.complete_since = now;
}

void FusionCore::sweepReady(int sweep_id, int lines, int64_t, int64_t, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = pending_.find(sweep_id);
  if (it == pending_.end()) {
    if (!history_.empty() && sweep_id <= history_.back()->sweep_id) return;
    it = pending_.emplace(sweep_id, Pending{}).first;
    it->second.id = sweep_id;
  }
  it->second.expected_lines = std::max(0, lines);
  if (int(it->second.lines.size()) >= lines || last_line_sweep_ > sweep_id) it->second.complete_since = now;
  // Even if some lines were lost, the sweep is over: give the rest a moment and a timeout.
  if (!it->second.complete_since) it->second.complete_since = now;
}

void FusionCore::addRgb(fu::RgbImage image) {
  if (cfg_.rgb_model) {
    if (cfg_.rgb_model->width != image.model.width || cfg_.rgb_model->height != image.model.height)
      throw fu::InvalidInput("RGB frame is " + std::to_string(image.model.width) + "x" + std::to_string(image.model.height) +
                             " but the calibration is for " + std::to_string(cfg_.rgb_model->width) + "x" +
                             std::to_string(cfg_.rgb_model->height));
    image.model = *cfg_.rgb_model;
  }
  image.T_robot_camera = cfg_.T_robot_rgb;
  image.validate();
  auto p = std::make_shared<const fu::RgbImage>(std::move(image));
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.rgb;
  if (!rgb_.empty() && p->stamp_us <= rgb_.back()->stamp_us) return;
  rgb_.push_back(p);
  while (rgb_.size() > cfg_.max_frames || (rgb_.front()->stamp_us < p->stamp_us - int64_t(cfg_.frame_keep_s * 1e6)))
    rgb_.pop_front();
}

void FusionCore::addThermal(fu::ThermalImage image, double pan_rad) {
  if (!std::isfinite(pan_rad)) throw fu::InvalidInput("thermal frame " + std::to_string(image.frame_id) + ": panRad is not finite");
  if (cfg_.thermal_model) {
    if (cfg_.thermal_model->width != image.model.width || cfg_.thermal_model->height != image.model.height)
      throw fu::InvalidInput("thermal frame size differs from the calibration's");
    image.model = *cfg_.thermal_model;
  }
  image.T_robot_camera = cfg_.thermal_mount.T_robot_camera(pan_rad);
  image.validate();
  auto p = std::make_shared<const fu::ThermalImage>(std::move(image));
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.thermal;
  if (!thermal_.empty() && p->stamp_us <= thermal_.back()->stamp_us) return;
  thermal_.push_back(p);
  while (thermal_.size() > cfg_.max_frames || (thermal_.front()->stamp_us < p->stamp_us - int64_t(cfg_.frame_keep_s * 1e6)))
    thermal_.pop_front();
}

void FusionCore::addOdometry(int64_t stamp_us, const fu::Isometry3d& T, const std::string& source) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++status_.odometry;
  const std::string& want = cfg_.odometry_source;
  if (want == "none") return;  // a standing scanner: the robot frame is the world frame
  if (want == "auto") {
    // gyro3d when present: the first gyro3d sample switches the buffer over for good.
    if (source == "gyro3d" && odom_source_ != "gyro3d") {
      odom_source_ = "gyro3d";
      poses_.clear();
    } else if (odom_source_.empty()) {
      odom_source_ = source;
    }
    if (source != odom_source_) return;
  } else if (source != want) {
    return;
  } else {
    odom_source_ = source;
  }
  poses_.add(stamp_us, T);  // throws InvalidInput on a non-finite pose; older stamps are ignored
}

bool FusionCore::readyLocked(const Pending& p, Clock::time_point now, bool* timed_out) const {
  *timed_out = false;
  if (!p.complete_since || p.lines.empty()) return false;
  const int64_t end = p.end_us;
  const int64_t margin = int64_t(cfg_.fusion.image_time_margin_s * 1e6);
  const bool odom_ok = cfg_.odometry_source == "none" || poses_.latestUs() >= end;
  // A stream that has delivered something must also have passed the sweep's end (plus the
  // margin in which images still count); a stream that never delivered is not waited for.
  const bool rgb_ok = rgb_.empty() || rgb_.back()->stamp_us >= end + margin;
  const bool th_ok = thermal_.empty() || thermal_.back()->stamp_us >= end + margin;
  const bool lines_ok = p.expected_lines < 0 || int(p.lines.size()) >= p.expected_lines || last_line_sweep_ > p.id;
  if (odom_ok && rgb_ok && th_ok && lines_ok) return true;
  if (now - *p.complete_since > std::chrono::duration<double>(cfg_.wait_timeout_s)) {
    *timed_out = true;
    return true;
  }
  return false;
}

int FusionCore::process(Clock::time_point now, const std::function<void(const fu::FusedCloud&)>& on_fused) {
  int done = 0;
  for (;;) {
    Pending p;
    fu::PoseBuffer poses(cfg_.odometry_keep_s);
    std::vector<std::shared_ptr<const fu::RgbImage>> rgb;
    std::vector<std::shared_ptr<const fu::ThermalImage>> th;
    fu::Fuser* fuser = nullptr;
    float hot = NAN;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!fuser_ || pending_.empty()) return done;
      auto it = pending_.begin();
      bool timed_out = false;
      if (!readyLocked(it->second, now, &timed_out)) return done;
      p = std::move(it->second);
      pending_.erase(it);
      const int64_t t0 = p.lines.front().stamp_us, t1 = p.end_us;
      const int64_t margin = int64_t(cfg_.fusion.image_time_margin_s * 1e6);
      // The odometry around the sweep (one sample before and after, so it brackets it).
      if (cfg_.odometry_source == "none") {
        poses.add(t0 - margin, fu::Isometry3d::Identity());
        poses.add(t1 + margin, fu::Isometry3d::Identity());
      }
      const auto& s = poses_.samples();
      for (size_t i = 0; i < s.size(); ++i) {
        const bool next_in = i + 1 < s.size() && s[i + 1].stamp_us >= t0 - margin;
        const bool prev_in = i > 0 && s[i - 1].stamp_us <= t1 + margin;
        if ((s[i].stamp_us >= t0 - margin || next_in) && (s[i].stamp_us <= t1 + margin || prev_in))
          poses.add(s[i].stamp_us, s[i].T_world_robot);
      }
      for (const auto& f : rgb_)
        if (f->stamp_us >= t0 - margin && f->stamp_us <= t1 + margin) rgb.push_back(f);
      for (const auto& f : thermal_)
        if (f->stamp_us >= t0 - margin && f->stamp_us <= t1 + margin) th.push_back(f);
      fuser = fuser_.get();
      hot = status_.hot_threshold_c;
      if (timed_out && !poses.covers(t0, t1)) {
        status_.last_error = "sweep " + std::to_string(p.id) + " dropped: odometry does not cover [" +
                             std::to_string(t0) + ", " + std::to_string(t1) + "] us (have " +
                             (poses_.empty() ? std::string("none")
                                             : "[" + std::to_string(poses_.earliestUs()) + ", " + std::to_string(poses_.latestUs()) + "]") +
                             ")";
        continue;
      }
    }
    // Fusion outside the lock (only this thread uses the fuser).
    std::shared_ptr<fu::FusedCloud> cloud;
    try {
      fu::SweepData sweep;
      for (const auto& l : p.lines) sweep.append(l);
      sweep.sweep_id = p.id;
      std::vector<const fu::RgbImage*> rp;
      std::vector<const fu::ThermalImage*> tp;
      for (const auto& f : rgb) rp.push_back(f.get());
      for (const auto& f : th) tp.push_back(f.get());
      const auto t_cpu0 = std::clock();
      const fu::SweepData raw = cfg_.smooth.enabled ? sweep : fu::SweepData{};
      smoothRanges(sweep, cfg_.smooth);
      cloud = std::make_shared<fu::FusedCloud>(fuseChunked(*fuser, sweep, poses, rp, tp, cfg_.chunk, hot, cfg_.hot));
      if (flagPartialFootprints(*cloud, cfg_.smooth.enabled ? raw : sweep, cfg_.footprint) > 0) {
        try {
          fu::binarise(*cloud, hot, cfg_.hot);
        } catch (const fu::InvalidInput&) {
        }
      }
      if (cfg_.time_blend && !tp.empty()) {
        fu::TimeBlendConfig tb;
        tb.max_gap_s = cfg_.time_blend_max_gap_s;
        tb.mixed_test = cfg_.fusion.thermal_edge_mode == fu::ThermalEdgeMode::Mixed;
        tb.mixed_band = cfg_.fusion.thermal_mixed_band;
        tb.edge_step_c = cfg_.fusion.thermal_edge_step_c;
        fu::blendThermalInTime(*cloud, poses, tp, tb);  // FlagHot follows the cloud's threshold
      }
      cloud->sweep_id = p.id;
      const float secs = float(double(std::clock() - t_cpu0) / CLOCKS_PER_SEC);
      std::vector<fu::Victim> found;
      std::vector<std::shared_ptr<const fu::FusedCloud>> window;
      if (accumulateEvidence()) {
        // Only this thread changes evidence_: read it, detect outside the lock, then publish.
        auto ev = std::make_shared<fu::FusedCloud>(fu::victimEvidence(*cloud, cfg_.victims));
        {
          std::lock_guard<std::mutex> lock(mutex_);
          window.assign(evidence_.begin(), evidence_.end());
        }
        if (ev->size() > 0) window.push_back(ev);
        while (window.size() > cfg_.victim_evidence_sweeps) window.erase(window.begin());
        found = detectOverEvidence(window);
      } else {
        try {
          found = fu::detectVictims(*cloud, cfg_.victims);
        } catch (const fu::FusionError&) {
        }
      }
      std::lock_guard<std::mutex> lock(mutex_);
      history_.push_back(cloud);
      while (history_.size() > cfg_.sweep_history) history_.pop_front();
      if (accumulateEvidence()) {
        evidence_.assign(window.begin(), window.end());
        updateVictimsLocked(found, evidence_.empty() ? cloud->start_us : evidence_.front()->start_us);
      } else {
        mergeVictimsLocked(found, cloud->start_us);
      }
      ++status_.sweeps_fused;
      status_.last_sweep_id = p.id;
      status_.last_seconds = secs;
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      status_.last_error = "sweep " + std::to_string(p.id) + ": " + e.what();
      continue;
    }
    ++done;
    if (on_fused) on_fused(*cloud);
  }
}

void FusionCore::mergeVictimsLocked(const std::vector<fu::Victim>& found, int64_t stamp) {
  // A detection joins a tracked victim if their centroids are within victim_merge_m, or their
  // boxes come within victim_gap_m of each other and together stay of human size (parts of one
  // body seen from different places: torso and head from here, the legs from there).
  auto gap = [](const Eigen::Vector3d& alo, const Eigen::Vector3d& ahi, const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi) {
    return (alo - bhi).cwiseMax(blo - ahi).cwiseMax(0.0).norm();
  };
  auto human = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const Eigen::Vector3d e = hi - lo;
    return std::max(e.x(), e.y()) <= cfg_.victims.max_extent_m && e.z() <= cfg_.victims.max_height_m;
  };
  auto join = [&](TrackedVictim& t, const Eigen::Vector3d& c, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                  float peak, float mean, int points, const std::vector<int64_t>& stamps) {
    const double w0 = t.points, w1 = points, w = std::max(1.0, w0 + w1);
    t.centroid = (w0 * t.centroid + w1 * c) / w;
    t.mean_c = float((w0 * t.mean_c + w1 * mean) / w);
    t.min = t.min.cwiseMin(lo);
    t.max = t.max.cwiseMax(hi);
    t.peak_c = std::max(t.peak_c, peak);
    t.points += points;
    for (int64_t s : stamps)
      if (std::find(t.seen_stamps_us.begin(), t.seen_stamps_us.end(), s) == t.seen_stamps_us.end()) t.seen_stamps_us.push_back(s);
    std::sort(t.seen_stamps_us.begin(), t.seen_stamps_us.end());
  };
  for (const auto& v : found) {
    // Position and box: the body estimate (rc::fusion::Victim::centre_world, body_min/max: the
    // laser points connected to the hot cluster), which equals the hot points' mean and box when
    // the library could not estimate a body.
    const Eigen::Vector3d& centre = v.centre_world;
    const Eigen::Vector3d lo = v.body_min, hi = v.body_max;
    TrackedVictim* best = nullptr;
    double best_d = 1e9;
    for (auto& t : victims_) {
      const double d = (t.centroid - centre).norm();
      const bool near = d <= cfg_.victim_merge_m ||
                        (gap(t.min, t.max, lo, hi) <= cfg_.victim_gap_m && human(t.min.cwiseMin(lo), t.max.cwiseMax(hi)));
      if (near && d < best_d) {
        best_d = d;
        best = &t;
      }
    }
    if (!best) {
      TrackedVictim t;
      t.id = next_victim_id_++;
      t.centroid = centre;
      t.min = lo;
      t.max = hi;
      t.peak_c = v.peak_c;
      t.mean_c = v.mean_c;
      t.points = v.points;
      t.seen_stamps_us = {stamp};
      victims_.push_back(std::move(t));
      continue;
    }
    join(*best, centre, lo, hi, v.peak_c, v.mean_c, v.points, {stamp});
    // The grown victim may now touch another tracked one: fold those in too.
    for (bool again = true; again;) {
      again = false;
      for (size_t k = 0; k < victims_.size(); ++k) {
        TrackedVictim& o = victims_[k];
        if (&o == best) continue;
        if ((o.centroid - best->centroid).norm() <= cfg_.victim_merge_m ||
            (gap(o.min, o.max, best->min, best->max) <= cfg_.victim_gap_m &&
             human(o.min.cwiseMin(best->min), o.max.cwiseMax(best->max)))) {
          TrackedVictim other = o;
          const int keep_id = best->id;
          victims_.erase(victims_.begin() + long(k));
          for (auto& t : victims_)
            if (t.id == keep_id) best = &t;
          join(*best, other.centroid, other.min, other.max, other.peak_c, other.mean_c, other.points, other.seen_stamps_us);
          again = true;
          break;
        }
      }
    }
  }
}

bool FusionCore::accumulateEvidence() const {
  // One body's hot clusters are merged through their body estimates: without them, the old
  // per-sweep merging by distance and gap.
  return cfg_.victim_evidence_sweeps > 0 && cfg_.victims.body.enabled;
}

std::vector<fu::Victim> FusionCore::detectOverEvidence(const std::vector<std::shared_ptr<const fu::FusedCloud>>& evidence) const {
  std::vector<const fu::FusedCloud*> ptrs;
  for (const auto& e : evidence) ptrs.push_back(e.get());
  if (ptrs.empty()) return {};
  try {
    return fu::detectVictims(ptrs, cfg_.victims);
  } catch (const fu::FusionError&) {
    return {};
  }
}

void FusionCore::updateVictimsLocked(const std::vector<fu::Victim>& found, int64_t window_start_us) {
  std::vector<TrackedVictim> next;
  std::vector<char> used(victims_.size(), 0);
  for (const auto& v : found) {
    TrackedVictim t;
    t.centroid = v.centre_world;
    t.min = v.body_min;
    t.max = v.body_max;
    t.peak_c = v.peak_c;
    t.mean_c = v.mean_c;
    t.points = v.points;
    t.seen_stamps_us = v.seen_stamps_us;
    int best = -1;
    double best_d = cfg_.victim_merge_m;
    for (size_t k = 0; k < victims_.size(); ++k) {
      const double d = (victims_[k].centroid - t.centroid).norm();
      if (!used[k] && d <= best_d) {
        best_d = d;
        best = int(k);
      }
    }
    if (best >= 0) {
      used[size_t(best)] = 1;
      t.id = victims_[size_t(best)].id;
      // Sightings from before the window are still sightings.
      for (int64_t s : victims_[size_t(best)].seen_stamps_us)
        if (s < window_start_us) t.seen_stamps_us.push_back(s);
      std::sort(t.seen_stamps_us.begin(), t.seen_stamps_us.end());
      t.seen_stamps_us.erase(std::unique(t.seen_stamps_us.begin(), t.seen_stamps_us.end()), t.seen_stamps_us.end());
    } else {
      t.id = next_victim_id_++;
    }
    next.push_back(std::move(t));
  }
  for (size_t k = 0; k < victims_.size(); ++k)
    if (!used[k] && !victims_[k].seen_stamps_us.empty() && victims_[k].seen_stamps_us.back() < window_start_us)
      next.push_back(victims_[k]);  // its evidence has left the window: kept as last estimated
  std::sort(next.begin(), next.end(), [](const TrackedVictim& a, const TrackedVictim& b) { return a.id < b.id; });
  victims_ = std::move(next);
}

void FusionCore::recomputeVictimsLocked() {
  victims_.clear();
  next_victim_id_ = 0;
  if (accumulateEvidence()) {
    updateVictimsLocked(detectOverEvidence({evidence_.begin(), evidence_.end()}),
                        evidence_.empty() ? 0 : evidence_.front()->start_us);
    return;
  }
  for (const auto& c : history_) {
    try {
      mergeVictimsLocked(fu::detectVictims(*c, cfg_.victims), c->start_us);
    } catch (const fu::FusionError&) {
    }
  }
}

CoreStatus FusionCore::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_;
}

std::shared_ptr<const fu::FusedCloud> FusionCore::last() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return history_.empty() ? nullptr : history_.back();
}

std::shared_ptr<const fu::FusedCloud> FusionCore::sweep(int id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& c : history_)
    if (c->sweep_id == id) return c;
  return nullptr;
}

std::vector<std::shared_ptr<const fu::FusedCloud>> FusionCore::history() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {history_.begin(), history_.end()};
}

std::vector<TrackedVictim> FusionCore::victims() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return victims_;
}

void FusionCore::setHotThreshold(float c) {
  if (!std::isnan(c) && !(std::isfinite(c) && c >= -100 && c <= 500))
    throw fu::InvalidInput("celsius: must be NaN (automatic) or a temperature in [-100, 500] degC, got " + std::to_string(c));
  std::lock_guard<std::mutex> lock(mutex_);
  status_.hot_threshold_c = c;
  for (auto& h : history_) {
    auto copy = std::make_shared<fu::FusedCloud>(*h);
    try {
      fu::binarise(*copy, c, cfg_.hot);
    } catch (const fu::FusionError&) {
      continue;  // too few temperatures for the automatic rule: keep as it was
    }
    h = copy;
  }
  // The evidence with the same threshold (the automatic one: its sweep's, while kept).
  for (auto& e : evidence_) {
    float t = c;
    if (std::isnan(t)) {
      t = e->hot_threshold_c;
      for (const auto& h : history_)
        if (h->sweep_id == e->sweep_id) t = h->hot_threshold_c;
    }
    if (!std::isfinite(t)) continue;
    auto copy = std::make_shared<fu::FusedCloud>(*e);
    fu::binarise(*copy, t, cfg_.hot);
    e = copy;
  }
  recomputeVictimsLocked();
}

float FusionCore::hotThreshold() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return status_.hot_threshold_c;
}

}  // namespace rc::fusioncomp
