#pragma once
// Internal: the polarity-free chessboard-grid finder behind detectTarget (target.hpp).
//
//  1. normalise(): any depth to float in [0, 1] (robust percentiles), then local contrast
//     normalisation (each pixel minus the local mean, over the local standard deviation), so that
//     a board of a few grey levels on a hot background looks like one of full contrast.
//  2. findSaddles(): X-corner candidates where the scale-normalised Hessian determinant is most
//     negative (a saddle: det H < 0; the sign of the intensities does not matter), over several
//     Gaussian scales; each is checked on a circle around it (a chessboard corner shows four
//     sectors, dark-bright-dark-bright: the circle's profile changes sign four times and its second
//     harmonic dominates) which also gives the two edge directions.
//  3. growGrid(): from a seed and its two neighbours along its edges, the grid grows position by
//     position; each new position is predicted by a homography (affine with few points) fitted to
//     the known corners around it, and the nearest candidate within a fraction of the local
//     spacing is accepted if its edges run along the grid, its dark/bright arrangement alternates
//     as a chessboard's must, and the grid lines to its neighbours and its four arms are edges of
//     the right sign (thresholds: multiples of the measured noise). Where no candidate fits, the
//     prediction itself is refined to a saddle and checked the same way. Gaps inside the grid (a
//     hand, the marker) are bridged up to two positions.
//  4. refineSaddle(): sub-pixel position as the saddle point of the smoothed image (Newton on the
//     gradient): an X-junction is point-symmetric, so its smoothed image has zero gradient exactly
//     at the corner, whatever the angle between its edges.
#include <opencv2/core.hpp>

#include <map>
#include <utility>
#include <vector>

namespace rc::calibration::detail {

struct Saddle {
  cv::Point2f p;       // px
  float score = 0;     // scale-normalised -det(H) over the local contrast
  float sigma = 1;     // the Gaussian scale (px) where the response peaked
  float dir[2] = {0, 0};  // the two edge directions (rad, [0, pi))
};

struct GridOptions {
  double min_spacing_px = 4;   // smallest corner spacing considered
  double max_spacing_px = 80;  // largest
  int max_span = 16;           // a grid may not span more positions than this along either axis
  int seeds = 40;              // best candidates tried as seeds
};

struct Grid {
  std::map<std::pair<int, int>, cv::Point2f> corners;  // (i, j) -> px; i along u, j along v
  int parity = 1;  // +1: the square (i, j)-(i+1, j+1) with i + j even is the brighter one
  double spacing_px = 0;  // median neighbour distance
};

// Float image in [0, 1] (any depth, 1 or 3/4 channels; NaN = outside the valid range).
cv::Mat toUnitFloat(const cv::Mat& image);
// Local contrast normalisation at about `radius_px` (Gaussian), result in about [-3, 3].
cv::Mat localContrast(const cv::Mat& unit, double radius_px);

std::vector<Saddle> findSaddles(const cv::Mat& norm, const GridOptions& opt);

// The largest consistent grids found (at most `max_grids`, largest first, disjoint candidates).
// unit: the image in [0, 1] (toUnitFloat); contrast tests are multiples of its measured noise.
std::vector<Grid> growGrids(const cv::Mat& unit, const std::vector<Saddle>& saddles, const GridOptions& opt,
                            int max_grids = 3);

// Sub-pixel saddle point of `image` smoothed at sigma_px, started at p; returns false (p
// unchanged) if the iteration leaves max_shift_px or the point is not a saddle.
bool refineSaddle(const cv::Mat& smoothed_dx, const cv::Mat& smoothed_dy, const cv::Mat& smoothed_dxx,
                  const cv::Mat& smoothed_dxy, const cv::Mat& smoothed_dyy, cv::Point2f& p, double max_shift_px);

// Sub-pixel X-corner by fitting a model of the blurred corner to the image's own pixels within
// radius_px of p: I(x) = m + a E1 E2 + b1 E1 + b2 E2 + g . (x - c), Ei = erf(ni . (x - c) / (s sqrt 2)),
// two straight edges through the corner c with normals n1, n2 and a Gaussian blur s. Started with
// the edges along u and v (image vectors along the grid's two axes); Levenberg-Marquardt over c,
// the two edge angles, s and the linear m, a, b1, b2, g (four grey levels, a gradient). Two straight lines crossing at c are point-symmetric about c
// whatever the perspective, so a window that holds no other edge gives c without the pull of the
// neighbouring corners that a strongly smoothed saddle point suffers. Returns false (p unchanged)
// when it does not converge, leaves max_shift_px, or the blur or contrast is implausible.
struct XCornerFit {
  double blur_px = 0;      // s
  double contrast = 0;     // |a| (image units)
  double residual = 0;     // RMS of the pixel residuals (image units)
  double sigma_px = 0;     // 1-sigma of c from the fit (sqrt of the mean of its two variances)
  int pixels = 0;
};
bool refineXCorner(const cv::Mat& unit, cv::Point2f& p, cv::Point2f u, cv::Point2f v, double radius_px,
                   double max_shift_px, XCornerFit* fit = nullptr);

struct Derivatives {
  cv::Mat dx, dy, dxx, dxy, dyy;  // CV_32F
};
Derivatives derivatives(const cv::Mat& image, double sigma_px);

// Homography (3x3, CV_64F) from grid coordinates to pixels by DLT on >= 4 points (affine when
// fewer than 6 or when the points hardly span two dimensions). Returns empty on degenerate input.
cv::Matx33d fitGridMap(const std::vector<cv::Point2d>& grid, const std::vector<cv::Point2d>& px);
cv::Point2d applyMap(const cv::Matx33d& H, const cv::Point2d& g);

// Noise (1 sigma) of a smoothed image, from differences 3 px apart (median, robust to edges).
double smoothedNoise(const cv::Mat& f);

// Bilinear sample (border: clamped); NaN outside the image.
float sample(const cv::Mat& f32, float x, float y);

}  // namespace rc::calibration::detail
