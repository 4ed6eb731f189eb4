#pragma once
// The steps the live fusion (stream_fusion.hpp) and the experiments wrap around Fuser::fuse:
//
//  - smoothRanges: range noise (1 cm on the UTM-30LX) is larger than the beam spacing at a few
//    metres (4-6 mm), so grid-neighbour normals and the projected positions of points near a
//    pattern edge are noisy. Each range is replaced by the mean of itself and the symmetric pairs
//    of its grid window (beam +-d, line +-e) whose both members are on the same surface (within
//    max_jump_m of it). A symmetric pair's mean is exact on any surface whose range varies
//    linearly over the window (a plane seen from a sensor over a small window, to first order),
//    so planes keep their place and the noise falls as 1/sqrt(pairs); depth edges are kept (pairs
//    across them are left out).
//
//  - fuseChunked: a sweep lasts seconds (10 s at 6 rpm) and odometry drifts within it (a tracked
//    robot's slip on an edge: tens of cm), so the world cloud of one sweep is not consistent with
//    itself: a surface scanned twice appears twice, a few cm apart, and a whole-sweep depth buffer
//    then hides the copy scanned near an image's exposure behind the other. Fusing the sweep in
//    chunks of chunk_s (plus context_s of lines on each side for normals, edges and the depth
//    buffer, and only the images within image_margin_s of the chunk) keeps each point's
//    projection within a short time span, over which the odometry is good; occluders scanned at
//    another time of the sweep are then not seen (for a rotating table near the camera they are
//    scanned at about the same table angle, so within the chunk). The chunks' points are joined
//    and binarised once over the whole sweep.
#include <rc/fusion/fusion.hpp>

#include <functional>
#include <vector>

namespace rc::fusion {

struct SmoothConfig {
  int half_beams = 4;        // window half width along a line (beams; 4 measured best on the board experiment)
  int half_lines = 1;        // ... and across lines
  double max_jump_m = 0.03;  // a neighbour more than this (+ max_jump_rel * range) away is another surface
  double max_jump_rel = 0.01;
  bool enabled = true;
};

// In place; ranges <= 0 or non-finite stay as they are.
void smoothRanges(SweepData& sweep, const SmoothConfig& cfg);

// Partial footprints at depth edges: a beam next to a depth jump (or a beam without return) whose
// intensity is clearly below that of its neighbours on the same surface had part of its cone off
// that surface (the laser reports the strongest echo's energy; the sub-rays that missed it add
// none): its centre ray may have missed the surface too, so it is a mixed return at the edge.
// Flags FlagMixedEdge and takes its colour and temperature away (the paper's excluded edge
// points), without excluding the full-footprint beams beside the edge.
struct FootprintConfig {
  bool enabled = true;
  int half_beams = 2, half_lines = 1;  // neighbourhood for the reference intensity
  double ratio = 0.93;                 // below ratio * median neighbour intensity: partial
  double max_jump_m = 0.06;            // neighbours farther than this (+ rel * range) are another surface
  double max_jump_rel = 0.02;
};
// Returns the number of points flagged. The sweep must be the one the cloud was fused from
// (grid_index into it).
size_t flagPartialFootprints(FusedCloud& cloud, const SweepData& sweep,
                             const FootprintConfig& cfg);

struct ChunkConfig {
  double chunk_s = 0.5;         // 0: the whole sweep at once
  double context_s = 0.1;       // extra lines each side
  double image_margin_s = 0.25;  // images within this of the chunk's time span
  // Points of a chunk that no thermal frame within image_margin_s gave a temperature (not mixed
  // edges) take one from the thermal frames within this margin, in a second fusion of the chunk
  // with those frames only (the same validity rules; the depth buffer is still the chunk's; the
  // Fuser runs only its image pass again, onto the chunk's geometry: Fuser::fuseThermalFallback).
  // Half a 6 rpm sweep: with the pan tracking the laser every other sweep (docs/thermal-coverage.md)
  // the legs back see each azimuth within 2.5 s of the laser for the middle 90 deg.
  // 0 (or <= image_margin_s): off.
  double thermal_fallback_margin_s = 2.5;
  // A robot standing still: chunks exist for the odometry's drift while the robot moves; while the
  // odometry's pose stays within still_translation_m and still_rotation_rad of the pose at the
  // chunk's first line, the chunk grows line by line (the whole sweep for a stop-and-scan), so its
  // points see every image exposed while it stood (a panning thermal camera) and one depth buffer.
  // A moving or turning robot leaves these bounds within a chunk_s and is chunked as before.
  // 0 (either): off.
  double still_translation_m = 0.005;
  double still_rotation_rad = 0.25 * M_PI / 180;
};

// Fuses the sweep chunk by chunk (see above); grid_index refers to the whole sweep's grid.
// hot_threshold_c NaN = automatic over the whole sweep.
FusedCloud fuseChunked(Fuser& fuser, const SweepData& sweep,
                                   const PoseBuffer& poses,
                                   const std::vector<const RgbImage*>& rgb,
                                   const std::vector<const ThermalImage*>& thermal,
                                   const ChunkConfig& cfg, float hot_threshold_c,
                                   const HotThresholdConfig& hot = {},
                                   FusionStats* stats = nullptr);

// The fusion of one (part of a) sweep with the given images into `out` (its memory may be
// reused), as Fuser::fuse does it, and its stats. The Fuser overload above uses its fuser; this
// one lets the same chunked steps run with another fusion (bench_fusion's OpenCV baseline).
using FuseFunction = std::function<void(const SweepData&, const std::vector<const RgbImage*>&,
                                        const std::vector<const ThermalImage*>&, FusedCloud& out, FusionStats&)>;
FusedCloud fuseChunked(const FuseFunction& fuse, const SweepData& sweep, const PoseBuffer& poses,
                       const std::vector<const RgbImage*>& rgb, const std::vector<const ThermalImage*>& thermal,
                       const ChunkConfig& cfg, float hot_threshold_c, const HotThresholdConfig& hot = {},
                       FusionStats* stats = nullptr);
// The thermal fallback's fusion (ChunkConfig::thermal_fallback_margin_s) of the (part of a) sweep
// of the last FuseFunction call with other thermal images and no RGB into `out`: what that
// function gives for (sweep, {}, thermal), its geometry reused (the Fuser overload does this with
// Fuser::fuseThermalFallback), for the points of lines [first_line, end_line) of that sweep, the
// only ones read afterwards (out's other points may be left unscored). Without one (the overload
// above, or an empty function) the fallback calls the FuseFunction again.
using ThermalAgainFunction = std::function<void(const std::vector<const ThermalImage*>&, int first_line, int end_line,
                                                FusedCloud& out, FusionStats&)>;
FusedCloud fuseChunked(const FuseFunction& fuse, const ThermalAgainFunction& again, const SweepData& sweep,
                       const PoseBuffer& poses, const std::vector<const RgbImage*>& rgb,
                       const std::vector<const ThermalImage*>& thermal, const ChunkConfig& cfg, float hot_threshold_c,
                       const HotThresholdConfig& hot = {}, FusionStats* stats = nullptr);

}  // namespace rc::fusion
