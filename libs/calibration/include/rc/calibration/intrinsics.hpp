#pragma once
// Camera intrinsics from chessboard views (Zhang's method, through OpenCV): corner detection with
// sub-pixel refinement, cv::calibrateCamera with 5 distortion coefficients (k1 k2 p1 p2 k3), and
// OpenCV YAML that components/camera (readIntrinsics) and the simulator
// (Simulator.Camera.Intrinsics) read. Errors are std::runtime_error naming the file or the input.
#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

namespace rc::calibration {

// A planar chessboard: inner corners (columns x rows, e.g. 9x6) and the square side in metres.
struct Board {
  cv::Size inner{9, 6};
  double square = 0.025;
  void validate() const;  // throws std::runtime_error: fewer than 2x2 inner corners, square <= 0
};

// Parses "9x6" (also "9X6"); throws std::runtime_error on anything else.
cv::Size parseBoardSize(const std::string& text);

// The board's corners in its own frame (z = 0), row by row, as findChessboardCorners orders them.
std::vector<cv::Point3f> boardPoints(const Board& board);

struct DetectOptions {
  // cornerSubPix's winSize (half the side of the search window), as OpenCV's calibration sample
  // passes it: 11 there, i.e. Size(11, 11). 0 disables the sub-pixel refinement.
  int refine_window = 11;
  // cornerSubPix's stopping rule: at most refine_iterations, or a corner moving less than
  // refine_epsilon px. 30 and 0.1 are OpenCV's calibration sample's, which produced the published
  // result for OpenCV's left01-14 set; a tighter epsilon moves the corners (and the result) a little.
  int refine_iterations = 30;
  double refine_epsilon = 0.1;
  bool fast_check = true;  // CALIB_CB_FAST_CHECK: quick rejection of views without a board
  bool adaptive = false;   // detectInFiles: use detectCornersAdaptive (below)
  // detectCornersAdaptive: after cornerSubPix, the blurred X-corner model fit of target.hpp
  // (refineChessboardCorners: two straight edges through the corner, fitted to the pixels within
  // 0.4 x the distance to the nearest parallel grid line). On rendered thermal boards it is about
  // twice as accurate as cornerSubPix (docs/calibration.md, "Boards in thermal views").
  bool corner_model = false;
};

struct View {
  std::string source;  // file name or caller's label
  bool found = false;
  std::vector<cv::Point2f> corners;  // board.inner.area() points when found
};

// Corners in one image (grey or BGR). Throws on an empty image.
View detectCorners(const cv::Mat& image, const Board& board, const DetectOptions& opt = {},
                   const std::string& source = "image");

// For rendered or low-resolution boards: the sub-pixel window is set from the board's size in the
// image (0.4 x the smallest corner spacing, at least 2, at most options.refine_window), so that it
// never reaches past the neighbouring corners; if findChessboardCorners misses the board, the
// sector-based detector (findChessboardCornersSB) is tried.
View detectCornersAdaptive(const cv::Mat& image, const Board& board, const DetectOptions& opt = {},
                           const std::string& source = "image");

struct Detections {
  cv::Size image_size;               // common size of every image
  std::vector<View> views;           // one per input, in order
  std::vector<std::string> failed;   // sources where no board was found
  std::vector<std::vector<cv::Point2f>> cornerSets() const;  // found views only
  std::vector<std::string> usedSources() const;              // found views only
};

// Reads and detects every file; progress(i, n, view) after each. Throws std::runtime_error naming
// the file for an unreadable image, or for an image whose size differs from the first one's.
Detections detectInFiles(const std::vector<std::string>& paths, const Board& board,
                         const DetectOptions& opt = {},
                         const std::function<void(size_t, size_t, const View&)>& progress = {});

// Expands a shell pattern (glob(3), sorted); throws if nothing matches.
std::vector<std::string> expandPattern(const std::string& pattern);

struct CalibrateOptions {
  bool fix_aspect = false;  // CALIB_FIX_ASPECT_RATIO with fy/fx = 1
  int min_views = 3;        // fewer boards than this is an error
};

struct Result {
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
  cv::Size image_size;
  Board board;
  int flags = 0;                        // OpenCV calibration flags used
  std::vector<std::string> images;      // views used, in order
  std::vector<double> per_view_error;   // RMS per view (px)
  double mean_error = 0;                // sqrt(total squared error / total points) (px)
  double opencv_rms = 0;                // what cv::calibrateCamera returned
  std::vector<cv::Vec3d> rvecs, tvecs;  // board pose per view (camera <- board)

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }
};

// Calibrates from corner sets (each board.inner.area() points, same order as boardPoints).
// names labels the views (may be empty). Throws on too few views, mismatched counts, bad board.
Result calibrate(const std::vector<std::vector<cv::Point2f>>& corners, const Board& board,
                 cv::Size image_size, const CalibrateOptions& opt = {},
                 const std::vector<std::string>& names = {});
// Convenience: the found views of a detection; the error for too few lists the failed images.
Result calibrate(const Detections& det, const Board& board, const CalibrateOptions& opt = {});

// OpenCV YAML: camera_matrix, distortion_coefficients (5x1), image_width, image_height,
// avg_reprojection_error, flags, plus nframes, board_width, board_height, square_size and
// per_view_reprojection_errors. Throws std::runtime_error naming the file.
void writeYaml(const std::string& path, const Result& r);
// Reads what writeYaml writes (and OpenCV's sample output). Needs camera_matrix (3x3), image_width
// and image_height; the rest is optional.
Result readYaml(const std::string& path);

}  // namespace rc::calibration
