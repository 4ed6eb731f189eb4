#include <rc/calibration/camera_yaml.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/target.hpp>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace rc::calibration {

namespace {
[[noreturn]] void fail(const std::string& msg) { throw std::runtime_error("calibration: " + msg); }

std::string sizeText(cv::Size s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }
}  // namespace

void Board::validate() const {
  if (inner.width < 2 || inner.height < 2)
    fail("bad board size " + sizeText(inner) + ": need at least 2x2 inner corners");
  if (!(std::isfinite(square) && square > 0)) {
    std::ostringstream m;
    m << "bad square size " << square << ": must be > 0 (metres)";
    fail(m.str());
  }
}

cv::Size parseBoardSize(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra) || w < 2 || h < 2)
    fail("bad board size '" + text + "': expected COLSxROWS inner corners, e.g. 9x6");
  return {w, h};
}

std::vector<cv::Point3f> boardPoints(const Board& board) {
  board.validate();
  std::vector<cv::Point3f> pts;
  pts.reserve(size_t(board.inner.area()));
  for (int r = 0; r < board.inner.height; ++r)
    for (int c = 0; c < board.inner.width; ++c)
      pts.emplace_back(float(c * board.square), float(r * board.square), 0.f);
  return pts;
}

View detectCorners(const cv::Mat& image, const Board& board, const DetectOptions& opt, const std::string& source) {
  board.validate();
  if (image.empty()) fail("empty image '" + source + "'");
  if (opt.refine_window < 0) fail("bad refinement window " + std::to_string(opt.refine_window));
  if (opt.refine_window > 0 && (opt.refine_iterations < 1 || !(opt.refine_epsilon >= 0)))
    fail("bad refinement stopping rule: iterations must be >= 1 and epsilon >= 0");
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  View v;
  v.source = source;
  int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
  if (opt.fast_check) flags |= cv::CALIB_CB_FAST_CHECK;
  v.found = cv::findChessboardCorners(gray, board.inner, v.corners, flags);
  if (!v.found || int(v.corners.size()) != board.inner.area()) {
    v.found = false;
    v.corners.clear();
    return v;
  }
  if (opt.refine_window > 0)
    cv::cornerSubPix(gray, v.corners, cv::Size(opt.refine_window, opt.refine_window), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, opt.refine_iterations,
                                      opt.refine_epsilon));
  return v;
}

View detectCornersAdaptive(const cv::Mat& image, const Board& board, const DetectOptions& opt,
                           const std::string& source) {
  DetectOptions raw = opt;
  raw.refine_window = 0;
  View v = detectCorners(image, board, raw, source);
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  if (!v.found) {
    std::vector<cv::Point2f> c;
    if (cv::findChessboardCornersSB(gray, board.inner, c, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE) &&
        int(c.size()) == board.inner.area()) {
      v.found = true;
      v.corners = c;
    } else {
      return v;
    }
  }
  if (opt.refine_window <= 0) return v;
  double spacing = 1e30;
  const int W = board.inner.width, H = board.inner.height;
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const cv::Point2f p = v.corners[size_t(r * W + c)];
      if (c + 1 < W) spacing = std::min(spacing, double(cv::norm(v.corners[size_t(r * W + c + 1)] - p)));
      if (r + 1 < H) spacing = std::min(spacing, double(cv::norm(v.corners[size_t((r + 1) * W + c)] - p)));
    }
  const int win = std::max(2, std::min(opt.refine_window, int(0.4 * spacing)));
  cv::cornerSubPix(gray, v.corners, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, opt.refine_iterations,
                                    opt.refine_epsilon));
  if (opt.corner_model) v.corners = refineChessboardCorners(image.channels() == 1 ? image : gray, v.corners, board.inner);
  return v;
}

std::vector<std::vector<cv::Point2f>> Detections::cornerSets() const {
  std::vector<std::vector<cv::Point2f>> out;
  for (const auto& v : views)
    if (v.found) out.push_back(v.corners);
  return out;
}

std::vector<std::string> Detections::usedSources() const {
  std::vector<std::string> out;
  for (const auto& v : views)
    if (v.found) out.push_back(v.source);
  return out;
}

Detections detectInFiles(const std::vector<std::string>& paths, const Board& board, const DetectOptions& opt,
                         const std::function<void(size_t, size_t, const View&)>& progress) {
  board.validate();
  if (paths.empty()) fail("no images given");
  Detections det;
  for (size_t i = 0; i < paths.size(); ++i) {
    const std::string& p = paths[i];
    cv::Mat img;
    try {
      img = cv::imread(p, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
      fail("cannot read image '" + p + "': " + e.msg);
    }
    if (img.empty()) fail("cannot read image '" + p + "' (missing or not an image)");
    if (det.image_size.empty())
      det.image_size = img.size();
    else if (img.size() != det.image_size)
      fail("image '" + p + "' is " + sizeText(img.size()) + ", the first image is " + sizeText(det.image_size));
    det.views.push_back(opt.adaptive ? detectCornersAdaptive(img, board, opt, p) : detectCorners(img, board, opt, p));
    if (!det.views.back().found) det.failed.push_back(p);
    if (progress) progress(i, paths.size(), det.views.back());
  }
  return det;
}

std::vector<std::string> expandPattern(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> out;
  if (rc == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  if (out.empty()) fail("no images match '" + pattern + "'");
  std::sort(out.begin(), out.end());
  return out;
}

Result calibrate(const std::vector<std::vector<cv::Point2f>>& corners, const Board& board, cv::Size image_size,
                 const CalibrateOptions& opt, const std::vector<std::string>& names) {
  board.validate();
  if (image_size.width < 1 || image_size.height < 1) fail("bad image size " + sizeText(image_size));
  const int need = std::max(opt.min_views, 1);
  if (int(corners.size()) < need)
    fail("too few boards: " + std::to_string(corners.size()) + " found, need at least " + std::to_string(need));
  if (!names.empty() && names.size() != corners.size()) fail("view names and corner sets differ in number");
  const auto obj = boardPoints(board);
  for (size_t i = 0; i < corners.size(); ++i)
    if (corners[i].size() != obj.size())
      fail("view " + (names.empty() ? std::to_string(i) : "'" + names[i] + "'") + " has " +
           std::to_string(corners[i].size()) + " corners, the board has " + std::to_string(obj.size()));
  std::vector<std::vector<cv::Point3f>> objs(corners.size(), obj);

  Result r;
  r.board = board;
  r.image_size = image_size;
  r.flags = opt.fix_aspect ? cv::CALIB_FIX_ASPECT_RATIO : 0;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);  // with FIX_ASPECT_RATIO, fx/fy is taken from here: 1
  cv::Mat D = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rv, tv;
  try {
    r.opencv_rms = cv::calibrateCamera(objs, corners, image_size, K, D, rv, tv, r.flags);
  } catch (const cv::Exception& e) {
    fail("cv::calibrateCamera failed: " + e.msg);
  }
  if (!cv::checkRange(K) || !cv::checkRange(D)) fail("calibration diverged (non-finite parameters)");
  r.K = cv::Matx33d(K.ptr<double>());
  for (int i = 0; i < 5; ++i) r.distortion[i] = D.at<double>(i);
  r.images = names;
  if (r.images.empty())
    for (size_t i = 0; i < corners.size(); ++i) r.images.push_back("view " + std::to_string(i));

  // Reprojection errors as OpenCV's calibration sample computes them.
  double total_sq = 0;
  size_t total_n = 0;
  for (size_t i = 0; i < corners.size(); ++i) {
    std::vector<cv::Point2f> proj;
    cv::projectPoints(obj, rv[i], tv[i], K, D, proj);
    const double e = cv::norm(corners[i], proj, cv::NORM_L2);
    total_sq += e * e;
    total_n += obj.size();
    r.per_view_error.push_back(std::sqrt(e * e / double(obj.size())));
    r.rvecs.emplace_back(rv[i].at<double>(0), rv[i].at<double>(1), rv[i].at<double>(2));
    r.tvecs.emplace_back(tv[i].at<double>(0), tv[i].at<double>(1), tv[i].at<double>(2));
  }
  r.mean_error = std::sqrt(total_sq / double(total_n));
  return r;
}

Result calibrate(const Detections& det, const Board& board, const CalibrateOptions& opt) {
  const auto sets = det.cornerSets();
  if (int(sets.size()) < std::max(opt.min_views, 1)) {
    std::string msg = "too few boards: found in " + std::to_string(sets.size()) + " of " +
                      std::to_string(det.views.size()) + " images, need at least " +
                      std::to_string(std::max(opt.min_views, 1));
    if (!det.failed.empty()) {
      msg += "; no " + sizeText(board.inner) + " board in:";
      for (const auto& f : det.failed) msg += " " + f;
    }
    fail(msg);
  }
  return calibrate(sets, board, det.image_size, opt, det.usedSources());
}

void writeYaml(const std::string& path, const Result& r) {
  const auto parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent))
    fail("cannot write '" + path + "': directory '" + parent.string() + "' does not exist");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML)) fail("cannot write '" + path + "'");
    fs << "nframes" << int(r.images.size());
    fs << "image_width" << r.image_size.width;
    fs << "image_height" << r.image_size.height;
    fs << "board_width" << r.board.inner.width;
    fs << "board_height" << r.board.inner.height;
    fs << "square_size" << r.board.square;
    if (r.flags & cv::CALIB_FIX_ASPECT_RATIO) fs << "aspectRatio" << r.fy() / r.fx();
    fs << "flags" << r.flags;
    fs << "camera_matrix" << cv::Mat(r.K);
    fs << "distortion_coefficients" << cv::Mat(r.distortion);
    fs << "avg_reprojection_error" << r.mean_error;
    if (!r.per_view_error.empty()) fs << "per_view_reprojection_errors" << cv::Mat(r.per_view_error);
    fs.release();
  } catch (const cv::Exception& e) {
    fail("cannot write '" + path + "': " + e.msg);
  }
}

Result readYaml(const std::string& path) {
  Result r;
  try {
    const auto m = readCameraYaml(path).model;
    r.K = cv::Matx33d(m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
    const double d[5] = {m.k1, m.k2, m.p1, m.p2, m.k3};
    for (int i = 0; i < 5; ++i) r.distortion[i] = d[i];
    r.image_size = {m.width, m.height};
  } catch (const CameraYamlError& e) {
    fail(e.what());
  }
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) fail("cannot read '" + path + "'");
    cv::Mat per;
    if (!fs["flags"].empty()) fs["flags"] >> r.flags;
    if (!fs["avg_reprojection_error"].empty()) fs["avg_reprojection_error"] >> r.mean_error;
    if (!fs["board_width"].empty()) fs["board_width"] >> r.board.inner.width;
    if (!fs["board_height"].empty()) fs["board_height"] >> r.board.inner.height;
    if (!fs["square_size"].empty()) fs["square_size"] >> r.board.square;
    fs["per_view_reprojection_errors"] >> per;
    if (!per.empty()) {
      per = per.reshape(1, 1);
      per.convertTo(per, CV_64F);
      r.per_view_error.assign(per.ptr<double>(), per.ptr<double>() + per.cols);
    }
  } catch (const cv::Exception& e) {
    fail("'" + path + "' is not OpenCV YAML/XML: " + e.msg);
  }
  return r;
}

}  // namespace rc::calibration
