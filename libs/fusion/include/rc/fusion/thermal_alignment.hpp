#pragma once
// Per-sweep refinement of the thermal camera's orientation from the sweep's own data: the laser's
// occlusion edges (a surface in front of a farther one, or of no return) against the thermal
// image's edges at the same place, in the style of online camera-laser calibration from edges
// (Levinson & Thrun, RSS 2013), here as a least-squares fit of sub-pixel edge offsets.
//
// Why: the calibrated camera pose is good to about a millimetre and 0.6 mrad (docs/calibration.md,
// the pan bundle's own 1 sigma), 0.3-0.6 px at 1.4 m, and the pan encoder's reading is quantised
// (1.5 mrad steps, up to 0.23 px): a sub-pixel error that is nearly constant over one sweep and
// that misclassifies the points near every temperature edge (docs/fusion.md, board). Wherever the
// laser sees a depth edge whose two sides differ in temperature, the thermal image shows the same
// edge; the offset between the two, measured along the image edge's normal, is the camera's
// registration error there.
//
// Method, per sweep (after the first fusion, on its cloud and grid):
//  1. Edge points: a point of the grid whose 4-neighbour in one grid direction is farther by more
//     than depth_jump_m (+ depth_jump_rel * range) or has no return, and whose neighbour in the
//     opposite direction lies on its own surface. Its laser edge is extrapolated half a grid step
//     outwards (the true outline lies between the last hit and the first miss).
//  2. Each edge point is projected into the thermal frame nearest its beam in time (at most
//     max_frame_gap_s away: one measurement per laser point, so the measurements' errors are
//     independent), and with blend_frames into the frames before and after it, the two
//     measurements time-weighted as the time blend samples the points. The image edge's normal n (the thermal gradient around the projection,
//     pointing away from the near surface) and a profile of the image along n (+-search_px) give
//     the sub-pixel position where the profile crosses halfway between its two plateaus. The
//     profile is used only if its plateaus differ by at least min_step_c and are each flat (the
//     edge is a clean step: no other edge, such as a pattern's corner, in the window).
//  3. Model: offset_i = n_i . J_i w - n_i' M n_i: w the camera's small rotation (camera frame; about
//     its x and y axes, roll only with fit_roll), J_i the projection's derivative, M a symmetric
//     2 x 2 dilation of the laser's outline in the image (px: the beam cone reports a surface while
//     part of its spot is on it, an ellipse as the camera sees it; about constant in pixels, since
//     laser and camera see the edge from nearly the same place). The shift is odd in n, the
//     dilation even, so edges facing opposite ways separate them. Each offset weighs by its a-priori variance, the laser
//     grid's step across the edge squared / 12 (the last hit lies anywhere within one step of
//     the outline). Iteratively re-weighted least squares (Huber, scale
//     from the median absolute residual), the profiles re-measured around the corrected
//     projection each iteration.
//  With outline_from_intensity (off by default; used where the sweep has intensities), steps 1-3 differ:
//  see ThermalAlignmentConfig::outline_from_intensity (the outline placed within the edge beam's
//  spot from its intensity; the fit's dilation replaced by the spot's radius and a constant).
//  4. Decision: applied only if enough profiles were used, the fit's own 1 sigma of the image
//     shift (the residual scale through the normal equations, worst direction) is at most
//     max_sigma_px, and the shift is at most max_shift_px; otherwise refused with the reason.
//     `status` says which.
//
// The correction is a rotation of the camera in its own frame: T_world_camera' = T_world_camera *
// correction (at one range a translation error of the mount looks the same). The pipeline
// (stream_fusion.hpp) applies it through the time blend, which samples every point's temperature
// again in the two frames around its beam.
#include <rc/fusion/fusion.hpp>

#include <string>
#include <vector>

namespace rc::fusion {

struct ThermalAlignmentConfig {
  // Off as shipped: on the board experiment's tuning seeds it helps where the calibration is worst and
  // hurts elsewhere (docs/fusion.md, board); the victims experiments were not run with it.
  bool enabled = false;
  double depth_jump_m = 0.25;     // an occluded neighbour is at least this much farther (m) ...
  double depth_jump_rel = 0.10;   // ... plus this fraction of the point's range
  double same_surface_m = 0.03;   // the inner neighbour within this (m) ...
  double same_surface_rel = 0.01; // ... plus this fraction of the range: same surface
  double max_frame_gap_s = 0.07;  // the nearest thermal frame at most this far from the beam (s)
  double search_px = 4.0;         // profile half length along the normal (px)
  double plateau_px = 1.5;        // each end of the profile over this length is a plateau (px)
  double min_step_c = 4.0;        // the plateaus differ by at least this (degC)
  double max_plateau_spread = 0.2;  // each plateau's range at most this fraction of the step
  double min_normal_cos = 0.3;    // |cos| between the image normal and the grid's outward direction
  int min_profiles = 40;          // fewer usable profiles: refused (too_few_edges)
  double max_sigma_px = 0.15;     // the fitted image shift's 1 sigma above this: refused (unconstrained)
  double max_shift_px = 4.0;      // a larger shift: refused (too_large)
  int iterations = 4;             // re-measure and re-fit
  // Also fit the turn about the optical axis (roll). Off: an object's outline spans a small part
  // of the image, so its roll is weakly seen and soaks up the outline's own side-to-side biases.
  bool fit_roll = false;
  // Place the laser's outline from the edge beam's intensity instead of half a grid step out (used
  // when the sweep has intensities): the laser reports the energy of the part of its spot on the
  // near surface, so the edge beam's intensity against its inner neighbours' (the same surface,
  // the whole spot on it) is the fraction f of the spot inside the outline, and for a round
  // top-hat spot of radius rho (px in the image: laser and camera see it from about the same place)
  // the outline lies at rho * x(f) from the beam's centre along the image normal (x(f) the
  // inverse of a disc's area fraction cut by a chord, x(0.5) = 0). Only edge beams with f in
  // [min_fraction, max_fraction] are used (a whole spot on the surface says only that the outline
  // is farther than rho). The fit then takes offset = n . J w + rho x(f) + b: rho and b (an
  // even offset of the image's edge from the laser's) from the data, since x(f) varies along
  // every side; no dilation tensor, and no need of two opposite sides to tell the shift from
  // the outline's dilation.
  // Off by default: on the board experiment's tuning seeds 101 and 104 it was worse than the grid's
  // outline with blend_frames (docs/fusion.md, board).
  bool outline_from_intensity = false;
  double min_fraction = 0.08;  // the edge beam's intensity / its inner neighbours' (see above)
  double max_fraction = 0.92;
  double intensity_sigma_px = 0.25;  // a-priori 1 sigma of one such offset (px)
  // Fit b (the image edge's constant offset from the laser's outline along n; it needs outlines
  // facing opposite ways, as a dilation does). Off: b = 0 (the image's edge at the laser's outline).
  bool fit_edge_bias = true;
  // Edge points whose near surface the thermal camera sees more obliquely than this (the fused
  // point's glancing_rad, of its inner neighbour; NaN: kept) are not used: on a grazing surface
  // the spot is long, the intensity varies across it and a range error moves the point far along
  // the surface.
  double max_incidence_rad = 70.0 * 3.14159265358979323846 / 180.0;
  // Measure each profile in the frames before and after the beam and take their time-weighted
  // mean (as the time blend samples the points): the odometry's speed error, which moves a point
  // by its speed error times the time to the frame, cancels (the nearest frame alone carries up
  // to half a frame interval of it: ~0.2 px on the board experiment's climb).
  bool blend_frames = true;
  // Also fit the laser outline's offset in the beam's own frame (grid outline only; needs the
  // beams' frames, BeamFrames): a spot that is not symmetric about its beam's axis (the simulated
  // laser's 7 sub-rays of a Vogel spiral reach +0.93 and -0.59 of the cone's radius along the scan
  // plane's normal) dilates an outline more on the side it leans to. The odd part of that dilation
  // is, to first order, the whole spot displaced from the beam's axis by a small angle c = (c_t,
  // c_z) (rad; t = z x beam, the scan plane's in-plane normal, z the scan plane's normal): the
  // laser's outline then lies r c beside the true one, which the fit takes as n . (g_t c_t + g_z
  // c_z), g the image displacement of a unit turn of the beam across t and z (px per rad). The
  // tensor M keeps the even part. c is fixed in the laser's frame and the camera's turn in the
  // image's, so the two separate only where the beams' frames turn in the image over the sweep (a
  // rotating table's two passes over an object, half a turn apart); otherwise the normal equations
  // are singular and the fit is refused (unconstrained).
  bool fit_beam_offset = false;
  void validate() const;          // throws InvalidInput naming the field
};

// Per element of a sweep's grid (lines * beams, line-major), the laser's frame at that beam in the
// world (odometry) frame: its origin and the scan plane's normal (the laser's z), 3 floats each.
struct BeamFrames {
  std::vector<float> origin_world, normal_world;
};
// From the laser's rig and the poses at each beam's stamp (line stamp + beam * beam_time_s);
// elements without a pose are NaN. Throws InvalidInput for a grid that does not match its joints.
BeamFrames beamFrames(const SweepData& sweep, const PoseBuffer& poses, const LaserRig& rig);

// struct ThermalAlignment (the estimate and the decision): fusion.hpp, FusedCloud::thermal_alignment.


// The estimate (nothing is changed). cloud: fused from `sweep` (grid_index into it) with the
// thermal frames `thermal` and `poses` (xyz_world at each beam's pose). Throws InvalidInput on a
// bad config or an inconsistent cloud; data that do not constrain the fit give a refused status.
// beams: the beams' frames (BeamFrames), needed by fit_beam_offset (without them that fit is not
// made and `beam_offset_rad` stays NaN).
ThermalAlignment alignThermalToDepthEdges(const FusedCloud& cloud, const SweepData& sweep, const PoseBuffer& poses,
                                          const std::vector<const ThermalImage*>& thermal,
                                          const ThermalAlignmentConfig& cfg, const BeamFrames* beams = nullptr);

// The signed distance x (in radii) from a disc's centre to a chord that leaves the fraction f of
// the disc's area on the centre's side when x > 0 (f = 1 - (acos x - x sqrt(1 - x^2)) / pi):
// x(0) = -1, x(0.5) = 0, x(1) = 1. Throws InvalidInput for f outside [0, 1].
double discChordOffset(double f);

}  // namespace rc::fusion
