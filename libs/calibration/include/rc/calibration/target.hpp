#pragma once
// Calibration targets as thermal cameras see them: chessboards, coded chessboards (a chessboard
// whose centre is covered by an ArUco-style marker, e.g. Schramm et al.'s MRT board) and OpenCV's
// ChArUco boards, found in low-contrast, noisy, partial views of either polarity, and intrinsics
// from partial views with automatic rejection of outliers.
//
// Detection (detectTarget):
//  - chessboard / coded: polarity-free X-corner (saddle point) candidates on a locally
//    contrast-normalised image, a grid grown from the best seeds with local homography checks, so
//    that a board cut by the image border or occluded (hand, holder, marker) still gives its
//    visible corners; sub-pixel saddle-point refinement. Any input depth (8/16-bit, float).
//    * chessboard: a full board (all inner corners) gets board indices (up to the board's own
//      180 deg symmetry); a partial one gets its own grid coordinates (enough for intrinsics).
//    * coded: the marker's cells are read through the grid's homography for every placement and
//      turn of the grid on the board; the one whose cells match (border black, data bits as
//      printed) gives every visible corner its board index, even in a partial view. Corners that
//      the marker hides are dropped.
//  - charuco: cv::aruco markers (both polarities) and interpolateCornersCharuco.
// Each view says whether it was found, and why not.
//
// Board frame: x along the corner columns, y along the rows, origin at corner (0, 0), z = 0;
// corner index = row * inner.width + col (boardPoints' order).
#include <rc/calibration/intrinsics.hpp>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace rc::calibration {

enum class TargetType { Chessboard, Coded, Charuco };
const char* targetTypeName(TargetType t);
TargetType parseTargetType(const std::string& name);  // chessboard|coded|charuco; throws
// An OpenCV predefined dictionary by name (DICT_4X4_50 ... DICT_7X7_1000, DICT_ARUCO_ORIGINAL);
// throws std::invalid_argument.
int parseDictionary(const std::string& name);

struct Target {
  TargetType type = TargetType::Chessboard;
  cv::Size inner{9, 6};  // inner corners, columns x rows (coded: all of them, hidden ones included)
  double square_m = 0.025;
  // The colour of the square between corners (0, 0) and (1, 1) as printed.
  bool square00_black = true;
  // coded: the marker, centred on the board, side marker_m including its one-cell black border;
  // marker_bits are the n x n data cells row by row as printed (1 = white), with the board's row 0
  // on top. hidden_squares: the side (in squares) of the white field around the marker, centred on
  // the board; the corners inside it and on its edges (except its four corners) are not printed.
  double marker_m = 0;
  std::vector<int> marker_bits;
  int hidden_squares = 0;
  // charuco: a cv::aruco::PREDEFINED_DICTIONARY_NAME and the markers' side; the board has
  // (inner.width + 1) x (inner.height + 1) squares, as cv::aruco::CharucoBoard::create takes them.
  int dictionary = 0;  // cv::aruco::DICT_4X4_50
  double charuco_marker_m = 0;

  // Throws std::invalid_argument naming the bad field.
  void validate() const;
  int markerCells() const;             // data cells per side (sqrt of marker_bits' size)
  bool hidden(int col, int row) const;  // a corner the coded board does not show
  cv::Point3f point(int col, int row) const { return {float(col * square_m), float(row * square_m), 0.f}; }
  Board chessboard() const { return Board{inner, square_m}; }
};

// Our own board file (OpenCV YAML/JSON, cv::FileStorage): type (chessboard|coded|charuco),
// cols, rows (inner corners), square_m, and as needed square00_black, marker_m, marker_bits (a
// string of 0/1, row by row), hidden_squares, dictionary (e.g. DICT_4X4_50), charuco_marker_m.
// Throws std::runtime_error naming the file and the key.
Target readTarget(const std::string& path);
// Schramm et al.'s MRT coded board (the data in ../shared/data/thermal-board): 11 x 9 inner
// corners of 50.5 mm, a 161.5 mm marker of 3 x 3 cells over 4 x 4 squares.
Target mrtCodedTarget();

struct TargetDetectOptions {
  int min_corners = 12;          // fewer visible corners: not found
  double min_spacing_px = 4;     // corner spacing the grid search considers
  double max_spacing_px = 80;
  bool require_identified = false;  // coded/chessboard: only views whose corners got board indices
  // Sub-pixel refinement: the saddle point of the image smoothed at refine_sigma_frac x the
  // corner spacing (clamped to 0.4..4 px); 0 disables it. Small on purpose: under perspective the
  // neighbouring corners pull a smoothed saddle off the corner. On the 30 real thermal views
  // (13 px spacing) 0.03 / 0.06 / 0.09 / 0.15 / 0.2 gave 0.19 / 0.24 / 0.34 / 0.66 / 1.0 px RMS,
  // cv::cornerSubPix with windows of 0.2 / 0.3 / 0.4 x the spacing 0.34 / 0.37 / 0.55 px.
  double refine_sigma_frac = 0.04;
  // Then a fit of the blurred X-corner model (two straight edges through the corner, a Gaussian
  // blur, two grey levels) to the pixels within corner_radius_frac x the distance from the corner
  // to the nearest parallel grid line; false keeps the saddle point.
  bool corner_model = true;
  double corner_radius_frac = 0.4;
  void validate() const;
};

struct TargetView {
  std::string source;
  bool found = false;
  std::string reason;                      // why not found, or how it was found
  cv::Size image_size;
  std::vector<cv::Point2f> image_points;   // px
  std::vector<cv::Point3f> object_points;  // board frame, m
  std::vector<int> ids;                    // board corner index, or -1 (grid coordinates only)
  bool identified = false;                 // ids are the board's own corner indices
  bool inverted = false;                   // coded: the board's black squares look bright
  int marker_mismatches = -1;              // coded: marker cells read wrongly (-1: not read)
  double spacing_px = 0;                   // median corner spacing
};

// Throws CalibrationError(InvalidInput) on an empty image or a bad target.
TargetView detectTarget(const cv::Mat& image, const Target& target, const TargetDetectOptions& opt = {},
                        const std::string& source = "image");

// The sub-pixel step of detectTarget (the saddle point, then the blurred X-corner model fit of
// TargetDetectOptions::refine_sigma_frac / corner_model / corner_radius_frac) on a full
// chessboard's corners found by another detector (e.g. findChessboardCorners in
// detectCornersAdaptive): `corners` are inner.area() points in row-major order (index = row *
// inner.width + col, as boardPoints), each a start within a quarter of the spacing. A corner whose
// fits both fail keeps its start; `refined` (optional) says per corner whether the model fit took.
// Throws CalibrationError(InvalidInput) on an empty image, a wrong count or non-finite corners.
std::vector<cv::Point2f> refineChessboardCorners(const cv::Mat& image, const std::vector<cv::Point2f>& corners,
                                                 cv::Size inner, const TargetDetectOptions& opt = {},
                                                 std::vector<char>* refined = nullptr);

struct TargetCalibrateOptions {
  bool fix_aspect = false;   // CALIB_FIX_ASPECT_RATIO (fy/fx = 1)
  bool fix_k3 = false;       // CALIB_FIX_K3
  bool zero_tangent = false;  // CALIB_ZERO_TANGENT_DIST
  // The tangential terms decided from the data (unless zero_tangent): after the outlier rounds
  // with p1, p2 free, a tangent_folds-fold cross-validation over the used views compares the
  // held-out reprojection error with p1, p2 free and at 0; at 0 (and the rounds run again)
  // unless free is lower by more than the difference's standard error over the views (the
  // one-standard-error rule: the simpler model unless the data clearly want the fuller one). Ignored with reject_outliers = false (one plain calibration, as OpenCV's
  // sample).
  bool auto_tangent = true;
  int tangent_folds = 5;
  int min_views = 3;
  // Outliers: a corner whose residual exceeds max(corner_outlier_px, corner_outlier_sigmas x
  // sigma) is dropped, sigma being the corners' noise per axis estimated robustly from the median
  // residual of the active views' corners (the norm of a 2-D Gaussian residual is Rayleigh:
  // median = 1.1774 sigma; 3.4 sigma is its 99.7 % quantile, so 0.3 % of good corners go); a view
  // whose RMS exceeds max(view_outlier_px, view_outlier_factor x the median view RMS), or that
  // keeps fewer than min_corners corners, is rejected; repeated until nothing changes (at most
  // max_rounds). The median, unlike the RMS, is not inflated by the outliers it is to find.
  double corner_outlier_px = 0.1, corner_outlier_sigmas = 3.4;
  double view_outlier_px = 0.6, view_outlier_factor = 2.5;
  int min_corners = 12;
  int max_rounds = 6;
  bool reject_outliers = true;  // false: one calibration with every corner of every found view
  void validate() const;
};

struct ViewReport {
  std::string source;
  bool found = false, used = false;
  std::string reason;
  int corners = 0;          // detected
  int corners_used = 0;     // after corner rejection
  double rms_px = 0;        // reprojection RMS of the used corners (or of all, for a rejected view)
};

struct TargetCalibration {
  Result result;                  // result.images/per_view_error: the used views
  std::vector<ViewReport> views;  // every input view, in order
  int used = 0, found = 0;
  int corners_used = 0;
  bool tangent_zeroed = false;  // p1 = p2 = 0 in the result
  std::string tangential;       // how p1, p2 were decided (their values and sigmas when from the data)
  double sigma_intrinsics[4] = {0, 0, 0, 0};  // 1-sigma of fx, fy, cx, cy (px), cv::calibrateCamera's
};

// Throws CalibrationError(TooFewPoints) with the reasons when fewer than min_views remain.
TargetCalibration calibrateTargets(const std::vector<TargetView>& views, const Target& target, cv::Size image_size,
                                   const TargetCalibrateOptions& opt = {});


}  // namespace rc::calibration
