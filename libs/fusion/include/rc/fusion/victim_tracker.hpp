#pragma once
// Victims across sweeps (world frame of the odometry). Two ways, by configuration:
//  - evidence (evidence_sweeps > 0 and detection.body enabled): the victim evidence of the last
//    evidence_sweeps sweeps (victimEvidence: the points around each sweep's hot points) is kept
//    and the victims are detected over all of it together, so a body seen in parts from several
//    places is one body estimate. A victim keeps its id when a new detection lies within merge_m
//    of it (or, failing that, shares a sighting with it and overlaps its box); victims whose
//    sweeps have all left the window stay as they were last estimated, and a victim detected
//    without a hot point of the newest sweep keeps its estimate (the window only lost older
//    sightings of it: the estimate from more sightings stays), as does one no longer detected
//    when the newest sweep brought no hot point near it.
//  - per sweep: each sweep's detections join a tracked victim when their centres are within
//    merge_m, or their boxes come within gap_m and together stay of human size (parts of one
//    body seen from different places); a grown victim folds in the others it now touches.
// Either way a tracked victim is reported (victims()) once seen in min_sightings sweeps; until
// then it is a candidate (tracked()).
// Not thread-safe; prepare() is const and may run outside the owner's lock.
#include <rc/fusion/fusion.hpp>

#include <deque>
#include <memory>
#include <vector>

namespace rc::fusion {

struct VictimTrackerConfig {
  VictimConfig detection;
  double merge_m = 0.5;  // victims of successive sweeps closer than this (m) are one
  double gap_m = 0.5;    // ... or whose boxes come this close (m) and stay of human size together
  size_t evidence_sweeps = 48;  // 0 = per-sweep detections merged by distance
  // Evidence mode: a tracked victim whose detection holds no hot point of the newest sweep keeps
  // its estimate (the window only lost older sightings of it); false: the window's detection
  // replaces it.
  bool hold_without_new_sighting = true;
  // Evidence mode: a tracked victim the window's detection no longer holds, while some of its
  // sightings are still in the window, stays as last estimated when the newest sweep added no
  // hot point within merge_m of its box (the window only lost older sightings of it); a sweep
  // that saw it again and whose window rejects it drops it. false: dropped either way.
  bool keep_until_seen_again = true;
  // Evidence mode: a detection no tracked victim lies within merge_m of is the tracked victim
  // whose sightings (seen_stamps_us) it shares and whose box it overlaps in plan, if any: the
  // same hot points whose body a window with more or fewer points around them estimated
  // elsewhere, or a part of the body seen in some of its sweeps. false: a new victim (beside the
  // old one, kept by the rules above: a duplicate).
  bool match_shared_sightings = true;
  // A tracked victim is reported (victims(), trackVictimsPlaced) once confirmed: seen in at least
  // min_sightings sweeps (seen_stamps_us) with a confidence of at least min_confidence, at some
  // estimate; it stays confirmed. Until then it is a candidate (tracked(): tracked, matched and
  // kept like the others, not reported). 1 and 0: every tracked victim is reported.
  size_t min_sightings = 3;
  double min_confidence = 0;
  // trackVictimsPlaced (evidence mode): after the pass, the victims are detected once over every
  // sweep's placed evidence (no window), and a tracked victim that exactly one such detection
  // matches (it shares a sighting and overlaps its box in plan, and no other tracked victim does)
  // and whose body it trims (a smaller oriented footprint, length x width) takes that detection's
  // estimate (position, box, extent, posture, temperatures; its id, sightings and confirmation
  // stay). The window's estimate saw at most evidence_sweeps sweeps of a body; a cover over part
  // of it may have had no temperature in them. false: the pass's.
  bool refine_from_all_sightings = true;
  // Evidence mode, one place, one person: after each update (and the refinement) a tracked
  // victim whose plan box lies inside another's, widened by detection.body.grow_radius_m, is
  // folded into it (the one of larger plan area keeps its estimate and id; sightings and thermal
  // frames are united; confirmed if either was). A part of one body that a window detected apart
  // (a cluster beside the body's own) and that later windows took into the body otherwise stays as
  // a second victim: reported building 18, a 0.29 m patch inside v2's box (docs/victims.md).
  // false: kept apart.
  bool fold_contained = true;
  void validate() const;  // throws InvalidInput naming the field
};

struct TrackedVictim {
  int id = 0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // body estimate, m
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();  // its box, m
  float peak_c = 0, mean_c = 0;
  int points = 0;                       // hot points
  std::vector<int64_t> seen_stamps_us;  // start stamps of the sweeps that saw it, sorted
  // The body's oriented extent (Victim::length_m, width_m, height_m), posture and confidence
  // (victimConfidence over the tracked values), laser points of the body, the thermal frames
  // that gave its hot points (sorted).
  double length_m = 0, width_m = 0, height_m = 0;
  Posture posture = Posture::Unknown;
  VictimConfidence confidence;
  int body_points = 0;
  bool body_estimated = false;
  std::vector<int32_t> thermal_frame_ids;
  HotEvidence hot;  // Victim::hot at its estimate
  bool confirmed = false;  // met min_sightings and min_confidence at some estimate (reported)
};

class VictimTracker {
 public:
  using CloudPtr = std::shared_ptr<const FusedCloud>;
  explicit VictimTracker(VictimTrackerConfig cfg);  // throws InvalidInput

  bool accumulatesEvidence() const;

  // What one fused sweep changes, computed from the sweep and the evidence kept so far without
  // touching the tracker (detection failures give no victims; victimEvidence errors throw).
  struct Step {
    std::vector<Victim> found;
    std::vector<CloudPtr> window;  // the evidence window after the sweep (evidence mode)
    CloudPtr evidence = nullptr;   // the sweep's own victim evidence, maybe empty (evidence mode; else null)
  };
  Step prepare(const FusedCloud& sweep, std::vector<CloudPtr> evidence_so_far) const;
  void apply(const Step& step, const FusedCloud& sweep);

  // The hot threshold changed: the kept evidence is binarised again with `celsius` (NaN: the
  // threshold of its sweep in `history` if still there, else its own) and the victims are
  // detected again from the evidence, or from the history's sweeps in per-sweep mode.
  void rethreshold(float celsius, const std::deque<CloudPtr>& history, const HotThresholdConfig& hot);

  const std::deque<CloudPtr>& evidence() const { return evidence_; }
  std::vector<TrackedVictim> victims() const;  // the confirmed ones (reported), by id
  const std::vector<TrackedVictim>& tracked() const { return victims_; }  // confirmed and candidates
  const VictimTrackerConfig& config() const { return cfg_; }
  // Each tracked victim that exactly one of `found` matches, and that matches no other tracked
  // victim (shares a sighting with it and overlaps its box in plan), takes its estimate if that
  // has the smaller oriented footprint (length x width); ids, sightings (the union) and
  // confirmation stay. trackVictimsPlaced's refine_from_all_sightings.
  void refine(const std::vector<Victim>& found);

 private:
  void merge(const std::vector<Victim>& found, int64_t stamp);
  // Replaces the victims by `found` (detected over the evidence window starting at
  // window_start_us), keeping the ids of those within merge_m of a previous one and the previous
  // victims whose sweeps all lie before the window. With `newest` (the evidence the last sweep
  // added), a tracked victim whose detection lacks that sweep's stamp (fewer of the same
  // sightings: older ones left the window) stays as it was estimated.
  void update(const std::vector<Victim>& found, int64_t window_start_us, const FusedCloud* newest);
  void score(TrackedVictim& t) const;    // t.confidence (victimConfidence) from its estimate and sightings
  void confirm(TrackedVictim& t) const;  // sets t.confirmed once it meets min_sightings, min_confidence
  void foldContained();                  // VictimTrackerConfig::fold_contained
  std::vector<Victim> detectOver(const std::vector<CloudPtr>& evidence) const;

  VictimTrackerConfig cfg_;
  std::deque<CloudPtr> evidence_;
  std::vector<TrackedVictim> victims_;
  int next_id_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Victims in the map frame (docs/victims.md, "Placement in the map"). The tracker works in the
// odometry frame, which drifts; the mapper says by how much at every sweep it mapped. Placing
// each sweep's evidence by its own correction before tracking gives victims in the map frame
// whose evidence from sweeps seen at different drifts lies where the map has it.

// The mapper's pose of one mapped sweep (rc::mapping::SweepPose; Mapper::getSweepPoses over Ice):
// the sweep starting at stamp_us, its odometry pose at that stamp and its pose after
// registration and pose-graph optimisation. A non-keyframe sweep's pose moves with its keyframe.
struct SweepPlacement {
  int64_t stamp_us = 0;
  Isometry3d T_world_robot_odometry = Isometry3d::Identity();
  Isometry3d T_world_robot = Isometry3d::Identity();
};

// For each sweep (by its start_us) the correction map <- odometry frame, T_world_robot *
// T_world_robot_odometry^-1, of the placement with the same stamp; a sweep without one (not
// mapped: dropped or still queued) takes the placement nearest in time and is counted in
// *unmatched. Throws InvalidInput when placements is empty while sweeps is not, a sweep is null,
// or a pose is not finite and rigid (rotation orthonormal within 1e-6, determinant +1).
std::vector<Isometry3d> mapCorrections(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps,
                                       const std::vector<SweepPlacement>& placements, size_t* unmatched = nullptr);

// The VictimTracker (cfg) run over the sweeps in order, as StreamFusion runs it, each sweep first
// moved by its correction T_map_odom[i] (transformWorld): the victims, boxes and extents in the
// map frame. `sweeps` are each sweep's victim evidence (victimEvidence; whole fused sweeps work
// too: the tracker takes their evidence), every fused sweep in order including those with empty
// evidence (the tracker's hold rule counts them). With identity corrections the result equals the
// live tracker's victims over the same sweeps. The confirmed victims (VictimTracker::victims());
// with `candidates`, the unconfirmed ones are written there. Throws InvalidInput when the sizes
// differ, a sweep is null or a correction is not finite and rigid.
std::vector<TrackedVictim> trackVictimsPlaced(const std::vector<std::shared_ptr<const FusedCloud>>& sweeps,
                                              const std::vector<Isometry3d>& T_map_odom, const VictimTrackerConfig& cfg,
                                              std::vector<TrackedVictim>* candidates = nullptr);

}  // namespace rc::fusion
