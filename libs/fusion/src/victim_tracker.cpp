#include <rc/fusion/victim_tracker.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

namespace rc::fusion {

namespace {
// A tracked victim's estimate from a detection: the body's centre and box, temperatures, hot
// points, extent, posture and evidence (not its sightings).
void estimateFrom(TrackedVictim& t, const Victim& v) {
  t.centroid = v.centre_world;
  t.min = v.body_min;
  t.max = v.body_max;
  t.peak_c = v.peak_c;
  t.mean_c = v.mean_c;
  t.points = v.points;
  t.length_m = v.length_m;
  t.width_m = v.width_m;
  t.height_m = v.height_m;
  t.posture = v.posture;
  t.body_points = v.body_points;
  t.body_estimated = v.body_estimated;
  t.thermal_frame_ids = v.thermal_frame_ids;
  t.hot = v.hot;
}
// `to` (sorted, no repeats) with `from` added, still sorted without repeats.
template <class T>
void addSorted(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
  std::sort(to.begin(), to.end());
  to.erase(std::unique(to.begin(), to.end()), to.end());
}
}  // namespace

void VictimTrackerConfig::validate() const {
  detection.validate();
  if (!(merge_m > 0)) throw InvalidInput("VictimTrackerConfig.merge_m must be > 0");
  if (!(gap_m >= 0)) throw InvalidInput("VictimTrackerConfig.gap_m must be >= 0");
  if (min_sightings < 1) throw InvalidInput("VictimTrackerConfig.min_sightings must be >= 1");
  if (!(min_confidence >= 0 && min_confidence <= 1)) throw InvalidInput("VictimTrackerConfig.min_confidence must be in [0, 1]");
}

std::vector<TrackedVictim> VictimTracker::victims() const {
  std::vector<TrackedVictim> out;
  for (const auto& t : victims_)
    if (t.confirmed) out.push_back(t);
  return out;
}

void VictimTracker::score(TrackedVictim& t) const {
  t.confidence = victimConfidence(t.mean_c, t.peak_c, t.length_m, t.height_m, t.body_estimated, t.points, t.seen_stamps_us.size(),
                                  cfg_.detection);
}

void VictimTracker::confirm(TrackedVictim& t) const {
  t.confirmed = t.confirmed || (t.seen_stamps_us.size() >= cfg_.min_sightings && t.confidence.value >= cfg_.min_confidence);
}

VictimTracker::VictimTracker(VictimTrackerConfig cfg) : cfg_(std::move(cfg)) { cfg_.validate(); }

bool VictimTracker::accumulatesEvidence() const {
  // One body's hot clusters are merged through their body estimates: without them, the
  // per-sweep merging by distance and gap.
  return cfg_.evidence_sweeps > 0 && cfg_.detection.body.enabled;
}

std::vector<Victim> VictimTracker::detectOver(const std::vector<CloudPtr>& evidence) const {
  std::vector<const FusedCloud*> ptrs;
  for (const auto& e : evidence) ptrs.push_back(e.get());
  if (ptrs.empty()) return {};
  try {
    return detectVictims(ptrs, cfg_.detection);
  } catch (const FusionError&) {
    return {};
  }
}

VictimTracker::Step VictimTracker::prepare(const FusedCloud& sweep, std::vector<CloudPtr> evidence_so_far) const {
  Step s;
  if (accumulatesEvidence()) {
    auto ev = std::make_shared<FusedCloud>(victimEvidence(sweep, cfg_.detection));
    s.evidence = ev;
    s.window = std::move(evidence_so_far);
    if (ev->size() > 0) s.window.push_back(ev);
    while (s.window.size() > cfg_.evidence_sweeps) s.window.erase(s.window.begin());
    s.found = detectOver(s.window);
  } else {
    try {
      s.found = detectVictims(sweep, cfg_.detection);
    } catch (const FusionError&) {
    }
  }
  return s;
}

void VictimTracker::apply(const Step& step, const FusedCloud& sweep) {
  if (accumulatesEvidence()) {
    evidence_.assign(step.window.begin(), step.window.end());
    // The sweep's own evidence, if it added any (its start stamp is the newest in the window).
    const FusedCloud* newest = !evidence_.empty() && evidence_.back()->start_us == sweep.start_us ? evidence_.back().get() : nullptr;
    update(step.found, evidence_.empty() ? sweep.start_us : evidence_.front()->start_us, newest);
  } else {
    merge(step.found, sweep.start_us);
  }
}

void VictimTracker::merge(const std::vector<Victim>& found, int64_t stamp) {
  auto gap = [](const Eigen::Vector3d& alo, const Eigen::Vector3d& ahi, const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi) {
    return (alo - bhi).cwiseMax(blo - ahi).cwiseMax(0.0).norm();
  };
  auto human = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    const Eigen::Vector3d e = hi - lo;
    return std::max(e.x(), e.y()) <= cfg_.detection.max_extent_m && e.z() <= cfg_.detection.max_height_m;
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
    addSorted(t.seen_stamps_us, stamps);
  };
  for (const auto& v : found) {
    // Position and box: the body estimate (Victim::centre_world, body_min/max: the laser points
    // connected to the hot cluster), which equals the hot points' mean and box when the library
    // could not estimate a body.
    const Eigen::Vector3d& centre = v.centre_world;
    const Eigen::Vector3d lo = v.body_min, hi = v.body_max;
    TrackedVictim* best = nullptr;
    double best_d = 1e9;
    for (auto& t : victims_) {
      const double d = (t.centroid - centre).norm();
      const bool near = d <= cfg_.merge_m || (gap(t.min, t.max, lo, hi) <= cfg_.gap_m && human(t.min.cwiseMin(lo), t.max.cwiseMax(hi)));
      if (near && d < best_d) {
        best_d = d;
        best = &t;
      }
    }
    if (!best) {
      TrackedVictim t;
      t.id = next_id_++;
      estimateFrom(t, v);
      t.seen_stamps_us = {stamp};
      score(t);
      confirm(t);
      victims_.push_back(std::move(t));
      continue;
    }
    join(*best, centre, lo, hi, v.peak_c, v.mean_c, v.points, {stamp});
    {  // the joined box's extents (axis-aligned: the per-sweep mode keeps no oriented body)
      const Eigen::Vector3d e = best->max - best->min;
      best->length_m = std::max({best->length_m, e.x(), e.y()});
      best->width_m = std::max(best->width_m, std::min(e.x(), e.y()));
      best->height_m = std::max(best->height_m, v.height_m);
      best->body_points = std::max(best->body_points, v.body_points);
      best->body_estimated = best->body_estimated || v.body_estimated;
      best->posture = classifyPosture(best->length_m, best->width_m, best->height_m);
      addSorted(best->thermal_frame_ids, v.thermal_frame_ids);
    }
    // The grown victim may now touch another tracked one: fold those in too.
    for (bool again = true; again;) {
      again = false;
      for (size_t k = 0; k < victims_.size(); ++k) {
        TrackedVictim& o = victims_[k];
        if (&o == best) continue;
        if ((o.centroid - best->centroid).norm() <= cfg_.merge_m ||
            (gap(o.min, o.max, best->min, best->max) <= cfg_.gap_m && human(o.min.cwiseMin(best->min), o.max.cwiseMax(best->max)))) {
          TrackedVictim other = o;
          const int keep_id = best->id;
          best->confirmed = best->confirmed || other.confirmed;
          victims_.erase(victims_.begin() + long(k));
          for (auto& t : victims_)
            if (t.id == keep_id) best = &t;
          join(*best, other.centroid, other.min, other.max, other.peak_c, other.mean_c, other.points, other.seen_stamps_us);
          addSorted(best->thermal_frame_ids, other.thermal_frame_ids);
          again = true;
          break;
        }
      }
    }
    score(*best);
    confirm(*best);
  }
}

namespace {
// Whether `ev` holds a hot point within `margin` (plane) of the box [lo, hi].
bool hotNear(const FusedCloud& ev, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double margin) {
  for (size_t q = 0; q < ev.size(); ++q) {
    if (!(ev.flags[q] & FlagHot)) continue;
    const double x = ev.xyz_world[3 * q], y = ev.xyz_world[3 * q + 1];
    if (x >= lo.x() - margin && x <= hi.x() + margin && y >= lo.y() - margin && y <= hi.y() + margin) return true;
  }
  return false;
}

bool sharesStamp(const std::vector<int64_t>& a, const std::vector<int64_t>& b) {  // both sorted
  for (size_t i = 0, j = 0; i < a.size() && j < b.size();) {
    if (a[i] == b[j]) return true;
    if (a[i] < b[j]) ++i;
    else ++j;
  }
  return false;
}

bool overlapsXY(const Eigen::Vector3d& alo, const Eigen::Vector3d& ahi, const Eigen::Vector3d& blo, const Eigen::Vector3d& bhi) {
  return alo.x() <= bhi.x() && blo.x() <= ahi.x() && alo.y() <= bhi.y() && blo.y() <= ahi.y();
}
}  // namespace

void VictimTracker::update(const std::vector<Victim>& found, int64_t window_start_us, const FusedCloud* newest) {
  std::vector<TrackedVictim> next;
  std::vector<char> used(victims_.size(), 0);
  for (const auto& v : found) {
    TrackedVictim t;
    estimateFrom(t, v);
    t.seen_stamps_us = v.seen_stamps_us;
    int best = -1;
    double best_d = cfg_.merge_m;
    for (size_t k = 0; k < victims_.size(); ++k) {
      const double d = (victims_[k].centroid - t.centroid).norm();
      if (!used[k] && d <= best_d) {
        best_d = d;
        best = int(k);
      }
    }
    // Failing that, the tracked victim whose sightings it shares and whose box it overlaps: the
    // same hot points, their body estimated again from a window with more or fewer points around
    // them, more than merge_m away (the nearest such).
    if (best < 0 && cfg_.match_shared_sightings) {
      best_d = 1e300;
      for (size_t k = 0; k < victims_.size(); ++k) {
        const TrackedVictim& o = victims_[k];
        if (used[k] || !sharesStamp(o.seen_stamps_us, v.seen_stamps_us) || !overlapsXY(o.min, o.max, t.min, t.max)) continue;
        const double d = (o.centroid - t.centroid).norm();
        if (d < best_d) {
          best_d = d;
          best = int(k);
        }
      }
    }
    if (best >= 0) {
      used[size_t(best)] = 1;
      // A detection without hot points of the newest sweep holds only sightings the tracked victim
      // was estimated from, fewer of them (older sweeps left the window): the estimate from more
      // sightings stays.
      if (cfg_.hold_without_new_sighting && newest &&
          !std::binary_search(v.seen_stamps_us.begin(), v.seen_stamps_us.end(), newest->start_us)) {
        next.push_back(victims_[size_t(best)]);
        continue;
      }
      t.id = victims_[size_t(best)].id;
      t.confirmed = victims_[size_t(best)].confirmed;
      // Sightings from before the window are still sightings.
      std::vector<int64_t> before;
      for (int64_t s : victims_[size_t(best)].seen_stamps_us)
        if (s < window_start_us) before.push_back(s);
      addSorted(t.seen_stamps_us, before);
    } else {
      t.id = next_id_++;
    }
    score(t);
    confirm(t);
    next.push_back(std::move(t));
  }
  for (size_t k = 0; k < victims_.size(); ++k) {
    if (used[k]) continue;
    const TrackedVictim& o = victims_[k];
    // Its evidence has left the window: kept as last estimated.
    const bool left = !o.seen_stamps_us.empty() && o.seen_stamps_us.back() < window_start_us;
    // Not detected again, but the newest sweep added no hot point near it: the window only lost
    // older sightings of it, nothing new speaks against it (a new sweep that saw it again and
    // whose window rejects it drops it). rethreshold() starts with no tracked victims, so this
    // only ever follows a fused sweep.
    const bool unseen = cfg_.keep_until_seen_again && !(newest && hotNear(*newest, o.min, o.max, cfg_.merge_m));
    if (left || unseen) next.push_back(o);
  }
  std::sort(next.begin(), next.end(), [](const TrackedVictim& a, const TrackedVictim& b) { return a.id < b.id; });
  victims_ = std::move(next);
  foldContained();
}

void VictimTracker::foldContained() {
  if (!cfg_.fold_contained) return;
  const double m = cfg_.detection.body.grow_radius_m;
  auto area = [](const TrackedVictim& t) { return (t.max.x() - t.min.x()) * (t.max.y() - t.min.y()); };
  auto inside = [&](const TrackedVictim& a, const TrackedVictim& b) {  // a's plan box within b's, widened
    return a.min.x() >= b.min.x() - m && a.min.y() >= b.min.y() - m && a.max.x() <= b.max.x() + m && a.max.y() <= b.max.y() + m;
  };
  // Largest first: each victim folds into the first (largest) one holding it.
  std::vector<size_t> order(victims_.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return area(victims_[a]) > area(victims_[b]); });
  std::vector<char> gone(victims_.size(), 0);
  for (size_t i = 0; i < order.size(); ++i) {
    if (gone[order[i]]) continue;
    TrackedVictim& big = victims_[order[i]];
    for (size_t j = i + 1; j < order.size(); ++j) {
      const TrackedVictim& small = victims_[order[j]];
      if (gone[order[j]] || !inside(small, big)) continue;
      addSorted(big.seen_stamps_us, small.seen_stamps_us);
      addSorted(big.thermal_frame_ids, small.thermal_frame_ids);
      big.confirmed = big.confirmed || small.confirmed;
      score(big);
      confirm(big);
      gone[order[j]] = 1;
    }
  }
  std::vector<TrackedVictim> kept;
  for (size_t k = 0; k < victims_.size(); ++k)
    if (!gone[k]) kept.push_back(std::move(victims_[k]));
  victims_ = std::move(kept);
}

void VictimTracker::refine(const std::vector<Victim>& found) {
  auto matches = [&](const TrackedVictim& t, const Victim& v) {
    return sharesStamp(t.seen_stamps_us, v.seen_stamps_us) && overlapsXY(t.min, t.max, v.body_min, v.body_max);
  };
  std::vector<int> by(found.size(), -1);  // the one tracked victim each detection matches (-2: several)
  std::vector<int> of(victims_.size(), -1);  // the one detection each tracked victim matches (-2: several)
  for (size_t k = 0; k < victims_.size(); ++k)
    for (size_t j = 0; j < found.size(); ++j) {
      if (!matches(victims_[k], found[j])) continue;
      by[j] = by[j] == -1 ? int(k) : -2;
      of[k] = of[k] == -1 ? int(j) : -2;
    }
  for (size_t k = 0; k < victims_.size(); ++k) {
    if (of[k] < 0 || by[size_t(of[k])] != int(k)) continue;
    const Victim& v = found[size_t(of[k])];
    TrackedVictim& t = victims_[k];
    // Only a body the new estimate trims (a smaller oriented footprint): more sightings with
    // temperatures show more of a cover to be cold, while they also give the region growth more
    // untempered neighbours to leak into (docs/victims.md, "Accumulating evidence").
    if (!(v.length_m * v.width_m < t.length_m * t.width_m)) continue;
    estimateFrom(t, v);
    addSorted(t.seen_stamps_us, v.seen_stamps_us);
    score(t);
  }
  foldContained();
}

void VictimTracker::rethreshold(float c, const std::deque<CloudPtr>& history, const HotThresholdConfig& hot) {
  // The evidence with the same threshold (the automatic one: its sweep's, while kept).
  for (auto& e : evidence_) {
    float t = c;
    if (std::isnan(t)) {
      t = e->hot_threshold_c;
      for (const auto& h : history)
        if (h->sweep_id == e->sweep_id) t = h->hot_threshold_c;
    }
    if (!std::isfinite(t)) continue;
    auto copy = std::make_shared<FusedCloud>(*e);
    binarise(*copy, t, hot);
    e = copy;
  }
  victims_.clear();
  next_id_ = 0;
  if (accumulatesEvidence()) {
    update(detectOver({evidence_.begin(), evidence_.end()}), evidence_.empty() ? 0 : evidence_.front()->start_us, nullptr);
    return;
  }
  for (const auto& h : history) {
    try {
      merge(detectVictims(*h, cfg_.detection), h->start_us);
    } catch (const FusionError&) {
    }
  }
}

namespace {
void requireRigid(const Isometry3d& T, const std::string& what) {
  const Eigen::Matrix3d R = T.linear();
  if (!T.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      std::abs(R.determinant() - 1.0) > 1e-6)
    throw InvalidInput(what + " is not a finite rigid transform (rotation orthonormal within 1e-6, determinant +1)");
}
}  // namespace

std::vector<Isometry3d> mapCorrections(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps,
                                       const std::vector<SweepPlacement>& placements, size_t* unmatched) {
  if (unmatched) *unmatched = 0;
  if (sweeps.empty()) return {};
  if (placements.empty()) throw InvalidInput("mapCorrections: no sweep placements (the mapper has mapped no sweep)");
  std::vector<std::pair<int64_t, Isometry3d>> by_stamp;
  by_stamp.reserve(placements.size());
  for (size_t k = 0; k < placements.size(); ++k) {
    const auto& p = placements[k];
    const std::string name = "mapCorrections: placement " + std::to_string(k) + " (stamp " + std::to_string(p.stamp_us) + ")";
    requireRigid(p.T_world_robot_odometry, name + " T_world_robot_odometry");
    requireRigid(p.T_world_robot, name + " T_world_robot");
    Isometry3d C = p.T_world_robot * p.T_world_robot_odometry.inverse();
    C.linear() = Eigen::Quaterniond(C.linear()).normalized().toRotationMatrix();
    by_stamp.emplace_back(p.stamp_us, C);
  }
  std::stable_sort(by_stamp.begin(), by_stamp.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Isometry3d> out;
  out.reserve(sweeps.size());
  for (size_t i = 0; i < sweeps.size(); ++i) {
    if (!sweeps[i]) throw InvalidInput("mapCorrections: sweep " + std::to_string(i) + " is null");
    const int64_t t = sweeps[i]->start_us;
    auto it = std::lower_bound(by_stamp.begin(), by_stamp.end(), t, [](const auto& a, int64_t s) { return a.first < s; });
    if (it != by_stamp.end() && it->first == t) {
      out.push_back(it->second);
      continue;
    }
    if (unmatched) ++*unmatched;
    // The nearest in time (the earlier one on a tie).
    if (it == by_stamp.end() || (it != by_stamp.begin() && t - std::prev(it)->first <= it->first - t)) --it;
    out.push_back(it->second);
  }
  return out;
}

std::vector<TrackedVictim> trackVictimsPlaced(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps,
                                              const std::vector<Isometry3d>& T_map_odom, const VictimTrackerConfig& cfg,
                                              std::vector<TrackedVictim>* candidates) {
  if (sweeps.size() != T_map_odom.size())
    throw InvalidInput("trackVictimsPlaced: " + std::to_string(sweeps.size()) + " sweeps but " + std::to_string(T_map_odom.size()) +
                       " corrections");
  for (size_t i = 0; i < sweeps.size(); ++i) {
    if (!sweeps[i]) throw InvalidInput("trackVictimsPlaced: sweep " + std::to_string(i) + " is null");
    requireRigid(T_map_odom[i], "trackVictimsPlaced: correction " + std::to_string(i));
  }
  VictimTracker tracker(cfg);
  const bool refine = cfg.refine_from_all_sightings && tracker.accumulatesEvidence();
  std::vector<VictimTracker::CloudPtr> all;  // every sweep's placed evidence (refine)
  for (size_t i = 0; i < sweeps.size(); ++i) {
    auto moved = std::make_shared<FusedCloud>(*sweeps[i]);
    transformWorld(*moved, T_map_odom[i]);
    const auto step = tracker.prepare(*moved, {tracker.evidence().begin(), tracker.evidence().end()});
    tracker.apply(step, *moved);
    if (refine && step.evidence && step.evidence->size() > 0) all.push_back(step.evidence);
  }
  if (refine && !all.empty()) {
    std::vector<const FusedCloud*> ptrs;
    for (const auto& e : all) ptrs.push_back(e.get());
    try {
      tracker.refine(detectVictims(ptrs, cfg.detection));
    } catch (const FusionError&) {
    }
  }
  if (candidates) {
    candidates->clear();
    for (const auto& t : tracker.tracked())
      if (!t.confirmed) candidates->push_back(t);
  }
  return tracker.victims();
}

}  // namespace rc::fusion
