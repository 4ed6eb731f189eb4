#pragma once
// Thermal coverage of a map: how much of the surface the thermal camera gave a temperature.
//
// Two measures:
//  - the fraction of map points carrying a valid (finite) temperature;
//  - the fraction of the *reachable* surface that carries one. The surface is cut into cubic
//    cells (cell_m); each cell has its points' centroid and a normal (principal axis of least
//    variance of the points in its 3 x 3 x 3 block of cells). A cell is reachable when, from some
//    viewpoint of the path, the camera could have seen it by turning its pan table: at the pan
//    angle within [pan_min, pan_max] nearest to the cell's azimuth, the cell's centroid projects
//    inside the pinhole field of view (hfov x vfov, tilted by tilt_rad), lies within max_range_m
//    of the camera centre, is seen at an incidence (angle between the view ray and the normal)
//    of at most max_incidence_rad, and is not hidden behind another cell (a spherical depth
//    buffer per viewpoint, splatted from the map's own cells). A reachable cell counts as seen
//    when at least seen_fraction of its points carry a temperature.
//
// Frames: everything in one world frame (the map's), z up. A viewpoint is the pan table's frame
// at pan angle 0 in that world (T_world_pan: origin on the pan axis, z along the axis, x where
// the camera looks at pan 0); the camera centre sits at camera_offset_m in the turned pan frame.
// Units: m, rad, degC.
#include <rc/fusion/fusion.hpp>
#include <rc/geometry/rig.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rc::fusion {

struct ThermalCoverageConfig {
  double cell_m = 0.05;                           // surface cell edge, m
  double max_range_m = 6.0;                       // camera centre to cell centroid, m
  double max_incidence_rad = rc::io::kThermalMaxGlancingRad;  // 45 deg: the fusion's thermal validity rule
  double hfov_rad = 0.6544984694978736;           // across the pan motion (37.5 deg: the portrait camera)
  double vfov_rad = 0.8726646259971648;           // along the pan axis (50 deg)
  double tilt_rad = 0.0;                          // optical axis above the pan table's plane, rad
  double pan_min_rad = -1.5707963267948966;       // pan table limits, rad
  double pan_max_rad = 1.5707963267948966;
  Eigen::Vector3d camera_offset_m = Eigen::Vector3d::Zero();  // camera centre in the pan frame
  double depth_bin_rad = 0.008726646259971648;    // 0.5 deg depth-buffer bins (a 5 cm cell at 6 m)
  double occlusion_abs_m = 0.10;                  // a cell is hidden when farther than the nearest
  double occlusion_rel = 0.03;                    //   depth in its bin + abs + rel * depth
  double seen_fraction = 0.5;                     // of a cell's points with a temperature, (0, 1]
  // Viewpoints closer than this to the last one kept (and turned less than min_turn_rad) add
  // nothing new and are skipped.
  double min_step_m = 0.2;
  double min_turn_rad = 0.17453292519943295;  // 10 deg
  void validate() const;  // throws InvalidInput naming the field
};

// Sets the camera's fields of cfg (fields of view, tilt, pan limits, offset) from a rig's thermal
// mount, the other fields kept; then validates cfg.
void setThermalCamera(ThermalCoverageConfig& cfg, const rc::geometry::ThermalMount& mount);

struct ThermalCoverageResult {
  size_t points = 0;                   // map points
  size_t points_with_temperature = 0;  // of them, with a finite temperature
  size_t cells = 0;                    // surface cells
  size_t reachable_cells = 0;          // cells the camera could have seen
  size_t reachable_seen_cells = 0;     // ... and that carry a temperature
  size_t seen_cells = 0;               // every cell carrying a temperature (reachable or not)
  size_t viewpoints_used = 0;          // after skipping near-duplicates
  double points_fraction() const { return points ? double(points_with_temperature) / double(points) : 0.0; }
  double reachable_fraction() const {
    return reachable_cells ? double(reachable_seen_cells) / double(reachable_cells) : 0.0;
  }
  // Per point: 0 = in a cell the camera could not have seen, 1 = reachable and seen,
  // 2 = reachable and not seen (the gaps of the scanning plan).
  std::vector<uint8_t> point_class;
};

// xyz: 3 floats per point (world frame); temperature_c: one per point (NaN = none). Throws
// InvalidInput on mismatched lengths or a bad configuration; an empty map gives zero counts.
ThermalCoverageResult thermalCoverage(const std::vector<float>& xyz, const std::vector<float>& temperature_c,
                                      const std::vector<Isometry3d>& T_world_pan,
                                      const ThermalCoverageConfig& cfg = {});

}  // namespace rc::fusion
