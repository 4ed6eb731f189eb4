#pragma once
// Top views of a map (looking down -z), as the cost-efficient paper's figures: each pixel shows the
// highest map point below the cut height, coloured by its height, or by temperature the highest
// one with a valid temperature (grey where there is none). Pure
// pixels here; writing PNG is the caller's (OpenCV imwrite in tools/ and components/).
#include <rc/mapping/voxel_map.hpp>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace rc::mapping {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, row 0 at the top (+y up in the world), 3 per pixel
  double metres_per_pixel = 0.02;
  Eigen::Vector2d origin_xy = Eigen::Vector2d::Zero();  // world (x, y) of pixel (0, 0)'s corner (top left)
  // Pixel of a world point (may fall outside).
  Eigen::Vector2i pixelOf(double x, double y) const;
  void set(int u, int v, uint8_t r, uint8_t g, uint8_t b);
};

enum class TopViewColour { Height, Temperature };

struct TopViewOptions {
  TopViewColour colour = TopViewColour::Height;
  double metres_per_pixel = 0.02;  // > 0
  // Points above z_cut_m are left out (the ceiling would hide the room); NaN = automatic:
  // z_floor + auto_cut_above_floor_m, z_floor the 2nd percentile of the map's z.
  double z_cut_m = std::numeric_limits<double>::quiet_NaN();
  double auto_cut_above_floor_m = 2.0;
  // Colour ranges; NaN = the 2nd..98th percentiles of the shown points.
  double z_lo = std::numeric_limits<double>::quiet_NaN(), z_hi = std::numeric_limits<double>::quiet_NaN();
  double t_lo = std::numeric_limits<double>::quiet_NaN(), t_hi = std::numeric_limits<double>::quiet_NaN();
  int margin_px = 10;
  int max_side_px = 4000;  // the resolution is coarsened if the map would be larger
  uint8_t background = 255;
  void validate() const;  // throws std::invalid_argument
};

// Throws std::invalid_argument on an empty map or bad options.
RgbImage renderTopView(const MapPoints& map, const TopViewOptions& options = {});

// Draws a trajectory (world x, y) as a polyline with a dot per pose.
void drawTrajectory(RgbImage& img, const std::vector<Eigen::Isometry3d>& poses, uint8_t r, uint8_t g, uint8_t b, int dot_radius_px = 2);

// Colour maps, s in [0, 1]: a perceptual rainbow for height, "iron" for temperature.
void heightColour(double s, uint8_t* rgb);
void ironColour(double s, uint8_t* rgb);

}  // namespace rc::mapping
