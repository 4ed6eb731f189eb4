#pragma once
// The pan-bundle capture (docs/calibration.md, "Pan-bundle capture format"): what
// `rc-calibrate pan-bundle` reads and the calibration in the loop writes (SimCalibrationConfig::
// pan_capture_dir, `rc-experiment-board --write-capture DIR`). A folder:
//   capture.txt          the index: one record a line, fields separated by blanks, '#' comments
//     format rc-pan-capture 1
//     board COLSxROWS SQUARE_M MARGIN_M WIDTHxHEIGHT_M   the chessboard's inner corners and square,
//                                                      its outer edge MARGIN_M beyond them, the outer size
//     intrinsics FILE                                   (optional) the thermal camera, OpenCV YAML
//     placement ID SWEEP.ply START_US END_US            one board placement: the parked laser's sweep
//     view ID IMAGE.png PAN_RAD STAMP_US                one thermal frame of placement ID at a pan reading
//   sweeps/*.ply         x y z (m, the laser head's frame) with float line, beam (the scan grid)
//   thermal/*.png        8-bit or 16-bit grey thermal frames (16-bit: counts, normalised on reading)
//   pan_views.csv        image,pan_rad,placement (the same views for `rc-calibrate thermal-pan`)
// Paths are relative to the folder. Stamps are microseconds of the laser host's clock.
#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/intrinsics.hpp>

#include <opencv2/core.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rc::pan_capture {

// Bad input (a missing file, a malformed line): the message names the file and line.
struct CaptureError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Placement {
  int id = 0;
  std::string sweep;  // relative to the folder
  std::int64_t start_us = 0, end_us = 0;
};

struct View {
  int placement = 0;
  std::string image;  // relative to the folder
  double pan_rad = 0;
  std::int64_t stamp_us = 0;
};

struct Capture {
  std::string dir;
  rc::calibration::Board board{{5, 7}, 0.05};
  double margin_m = 0.05;
  rc::calibration::RectBoard rect;  // 0.30 x 0.40 m
  std::string intrinsics;           // relative to the folder, or empty
  std::vector<Placement> placements;  // in the index's order
  std::vector<View> views;            // in the index's order
  std::string path(const std::string& relative) const;  // the file in the folder
};

// Reads DIR/capture.txt; checks that every view's placement exists and that ids are unique
// (not the files themselves). Throws CaptureError.
Capture readCapture(const std::string& dir);

// A sweep PLY (x y z with float line, beam) as a scan grid. Throws CaptureError.
rc::calibration::LaserGrid readSweep(const std::string& path);
// The grid's returns (NaN = none) as such a PLY.
void writeSweep(const std::string& path, const rc::calibration::LaserGrid& grid);

// An 8-bit grey frame (a 16-bit one normalised to 8 bits as the detector takes it). Throws CaptureError.
cv::Mat readThermal(const std::string& path);

// Writes a capture as it is taken: placements and their views, then finish() writes the index.
class Writer {
 public:
  // Creates DIR, DIR/sweeps and DIR/thermal. Throws std::runtime_error.
  Writer(const std::string& dir, const rc::calibration::Board& board, double margin_m,
         const rc::calibration::RectBoard& rect);
  void setIntrinsics(const rc::calibration::Result& thermal);  // DIR/thermal.yml
  void addComment(const std::string& line);                     // a '#' line at the index's top
  int addPlacement(const rc::calibration::LaserGrid& sweep, std::int64_t start_us, std::int64_t end_us);
  void addView(int placement, const cv::Mat& image, double pan_rad, std::int64_t stamp_us);
  void finish();  // DIR/capture.txt, DIR/pan_views.csv
  const Capture& capture() const { return cap_; }

 private:
  Capture cap_;
  std::vector<std::string> comments_;
};

}  // namespace rc::pan_capture
