#pragma once
// Self-calibration of a 2D laser's mount on a rotating table, from the laser's own sweeps.
//
// A point of the rotating rig is p_head = T_head_joint * R(axis, q) * T_joint_laser * [r cos th,
// r sin th, 0]. A mount error of the laser on the table (T_joint_laser off by a few mm and a few
// tenths of a degree) bends the sweep: the same surface, seen once in each half-turn of the table
// (the tilted scan plane covers every direction twice per turn), lands in two places. Part of the
// error cannot be seen this way, and need not be: a rotation about the table's axis and a shift
// along it (the gauge) move the whole sweep rigidly, which the laser-camera calibration absorbs.
// The other four degrees of freedom (two tilts across the axis, two shifts across it) are
// estimated here, in the joint frame, as the correction E (T_joint_laser_est = E * T_joint_laser):
//
//   E = [R(u, rx) R(v, ry), tx u + ty v],   (u, v, axis) right-handed, u and v across the axis.
//
// Method (ICP between the two half-turns): each range is first taken from a straight line fitted
// to its scan line's 2h + 1 neighbours (smoothing_beams; a plane cuts the scan plane in a line, so
// this is unbiased on planes and divides the range noise by about sqrt(2h + 1); edges, gaps and
// curved pieces are dropped). The beams are computed with the current E. A sample of each
// half-turn's points gets a patch, every point of its own half-turn within a radius
// (max(min_patch_radius_m, neighbour_radius_rel * range): a fixed radius, not the k nearest, whose
// span where the beams are dense is about the range noise and whose normal is then noise, which held
// the estimate near its start), and a patch of the other half-turn: its points within that radius of
// the first patch's centroid across its normal (not in 3D: that would lean towards the query's side
// of the plane and shrink every correction), seen from a table angle at least `min_separation_rad`
// away. Both patches must be planar (thin and spread in two directions: not one scan line) and seen
// within 60 deg of their normal (grazing views, their range noise smeared along the surface, biased
// the estimate by ~7 % in the unit test); the residual is the distance between the two centroids
// along the patches' pooled normal (linear in E's rotation and translation: precomputed per match).
// Levenberg-Marquardt over (rx, ry, tx, ty) with a Huber loss, the normals held; then new patches,
// until the step is small.
// The beams' cone (estimate_beam_elevation): a beam that leaves the scan plane by a small angle e
// (all beams alike: the scan surface a flat cone, as when the spot's centre is off the mirror's
// plane) puts its point r e off the plane, which no mount can hold and which, unmodelled, bent the
// mount's estimate by about 1.3 mm (the simulated UTM-30LX: 0.22 mrad). It is estimated beside the
// four (a fifth parameter: its effect grows with range, unlike a shift, and is the same at every
// beam angle, unlike a tilt) and reported, not put in the chain. The sweep must be taken by a
// parked rig (the head still), over at least one full turn.
//
// Errors: CalibrationError (InvalidInput: non-finite values, not a full turn, a nodding chain;
// TooFewPoints: too few planar matches; Degenerate: the scene does not constrain the four
// degrees of freedom, e.g. a single plane).
#include <rc/calibration/extrinsics.hpp>
#include <rc/geometry/kinematics.hpp>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace rc::calibration {

// One beam of the parked rig's sweep.
struct LaserBeam {
  float range_m = 0;    // <= 0 or non-finite: no return (skipped)
  float beam_rad = 0;   // the beam's angle in the laser's scan plane
  double joint_rad = 0; // the table's angle at the beam (the encoder's reading)
};

struct MountSelfCalibrationOptions {
  double min_range_m = 0.3, max_range_m = 8.0;   // beams used
  int smoothing_beams = 5;                       // h: each range from a line fit to beams i-h..i+h (0 = raw)
  double smoothing_max_rms_m = 0.02;             // that line's RMS at most (2 x the UTM-30LX's noise)
  int samples_per_half = 8000;                   // matched points per half-turn per iteration
  int neighbours = 16;                           // points of each patch at least
  double neighbour_radius_rel = 0.03;            // a patch: its half-turn's points within max(min_patch_radius_m, this * range)
  double min_patch_radius_m = 0.05;
  double min_separation_rad = 1.0;               // table angle between a sample and its neighbours
  double max_thickness_m = 0.03;                 // a patch's RMS off its plane (3 x the UTM-30LX's noise)
  double min_spread_rel = 0.25;                  // their second extent >= this * radius (not a line)
  double min_incidence_cos = 0.5;                // both beams within 60 deg of the surface's normal
  double huber_m = 0.01;                         // residuals beyond it weigh less (m)
  int max_iterations = 10;                       // new matches (outer iterations)
  double tolerance = 1e-5;                       // stop when the step's rad / m norm is below
  int min_matches = 200;
  bool estimate_beam_elevation = true;           // also the cone of the beams (see above), not put in the chain
  std::uint64_t seed = 1;                        // the sample's draw
  void validate() const;                         // throws std::invalid_argument naming the field
};

struct MountSelfCalibrationResult {
  rc::geometry::KinematicChain chain;  // the input chain with T_joint_laser = E * T_joint_laser
  Eigen::Vector4d correction = Eigen::Vector4d::Zero();  // rx, ry (rad), tx, ty (m)
  Eigen::Vector4d sigma = Eigen::Vector4d::Zero();        // 1-sigma of the correction (same units)
  Eigen::Vector3d u_joint = Eigen::Vector3d::UnitX(), v_joint = Eigen::Vector3d::UnitY();  // its axes
  double beam_elevation_rad = 0, beam_elevation_sigma_rad = 0;  // the beams' cone (estimate_beam_elevation)
  double rms_before_m = 0, rms_after_m = 0;  // point-to-plane RMS of the final matches (inliers)
  int matches = 0;                           // planar matches of the last iteration
  int iterations = 0;
};

// beams: one or more full turns of the parked rig; chain: the nominal (or current) chain, its
// axis the table's. Deterministic for (beams, chain, options).
MountSelfCalibrationResult selfCalibrateLaserMount(const std::vector<LaserBeam>& beams,
                                                  const rc::geometry::KinematicChain& chain,
                                                  const MountSelfCalibrationOptions& options = {});
// Several sweeps (the rig parked at several places or headings), each matched within itself.
MountSelfCalibrationResult selfCalibrateLaserMount(const std::vector<std::vector<LaserBeam>>& sweeps,
                                                  const rc::geometry::KinematicChain& chain,
                                                  const MountSelfCalibrationOptions& options = {});

// The correction E (see above) as a transform of the joint frame.
rc::geometry::Isometry3d mountCorrection(const Eigen::Vector4d& correction, const Eigen::Vector3d& u_joint,
                                         const Eigen::Vector3d& v_joint);

// How far the sweep of chain `estimate` is bent against that of `truth`: the same beams' noise-free
// points (ranges 1..5 m every range_step_m, every 5 deg of beam over +-135 deg and of table angle),
// after the best rigid alignment of the two (the gauge the laser-camera calibration absorbs).
struct ChainShapeError {
  double rms_m = 0;
  double max_m = 0;
};
ChainShapeError chainShapeError(const rc::geometry::KinematicChain& estimate,
                                const rc::geometry::KinematicChain& truth, double range_step_m = 0.5);

}  // namespace rc::calibration
