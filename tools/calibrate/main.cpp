// rc-calibrate intrinsics --images 'DIR/left*.jpg' --board 9x6 --square 0.025 --out FILE.yml
//                         [--fix-aspect] [--refine-window N] [--refine-epsilon PX] [--min-views N] [--adaptive]
// rc-calibrate extrinsics --camera CAM.yml --sweeps 'DIR/pair_*.ply' --images 'DIR/pair_*.png' --out FILE.yml
// rc-calibrate thermal-pan --camera THERMAL.yml --views VIEWS.csv --nominal 'x y z r p y' [--portrait] --out FILE.yml
// rc-calibrate laser-placement --recording FILE.rcrec --rig RIG.conf --out NEW_RIG.conf [...]
// rc-calibrate pan-bundle --capture DIR --rig RIG.conf --out NEW_RIG.conf [...]
// intrinsics: detects the chessboard in each image (one progress line each), calibrates the camera
// (Zhang's method, 5 distortion coefficients) and writes OpenCV YAML that the camera component
// (Camera.Intrinsics) and the simulator (Simulator.Camera.Intrinsics) read.
// extrinsics: laser-camera T_camera_laser from board poses (docs/calibration.md).
// thermal-pan: the thermal camera's pose on its pan table, T_pan_camera (docs/calibration.md).
// laser-placement: the laser head's placement on the robot from a recorded drive (laser_placement.cpp).
// pan-bundle: the thermal pan table's axis against the laser and the camera on it, from a
// pan-bundle capture (pan_bundle_cli.cpp, pan_capture.hpp).
#include "laser_placement.hpp"
#include "pan_bundle_cli.hpp"

#include <rc/calibration/board_detect.hpp>
#include <rc/calibration/board_pairs.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/pan.hpp>
#include <rc/calibration/rig_yaml.hpp>
#include <rc/calibration/target.hpp>
#include <rc/io/cloud.hpp>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/core/utils/logger.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

namespace {

const char* kUsage =
    "usage: rc-calibrate intrinsics --images 'DIR/left*.jpg' --board 9x6 --square 0.025 --out FILE.yml\n"
    "                               [--fix-aspect] [--refine-window N] [--refine-epsilon PX] [--min-views N]\n"
    "                               [--adaptive] [--board-type chessboard|coded|charuco] [--board-file FILE]\n"
    "                               [--marker M] [--marker-bits BITS] [--hidden-squares N] [--dictionary NAME]\n"
    "                               [--charuco-marker M] [--min-corners N] [--require-ids] [--zero-tangent] [--fix-k3]\n"
    "                               [--free-tangent] [--keep-outliers]\n"
    "       rc-calibrate extrinsics --camera CAM.yml --sweeps 'DIR/pair_*.ply' --images 'DIR/pair_*.png'\n"
    "                               --out LASER_CAM.yml [--board 5x7] [--square 0.05] [--margin 0.05]\n"
    "                               [--board-size 0.30x0.40] [--corner-sigma PX] [--plane-sigma M] [--no-planes]\n"
    "                               [--chessboard-sigma PX] [--no-joint]\n"
    "       rc-calibrate thermal-pan --camera THERMAL.yml --views VIEWS.csv --nominal 'x y z roll pitch yaw'\n"
    "                               [--portrait] --out PAN.yml [--board 5x7] [--square 0.05] [--margin 0.05]\n"
    "%s"
    "%s"
    "intrinsics:\n"
    "  --board COLSxROWS   inner corners of the chessboard\n"
    "  --square M          side of a square in metres\n"
    "  --fix-aspect        fix fx/fy = 1 (CALIB_FIX_ASPECT_RATIO)\n"
    "  --refine-window N   cornerSubPix winSize (half window), default 11 as OpenCV's sample; 0 = off\n"
    "  --refine-epsilon PX cornerSubPix stops when a corner moves less than this (default 0.1, as the sample)\n"
    "  --min-views N       fewest boards to accept (default 3)\n"
    "  --adaptive          sub-pixel window from the corner spacing, SB detector as fallback (small boards)\n"
    "  --board-type T      chessboard (default; whole boards as OpenCV finds them, else partial views in\n"
    "                      their own grid coordinates), coded (chessboard with a marker in its centre: board\n"
    "                      ids even in partial views), charuco (OpenCV's ChArUco, --dictionary, --charuco-marker)\n"
    "  --board-file FILE   the board described in a file (docs/calibration.md) instead of the flags\n"
    "  --marker M          coded: the marker's side in metres incl. its black border (default 0.1615, MRT board)\n"
    "  --marker-bits BITS  coded: its data cells row by row, 1 = white (default 011/110/010, MRT board)\n"
    "  --hidden-squares N  coded: side in squares of the white field around the marker (default 4)\n"
    "  --dictionary NAME   charuco: OpenCV dictionary, e.g. DICT_4X4_50; --charuco-marker M: marker side\n"
    "  --min-corners N     fewest corners a view must keep (default 12)\n"
    "  --require-ids       use only views whose corners got board indices (marker read / whole board)\n"
    "  --zero-tangent      p1 = p2 = 0 (CALIB_ZERO_TANGENT_DIST); --fix-k3: k3 = 0. Otherwise p1, p2 are\n"
    "                      decided from the data (5-fold cross-validation over the views; fixed at 0 unless\n"
    "                      they lower the held-out error by more than its standard error)\n"
    "  --free-tangent      p1, p2 always estimated (no decision)\n"
    "  Views whose reprojection error stands out (or that keep too few corners after dropping outlying\n"
    "  corners) are rejected automatically; the summary says how many were used. --keep-outliers: one\n"
    "  calibration with every corner of every view found (as OpenCV's calibration sample does).\n"
    "extrinsics (T_camera_laser, the laser's sweep frame into the camera's optical frame):\n"
    "  --camera FILE       the camera's intrinsics (OpenCV YAML, from 'intrinsics')\n"
    "  --sweeps PATTERN    one PLY per board pose: x y z (laser frame) and float line, beam (grid indices)\n"
    "  --images PATTERN    one image per board pose (same sorted order as the sweeps), 8-bit, board dark/light\n"
    "  --board-size WxH    the board's outer size in metres (default 0.30x0.40); the chessboard's inner\n"
    "                      corners (--board, --square) sit --margin inside its edge\n"
    "  --corner-sigma PX   weight of the corner reprojection residuals (default 3)\n"
    "  --plane-sigma M     weight of the laser-point-to-board-plane residuals (default 0.01); --no-planes: off\n"
    "  --chessboard-sigma PX  then the joint refinement (extrinsics with every board's pose, from the\n"
    "                      chessboard corners, default 0.1 px, and the plane residuals); --no-joint: skip it\n"
    "thermal-pan (T_pan_camera: camera pose at pan q = Rz(q) * T_pan_camera):\n"
    "  --views FILE        CSV lines 'image,pan_rad,placement' (relative paths from the CSV's folder)\n"
    "  --nominal POSE      the drawing's camera body pose on the pan table (fixes the angle about the axis\n"
    "                      and the offset along it, which pan rotations cannot measure)\n"
    "  --portrait          the camera is mounted rolled a quarter turn (as Rig.Thermal.Portrait)\n"
    "laser-placement (Rig.RobotFromHead and the cameras with it, from a recording of a drive; its own\n"
    "  options: rc-calibrate laser-placement --help)\n"
    "pan-bundle (Rig.Thermal.RobotFromPan and Rig.Thermal.PanFromCamera against the laser, from a\n"
    "  pan-bundle capture; its own options: rc-calibrate pan-bundle --help)\n"
    "exit status (intrinsics, extrinsics, thermal-pan): 0 written; 2 bad input or too little of it (an\n"
    "  option, a missing or unreadable file, too few boards; one line on stderr, nothing written); 1 other\n"
    "  errors. laser-placement and pan-bundle add 3: refused (the data cannot constrain the fit).\n";

void printUsage(std::FILE* f) {
  std::fprintf(f, kUsage, rc::calibrate_tool::kLaserPlacementUsage, rc::calibrate_tool::kPanBundleUsage);
}

double toDouble(const std::string& key, const std::string& v) {
  size_t used = 0;
  double d = 0;
  try {
    d = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty()) throw std::runtime_error(key + ": '" + v + "' is not a number");
  return d;
}

int toInt(const std::string& key, const std::string& v) {
  size_t used = 0;
  int i = 0;
  try {
    i = std::stoi(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || v.empty()) throw std::runtime_error(key + ": '" + v + "' is not an integer");
  return i;
}

int intrinsics(int argc, char** argv) {
  namespace cal = rc::calibration;
  std::string images, board_text, out, board_file, type_text = "chessboard", bits;
  double square = 0, marker = 0, charuco_marker = 0;
  int hidden = -1;
  bool have_square = false;
  std::string dictionary;
  cal::DetectOptions dopt;
  cal::TargetDetectOptions topt;
  cal::TargetCalibrateOptions copt;
  bool adaptive = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
      return argv[++i];
    };
    if (a == "--images") images = value();
    else if (a == "--board") board_text = value();
    else if (a == "--square") square = toDouble(a, value()), have_square = true;
    else if (a == "--out") out = value();
    else if (a == "--fix-aspect") copt.fix_aspect = true;
    else if (a == "--fix-k3") copt.fix_k3 = true;
    else if (a == "--zero-tangent") copt.zero_tangent = true;
    else if (a == "--free-tangent") copt.auto_tangent = false;
    else if (a == "--refine-window") dopt.refine_window = toInt(a, value());
    else if (a == "--refine-epsilon") dopt.refine_epsilon = toDouble(a, value());
    else if (a == "--min-views") copt.min_views = toInt(a, value());
    else if (a == "--min-corners") topt.min_corners = copt.min_corners = toInt(a, value());
    else if (a == "--adaptive") adaptive = true;
    else if (a == "--board-type") type_text = value();
    else if (a == "--board-file") board_file = value();
    else if (a == "--marker") marker = toDouble(a, value());
    else if (a == "--marker-bits") bits = value();
    else if (a == "--hidden-squares") hidden = toInt(a, value());
    else if (a == "--dictionary") dictionary = value();
    else if (a == "--charuco-marker") charuco_marker = toDouble(a, value());
    else if (a == "--require-ids") topt.require_identified = true;
    else if (a == "--keep-outliers") copt.reject_outliers = false;
    else if (a == "-h" || a == "--help") { printUsage(stdout); return 0; }
    else if (!a.empty() && a[0] != '-')
      throw std::runtime_error("unexpected argument '" + a + "' (quote the --images pattern so the shell does not expand it)");
    else throw std::runtime_error("unknown option '" + a + "'");
  }
  dopt.adaptive = adaptive;
  if (images.empty()) throw std::runtime_error("--images PATTERN is required");
  if (out.empty()) throw std::runtime_error("--out FILE.yml is required");
  if (dopt.refine_window < 0) throw std::runtime_error("--refine-window must be >= 0");

  cal::Target target;
  if (!board_file.empty()) {
    target = cal::readTarget(board_file);
  } else {
    if (board_text.empty()) throw std::runtime_error("--board COLSxROWS (or --board-file FILE) is required");
    if (!have_square) throw std::runtime_error("--square METRES is required");
    try {
      target.type = cal::parseTargetType(type_text);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string("--board-type: ") + e.what());
    }
    target.inner = cal::parseBoardSize(board_text);
    target.square_m = square;
    if (target.type == cal::TargetType::Coded) {
      // The MRT board's marker unless told otherwise.
      const cal::Target mrt = cal::mrtCodedTarget();
      target.marker_m = marker > 0 ? marker : mrt.marker_m;
      target.hidden_squares = hidden >= 0 ? hidden : mrt.hidden_squares;
      target.marker_bits = mrt.marker_bits;
      if (!bits.empty()) {
        target.marker_bits.clear();
        for (char c : bits) {
          if (c == '0' || c == '1') target.marker_bits.push_back(c - '0');
          else if (c != '/') throw std::runtime_error("--marker-bits: 0 and 1 only, rows may be separated by '/'");
        }
      }
    }
    if (target.type == cal::TargetType::Charuco) {
      target.charuco_marker_m = charuco_marker;
      if (!dictionary.empty()) {
        try {
          target.dictionary = cal::parseDictionary(dictionary);
        } catch (const std::invalid_argument& e) {
          throw std::runtime_error(std::string("--dictionary: ") + e.what());
        }
      }
    }
    try {
      target.validate();
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(e.what());
    }
  }
  const cal::Board board = target.chessboard();
  board.validate();
  const auto paths = cal::expandPattern(images);
  std::printf("calibrating from %zu images, %s board %dx%d inner corners, square %g m%s\n", paths.size(),
              cal::targetTypeName(target.type), board.inner.width, board.inner.height, board.square,
              copt.fix_aspect ? ", fixed aspect ratio" : "");
  std::vector<cal::TargetView> views;
  cv::Size size;
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    const cv::Mat img = cv::imread(p, cv::IMREAD_UNCHANGED);  // 8- or 16-bit as stored
    if (img.empty()) throw std::runtime_error("cannot read image '" + p + "' (missing or not an image)");
    if (size.empty()) size = img.size();
    else if (img.size() != size)
      throw std::runtime_error("image '" + p + "' is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                               ", the first image is " + std::to_string(size.width) + "x" + std::to_string(size.height));
    cal::TargetView v;
    v.source = p;
    v.image_size = img.size();
    if (target.type == cal::TargetType::Chessboard && img.depth() == CV_8U) {
      // A whole board as OpenCV finds it (as before), then partial views.
      const cal::View cv_view = adaptive ? cal::detectCornersAdaptive(img, board, dopt, p) : cal::detectCorners(img, board, dopt, p);
      if (cv_view.found) {
        v.found = v.identified = true;
        v.reason = "whole board (findChessboardCorners)";
        v.image_points = cv_view.corners;
        v.object_points = cal::boardPoints(board);
        for (int k = 0; k < board.inner.area(); ++k) v.ids.push_back(k);
      }
    }
    if (!v.found) v = cal::detectTarget(img, target, topt, p);
    std::printf("[%zu/%zu] %s: ", i + 1, paths.size(), p.c_str());
    if (v.found)
      std::printf("board found, %zu corners%s (%s)\n", v.image_points.size(), v.identified ? " with board ids" : "",
                  v.reason.c_str());
    else
      std::printf("NO BOARD (%s)\n", v.reason.c_str());
    std::fflush(stdout);
    views.push_back(std::move(v));
  }
  const auto tc = cal::calibrateTargets(views, target, size, copt);
  const auto& r = tc.result;
  const size_t without = size_t(std::count_if(views.begin(), views.end(), [](const cal::TargetView& v) { return !v.found; }));
  std::printf("used %d of %zu images (%zu without a board, %zu rejected as outliers), %d corners\n", tc.used,
              views.size(), without, views.size() - without - size_t(tc.used), tc.corners_used);
  for (const auto& v : tc.views)
    if (v.found)
      std::printf("  %-40s %-5s %3d/%3d corners, reprojection %.4f px%s%s\n", v.source.c_str(), v.used ? "used" : "NOT",
                  v.corners_used, v.corners, v.rms_px, v.used ? "" : ": ", v.used ? "" : v.reason.c_str());
  std::printf("image      %dx%d\n", r.image_size.width, r.image_size.height);
  std::printf("fx fy      %.4f %.4f\n", r.fx(), r.fy());
  std::printf("cx cy      %.4f %.4f\n", r.cx(), r.cy());
  std::printf("distortion k1 %.6f k2 %.6f p1 %.6f p2 %.6f k3 %.6f\n", r.distortion[0], r.distortion[1],
              r.distortion[2], r.distortion[3], r.distortion[4]);
  std::printf("tangential %s\n", tc.tangential.c_str());
  std::printf("reprojection error %.4f px (RMS over all corners used)\n", r.mean_error);
  cal::writeYaml(out, r);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

namespace cal = rc::calibration;

struct Args {
  std::map<std::string, std::string> values;
  std::map<std::string, bool> flags;
};

// Options of a subcommand: those in `with_value` take one value, those in `flags` none.
Args parseArgs(int argc, char** argv, const std::vector<std::string>& with_value, const std::vector<std::string>& flags) {
  Args a;
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (std::find(with_value.begin(), with_value.end(), k) != with_value.end()) {
      if (i + 1 >= argc) throw std::runtime_error(k + " needs a value");
      a.values[k] = argv[++i];
    } else if (std::find(flags.begin(), flags.end(), k) != flags.end()) {
      a.flags[k] = true;
    } else if (!k.empty() && k[0] != '-') {
      throw std::runtime_error("unexpected argument '" + k + "' (quote patterns so the shell does not expand them)");
    } else {
      throw std::runtime_error("unknown option '" + k + "'");
    }
  }
  return a;
}

std::string need(const Args& a, const std::string& k, const std::string& what) {
  auto it = a.values.find(k);
  if (it == a.values.end()) throw std::runtime_error(k + " " + what + " is required");
  return it->second;
}

std::string get(const Args& a, const std::string& k, const std::string& def) {
  auto it = a.values.find(k);
  return it == a.values.end() ? def : it->second;
}

cal::Board chessboard(const Args& a) {
  cal::Board b{cal::parseBoardSize(get(a, "--board", "5x7")), toDouble("--square", get(a, "--square", "0.05"))};
  b.validate();
  return b;
}

int extrinsics(int argc, char** argv) {
  const auto a = parseArgs(argc, argv,
                           {"--camera", "--sweeps", "--images", "--out", "--board", "--square", "--margin",
                            "--board-size", "--corner-sigma", "--plane-sigma", "--chessboard-sigma"},
                           {"--no-planes", "--no-joint"});
  const auto cam = cal::cameraModel(cal::readYaml(need(a, "--camera", "CAM.yml")));
  const auto sweeps = cal::expandPattern(need(a, "--sweeps", "PATTERN"));
  const auto images = cal::expandPattern(need(a, "--images", "PATTERN"));
  const std::string out = need(a, "--out", "FILE.yml");
  const cal::Board board = chessboard(a);
  const double margin = toDouble("--margin", get(a, "--margin", "0.05"));
  cal::RectBoard rect;
  {
    const std::string s = get(a, "--board-size", "0.30x0.40");
    const auto x = s.find_first_of("xX");
    if (x == std::string::npos) throw std::runtime_error("--board-size: expected WxH in metres, got '" + s + "'");
    rect.width = toDouble("--board-size", s.substr(0, x));
    rect.height = toDouble("--board-size", s.substr(x + 1));
    if (!(rect.width > 0 && rect.height > 0)) throw std::runtime_error("--board-size must be positive");
  }
  if (sweeps.size() != images.size())
    throw std::runtime_error(std::to_string(sweeps.size()) + " sweeps but " + std::to_string(images.size()) +
                             " images: give one image per sweep");
  std::vector<cal::LaserBoard> lboards;
  std::vector<cal::ImageBoard> ibs;
  for (size_t i = 0; i < sweeps.size(); ++i) {
    const auto cloud = rc::io::readPly(sweeps[i]);
    const auto* line = cloud.find("line");
    const auto* beam = cloud.find("beam");
    if (!line || !beam) throw std::runtime_error("'" + sweeps[i] + "' has no float 'line' and 'beam' properties");
    cal::LaserGrid g;
    for (size_t k = 0; k < cloud.size(); ++k) {
      if (!((*line)[k] >= 0 && (*beam)[k] >= 0 && (*line)[k] < 1e6 && (*beam)[k] < 1e6))
        throw std::runtime_error("'" + sweeps[i] + "': bad line/beam index at vertex " + std::to_string(k));
      g.lines = std::max(g.lines, int((*line)[k]) + 1);
      g.beams = std::max(g.beams, int((*beam)[k]) + 1);
    }
    g.points.assign(size_t(g.lines) * size_t(g.beams), Eigen::Vector3f::Constant(std::nanf("")));
    for (size_t k = 0; k < cloud.size(); ++k)
      g.points[size_t((*line)[k]) * size_t(g.beams) + size_t((*beam)[k])] = Eigen::Vector3f(cloud.x[k], cloud.y[k], cloud.z[k]);
    const cv::Mat img = cv::imread(images[i], cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw std::runtime_error("cannot read image '" + images[i] + "'");
    const auto ib = cal::detectBoardInImage(img, board, margin, cam);
    if (!ib) {
      std::printf("[%zu/%zu] %s: NO BOARD in the image, pair skipped\n", i + 1, sweeps.size(), images[i].c_str());
      continue;
    }
    cal::LaserBoard b;
    try {
      b = cal::detectBoardInSweep(g, rect);
    } catch (const cal::CalibrationError& e) {
      std::printf("[%zu/%zu] %s: %s, pair skipped\n", i + 1, sweeps.size(), sweeps[i].c_str(), e.what());
      continue;
    }
    std::printf("[%zu/%zu] board: %zu laser points (plane rms %.1f mm, edge rms %.1f mm), image PnP %.3f px\n", i + 1,
                sweeps.size(), b.inliers.size(), b.plane_rms_m * 1e3, b.edge_rms_m * 1e3, ib->pnp_rms_px);
    ibs.push_back(*ib);
    lboards.push_back(std::move(b));
  }
  const auto pairs = cal::pairBoards(cam, lboards, ibs);
  const auto& m = pairs.match;
  const auto& lin = pairs.linear;
  const auto& planes = pairs.planes;
  cal::RefineOptions ro;
  ro.pixel_sigma = toDouble("--corner-sigma", get(a, "--corner-sigma", "3"));
  ro.plane_sigma_m = toDouble("--plane-sigma", get(a, "--plane-sigma", "0.01"));
  ro.use_planes = !a.flags.count("--no-planes");
  const auto ref = cal::refineExtrinsics(cam, lin.T_camera_laser, m.laser_points, pairs.pixels, planes, ro);
  auto show = [](const char* what, const rc::geometry::Isometry3d& T) {
    const auto v = rc::geometry::toXyzRpy(T.inverse());
    std::printf("%-8s camera in the laser frame: x %.4f y %.4f z %.4f m, roll %.3f pitch %.3f yaw %.3f deg\n", what,
                v[0], v[1], v[2], v[3] * 180 / M_PI, v[4] * 180 / M_PI, v[5] * 180 / M_PI);
  };
  std::printf("%zu boards, %zu corner correspondences\n", lboards.size(), m.laser_points.size());
  show("linear", lin.T_camera_laser);
  std::printf("         (linear fx %.2f fy %.2f, pinhole rms %.3f px)\n", lin.fx, lin.fy, lin.rms_px);
  show("refined", ref.T_camera_laser);
  std::printf("         (corner rms %.3f px, plane rms %.2f mm, %d iterations)\n", ref.rms_px, ref.rms_plane_m * 1e3,
              ref.iterations);
  rc::geometry::Isometry3d result = ref.T_camera_laser;
  if (ro.use_planes && !a.flags.count("--no-joint")) {
    // Joint refinement: extrinsics with every board's pose, from the chessboard corners and the
    // laser points on each board's plane.
    const std::vector<cal::JointBoard> jb = cal::jointBoards(board, ibs, planes);
    cal::JointOptions jo;
    jo.corner_sigma_px = toDouble("--chessboard-sigma", get(a, "--chessboard-sigma", "0.1"));
    jo.plane_sigma_m = ro.plane_sigma_m;
    const auto joint = cal::refineExtrinsicsJoint(cam, ref.T_camera_laser, jb, jo);
    show("joint", joint.T_camera_laser);
    std::printf("         (chessboard rms %.3f px, plane rms %.2f mm, %d iterations)\n", joint.rms_px,
                joint.rms_plane_m * 1e3, joint.iterations);
    result = joint.T_camera_laser;
  }
  cal::writeTransformYaml(out, "T_camera_laser", result,
                          "rc-calibrate extrinsics: camera optical frame <- laser sweep frame");
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

int thermalPan(int argc, char** argv) {
  const auto a = parseArgs(argc, argv, {"--camera", "--views", "--nominal", "--out", "--board", "--square", "--margin"},
                           {"--portrait"});
  const auto cam = cal::cameraModel(cal::readYaml(need(a, "--camera", "THERMAL.yml")));
  const std::string list = need(a, "--views", "VIEWS.csv");
  const std::string out = need(a, "--out", "FILE.yml");
  const cal::Board board = chessboard(a);
  const double margin = toDouble("--margin", get(a, "--margin", "0.05"));
  rc::geometry::Isometry3d body;
  try {
    body = rc::geometry::parseXyzRpy(need(a, "--nominal", "'x y z roll pitch yaw'"));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(std::string("--nominal: ") + e.what());
  }
  rc::geometry::Isometry3d opt = rc::geometry::Isometry3d::Identity();
  opt.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // optical z = body x, x = -body y, y = -body z
  if (a.flags.count("--portrait")) opt.linear() = opt.linear() * rc::geometry::Rz(M_PI / 2);
  std::ifstream f(list);
  if (!f) throw std::runtime_error("cannot read '" + list + "'");
  const std::string dir = std::filesystem::path(list).parent_path().string();
  std::vector<cal::PanView> views;
  std::string text;
  int n = 0;
  while (std::getline(f, text)) {
    ++n;
    if (text.empty() || text[0] == '#') continue;
    std::stringstream ss(text);
    std::string name, pan, placement;
    if (!std::getline(ss, name, ',') || !std::getline(ss, pan, ',') || !std::getline(ss, placement))
      throw std::runtime_error(list + ":" + std::to_string(n) + ": expected 'image,pan_rad,placement'");
    const std::string path = std::filesystem::path(name).is_absolute() ? name : (std::filesystem::path(dir) / name).string();
    const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (img.empty()) throw std::runtime_error(list + ":" + std::to_string(n) + ": cannot read image '" + path + "'");
    const auto ib = cal::detectBoardInImage(img, board, margin, cam);
    if (!ib) {
      std::printf("%s: NO BOARD, skipped\n", path.c_str());
      continue;
    }
    cal::PanView v;
    v.pan_rad = toDouble(list + ":" + std::to_string(n) + " pan", pan);
    v.placement = toInt(list + ":" + std::to_string(n) + " placement", placement);
    v.corners = ib->corners;
    views.push_back(v);
  }
  cal::PanOptions po;
  po.nominal_T_pan_camera = body * opt;
  const auto r = cal::calibratePan(cam, board, margin, views, po);
  const auto v = rc::geometry::toXyzRpy(r.T_pan_camera * opt.inverse());
  std::printf("%d views; reprojection %.3f px\n", r.views, r.rms_px);
  std::printf("pan axis in the camera frame: direction %.5f %.5f %.5f, through %.4f %.4f %.4f m\n", r.axis_camera.x(),
              r.axis_camera.y(), r.axis_camera.z(), r.axis_point_camera.x(), r.axis_point_camera.y(),
              r.axis_point_camera.z());
  std::printf("camera body on the pan table (Rig.Thermal.PanFromCamera): %.4f %.4f %.4f %.5f %.5f %.5f\n", v[0], v[1],
              v[2], v[3], v[4], v[5]);
  cal::writeTransformYaml(out, "T_pan_camera", r.T_pan_camera,
                          "rc-calibrate thermal-pan: optical frame in the pan table frame, T_base_camera(q) = Rz(q) T_pan_camera");
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help") {
    printUsage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  if (cmd == "laser-placement") return rc::calibrate_tool::laserPlacement(argc, argv);
  if (cmd != "intrinsics" && cmd != "extrinsics" && cmd != "thermal-pan" && cmd != "pan-bundle") {
    std::fprintf(stderr,
                 "rc-calibrate: unknown command '%s' (have: intrinsics, extrinsics, thermal-pan, laser-placement, pan-bundle)\n",
                 argv[1]);
    return 2;
  }
  // Our errors say what went wrong in one line; OpenCV's own log lines would only repeat them.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  if (cmd == "pan-bundle") return rc::calibrate_tool::panBundle(argc, argv);
  try {
    if (cmd == "extrinsics") return extrinsics(argc, argv);
    if (cmd == "thermal-pan") return thermalPan(argc, argv);
    return intrinsics(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rc-calibrate %s: %s\n", cmd.c_str(), e.what());
    // Our input checks and the library's throw these: bad input, one line, nothing written.
    const bool input = dynamic_cast<const std::runtime_error*>(&e) || dynamic_cast<const std::invalid_argument*>(&e);
    return input ? 2 : 1;
  }
}
