#include <rc/fusion/sweep_assembler.hpp>

#include <algorithm>
#include <cmath>

namespace rc::fusion {

void SweepAssemblyConfig::validate() const {
  if (!(wait_timeout_s >= 0)) throw InvalidInput("SweepAssemblyConfig.wait_timeout_s must be >= 0");
  if (odometry_source.empty()) throw InvalidInput("SweepAssemblyConfig.odometry_source must not be empty");
  if (!(odometry_keep_s > 0)) throw InvalidInput("SweepAssemblyConfig.odometry_keep_s must be > 0");
  if (!(frame_keep_s >= 0)) throw InvalidInput("SweepAssemblyConfig.frame_keep_s must be >= 0");
  if (max_frames < 1) throw InvalidInput("SweepAssemblyConfig.max_frames must be >= 1");
  if (max_pending_sweeps < 1) throw InvalidInput("SweepAssemblyConfig.max_pending_sweeps must be >= 1");
  if (max_lines_per_sweep < 1) throw InvalidInput("SweepAssemblyConfig.max_lines_per_sweep must be >= 1");
}

SweepAssembler::SweepAssembler(SweepAssemblyConfig cfg, double image_time_margin_s,
                               std::function<void(const std::string&)> report)
    : cfg_(std::move(cfg)),
      margin_us_(int64_t(image_time_margin_s * 1e6)),
      report_(std::move(report)),
      poses_(cfg_.odometry_keep_s) {
  cfg_.validate();
  if (!report_) report_ = [](const std::string&) {};
}

void SweepAssembler::arrived(Stream& s, int64_t id, long long& missed) {
  if (id >= 0) {
    if (s.last_id >= 0 && id > s.last_id + 1) missed += id - s.last_id - 1;
    if (id > s.last_id) s.last_id = id;
  }
  s.last_arrival = last_now_;
}

bool SweepAssembler::addLine(LaserLineData line, Clock::time_point now) {
  if (line.ranges_m.empty() || line.joint_rad.size() != line.ranges_m.size() ||
      (!line.intensities.empty() && line.intensities.size() != line.ranges_m.size()))
    throw InvalidInput("line " + std::to_string(line.seq) + ": rangesM, jointRad (and intensities) must have the same, non-zero length");
  ++counts_.lines;
  last_now_ = std::max(last_now_, now);
  bool restarted = false;
  // laser3d restarted: its sweep ids start again from 0, so the sweeps of the old run are no
  // longer late, and unfinished ones are dropped. Seen as its line counter going back, or (when
  // the counter is the hardware's, which a restart of laser3d alone does not reset, as with the
  // simulator) as a sweep id going back: in one run of laser3d the ids only grow, and IceStorm
  // delivers the lines in order.
  const bool seq_back = line.seq < last_line_seq_;
  const bool sweep_back = line.sweep_id >= 0 && line.sweep_id < last_line_sweep_;
  if (seq_back || sweep_back) {
    report_(seq_back ? "laser3d restarted (line " + std::to_string(line.seq) + " after " +
                           std::to_string(last_line_seq_) + "): sweep ids start again"
                     : "laser3d restarted (sweep " + std::to_string(line.sweep_id) + " after sweep " +
                           std::to_string(last_line_sweep_) + "): sweep ids start again");
    pending_.clear();
    last_fused_.reset();
    last_line_sweep_ = -1;
    line_stream_ = Stream{};
    restarted = true;
  }
  last_line_seq_ = line.seq;
  arrived(line_stream_, line.seq, drops_.lines_missed);
  const int id = line.sweep_id;
  // A line of a later sweep (or outside any sweep) completes the sweeps before it.
  for (auto& [pid, p] : pending_)
    if ((id < 0 || pid < id) && !p.complete_since) p.complete_since = now;
  if (id >= 0) last_line_sweep_ = std::max(last_line_sweep_, id);
  if (id < 0) return restarted;
  auto it = pending_.find(id);
  if (it == pending_.end()) {
    if (late(id)) {  // already fused: a late line
      ++drops_.lines_late;
      return restarted;
    }
    if (pending_.size() >= cfg_.max_pending_sweeps) {
      ++drops_.sweeps_overflow;
      report_("dropped sweep " + std::to_string(pending_.begin()->first) + ": its frames or odometry never arrived");
      pending_.erase(pending_.begin());
    }
    it = pending_.emplace(id, Pending{}).first;
    it->second.id = id;
  }
  auto& p = it->second;
  if (p.lines.size() >= cfg_.max_lines_per_sweep) {
    ++drops_.lines_overflow;
    return restarted;
  }
  if (!p.lines.empty() && line.stamp_us <= p.lines.back().stamp_us) {  // duplicate or out of order
    ++drops_.lines_out_of_order;
    return restarted;
  }
  p.end_us = std::max(p.end_us, int64_t(line.stamp_us + std::llround(line.beam_time_s * 1e6 * double(line.ranges_m.size() - 1))));
  p.lines.push_back(std::move(line));
  if (p.expected_lines >= 0 && int(p.lines.size()) >= p.expected_lines && !p.complete_since) p.complete_since = now;
  return restarted;
}

void SweepAssembler::sweepReady(int sweep_id, int lines, Clock::time_point now) {
  last_now_ = std::max(last_now_, now);
  auto it = pending_.find(sweep_id);
  if (it == pending_.end()) {
    if (late(sweep_id)) return;
    it = pending_.emplace(sweep_id, Pending{}).first;
    it->second.id = sweep_id;
  }
  it->second.expected_lines = std::max(0, lines);
  if (int(it->second.lines.size()) >= lines || last_line_sweep_ > sweep_id) it->second.complete_since = now;
  // Even if some lines were lost, the sweep is over: give the rest a moment and a timeout.
  if (!it->second.complete_since) it->second.complete_since = now;
}

void SweepAssembler::addRgb(RgbImage image) {
  if (cfg_.rgb_model) {
    if (cfg_.rgb_model->width != image.model.width || cfg_.rgb_model->height != image.model.height)
      throw InvalidInput("RGB frame is " + std::to_string(image.model.width) + "x" + std::to_string(image.model.height) +
                         " but the calibration is for " + std::to_string(cfg_.rgb_model->width) + "x" +
                         std::to_string(cfg_.rgb_model->height));
    image.model = *cfg_.rgb_model;
  }
  image.T_robot_camera = cfg_.T_robot_rgb;
  image.validate();
  auto p = std::make_shared<const RgbImage>(std::move(image));
  ++counts_.rgb;
  arrived(rgb_stream_, p->frame_id, drops_.rgb_missed);
  if (!rgb_.empty() && p->stamp_us <= rgb_.back()->stamp_us) {
    ++drops_.rgb_out_of_order;
    return;
  }
  if (p->stamp_us < rgb_stream_.late_before_us) ++drops_.rgb_late;  // kept for the sweeps after
  rgb_.push_back(p);
  while (rgb_.size() > cfg_.max_frames || (rgb_.front()->stamp_us < p->stamp_us - int64_t(cfg_.frame_keep_s * 1e6)))
    rgb_.pop_front();
}

void SweepAssembler::addThermal(ThermalImage image, double pan_rad) {
  if (!std::isfinite(pan_rad)) throw InvalidInput("thermal frame " + std::to_string(image.frame_id) + ": panRad is not finite");
  if (cfg_.thermal_model) {
    if (cfg_.thermal_model->width != image.model.width || cfg_.thermal_model->height != image.model.height)
      throw InvalidInput("thermal frame size differs from the calibration's");
    image.model = *cfg_.thermal_model;
  }
  image.T_robot_camera = cfg_.thermal_mount.T_robot_camera(pan_rad);
  image.validate();
  auto p = std::make_shared<const ThermalImage>(std::move(image));
  ++counts_.thermal;
  arrived(thermal_stream_, p->frame_id, drops_.thermal_missed);
  if (!thermal_.empty() && p->stamp_us <= thermal_.back()->stamp_us) {
    ++drops_.thermal_out_of_order;
    return;
  }
  if (p->stamp_us < thermal_stream_.late_before_us) ++drops_.thermal_late;
  thermal_.push_back(p);
  while (thermal_.size() > cfg_.max_frames || (thermal_.front()->stamp_us < p->stamp_us - int64_t(cfg_.frame_keep_s * 1e6)))
    thermal_.pop_front();
}

void SweepAssembler::addOdometry(int64_t stamp_us, const Isometry3d& T, const std::string& source, int64_t seq) {
  ++counts_.odometry;
  const std::string& want = cfg_.odometry_source;
  if (want == "none") return;  // a standing scanner: the robot frame is the world frame
  if (want == "auto") {
    // gyro3d when present: the first gyro3d sample switches the buffer over for good.
    if (source == "gyro3d" && odom_source_ != "gyro3d") {
      odom_source_ = "gyro3d";
      poses_.clear();
      odom_stream_.last_id = -1;
    } else if (odom_source_.empty()) {
      odom_source_ = source;
    }
    if (source != odom_source_) return;
  } else if (source != want) {
    return;
  } else {
    odom_source_ = source;
  }
  arrived(odom_stream_, seq, drops_.odometry_missed);
  if (stamp_us < odom_stream_.late_before_us) ++drops_.odometry_late;
  poses_.add(stamp_us, T);  // throws InvalidInput on a non-finite pose; older stamps are ignored
}

bool SweepAssembler::ready(const Pending& p, Clock::time_point now, bool* timed_out) const {
  *timed_out = false;
  if (!p.complete_since || p.lines.empty()) return false;
  const int64_t end = p.end_us;
  const bool odom_ok = cfg_.odometry_source == "none" || poses_.latestUs() >= end + margin_us_;
  // A stream that has delivered something must also have passed the sweep's end (plus the
  // margin in which images still count); a stream that never delivered is not waited for.
  const bool rgb_ok = rgb_.empty() || rgb_.back()->stamp_us >= end + margin_us_;
  const bool th_ok = thermal_.empty() || thermal_.back()->stamp_us >= end + margin_us_;
  const bool lines_ok = p.expected_lines < 0 || int(p.lines.size()) >= p.expected_lines || last_line_sweep_ > p.id;
  if (odom_ok && rgb_ok && th_ok && lines_ok) return true;
  // Timed out only when every stream still waited for has been silent for the timeout too: one
  // that delivers, late, is waited for by stamp.
  const auto timeout = std::chrono::duration<double>(cfg_.wait_timeout_s);
  const auto silent = [&](const Stream& s) { return now - s.last_arrival > timeout; };
  if ((odom_ok || silent(odom_stream_)) && (rgb_ok || silent(rgb_stream_)) && (th_ok || silent(thermal_stream_)) &&
      (lines_ok || silent(line_stream_)) && now - *p.complete_since > timeout) {
    *timed_out = true;
    return true;
  }
  return false;
}

std::optional<AssembledSweep> SweepAssembler::take(Clock::time_point now) {
  last_now_ = std::max(last_now_, now);
  for (;;) {
    if (pending_.empty()) return std::nullopt;
    auto it = pending_.begin();
    bool timed_out = false;
    if (!ready(it->second, now, &timed_out)) return std::nullopt;
    Pending p = std::move(it->second);
    pending_.erase(it);
    AssembledSweep out;
    out.id = p.id;
    out.poses = PoseBuffer(cfg_.odometry_keep_s);
    const int64_t t0 = p.lines.front().stamp_us, t1 = p.end_us;
    const int64_t margin = margin_us_;
    // The odometry around the sweep (one sample before and after, so it brackets it).
    if (cfg_.odometry_source == "none") {
      out.poses.add(t0 - margin, Isometry3d::Identity());
      out.poses.add(t1 + margin, Isometry3d::Identity());
    }
    const auto& s = poses_.samples();
    for (size_t i = 0; i < s.size(); ++i) {
      const bool next_in = i + 1 < s.size() && s[i + 1].stamp_us >= t0 - margin;
      const bool prev_in = i > 0 && s[i - 1].stamp_us <= t1 + margin;
      if ((s[i].stamp_us >= t0 - margin || next_in) && (s[i].stamp_us <= t1 + margin || prev_in))
        out.poses.add(s[i].stamp_us, s[i].T_world_robot);
    }
    for (const auto& f : rgb_)
      if (f->stamp_us >= t0 - margin && f->stamp_us <= t1 + margin) out.rgb.push_back(f);
    for (const auto& f : thermal_)
      if (f->stamp_us >= t0 - margin && f->stamp_us <= t1 + margin) out.thermal.push_back(f);
    if (timed_out && !out.poses.covers(t0, t1)) {
      ++drops_.sweeps_no_odometry;
      report_("sweep " + std::to_string(p.id) + " dropped: odometry does not cover [" + std::to_string(t0) + ", " +
              std::to_string(t1) + "] us (have " +
              (poses_.empty() ? std::string("none")
                              : "[" + std::to_string(poses_.earliestUs()) + ", " + std::to_string(poses_.latestUs()) + "]") +
              ")");
      continue;
    }
    if (timed_out) {
      ++drops_.sweeps_timed_out;
      report_("sweep " + std::to_string(p.id) + " fused after the timeout: the streams fell silent before they passed " +
              std::to_string(t1 + margin) + " us");
    }
    // What arrives from now on stamped within this sweep's window came too late for it.
    for (Stream* st : {&rgb_stream_, &thermal_stream_, &odom_stream_})
      st->late_before_us = std::max(st->late_before_us, t1 + margin);
    out.lines = std::move(p.lines);
    return out;
  }
}

}  // namespace rc::fusion
