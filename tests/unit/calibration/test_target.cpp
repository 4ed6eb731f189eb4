// Calibration targets as thermal cameras see them (target.hpp): known-answer tests on rendered
// boards with known corners (chessboard, coded, ChArUco; both polarities, low contrast, noise,
// partial and occluded views, 8- and 16-bit), outlier rejection, bad input, and the real thermal
// views of a coded board (../shared/data/thermal-board; skipped where absent) against issue 16's
// goals.
#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/intrinsics.hpp>
#include <rc/calibration/target.hpp>

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace {

namespace cal = rc::calibration;
namespace fs = std::filesystem;

// A pinhole view of the board plane: board coordinates in squares (corner (c, r) at (c, r)) to
// pixels, H = K [r1 r2 t] with the board `dist` squares away, turned by (ax, ay, az) rad.
cv::Matx33d viewHomography(double f, cv::Point2d pp, double ax, double ay, double az, cv::Point2d centre,
                           double dist, cv::Point2d shift_px = {0, 0}) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(ax, ay, az), R);
  const cv::Vec3d c(centre.x, centre.y, 0);
  const cv::Vec3d t = cv::Vec3d(0, 0, dist) - R * c;
  const cv::Matx33d K(f, 0, pp.x + shift_px.x, 0, f, pp.y + shift_px.y, 0, 0, 1);
  const cv::Matx33d M(R(0, 0), R(0, 1), t[0], R(1, 0), R(1, 1), t[1], R(2, 0), R(2, 1), t[2]);
  return K * M;
}

cv::Point2f apply(const cv::Matx33d& H, double x, double y) {
  const cv::Vec3d p = H * cv::Vec3d(x, y, 1);
  return {float(p[0] / p[2]), float(p[1] / p[2])};
}

// The printed pattern's colour at board point (x, y) in squares: 0 black, 1 white, -1 off the
// board (the outer squares reach one square beyond the outer corners).
int pattern(const cal::Target& t, double x, double y) {
  if (x < -1 || y < -1 || x > t.inner.width || y > t.inner.height) return -1;
  if (t.type == cal::TargetType::Coded) {
    const double cc = (t.inner.width - 1) / 2.0, rc = (t.inner.height - 1) / 2.0;
    const double h = t.hidden_squares / 2.0, side = t.marker_m / t.square_m;
    if (std::abs(x - cc) <= h && std::abs(y - rc) <= h) {
      if (std::abs(x - cc) > side / 2 || std::abs(y - rc) > side / 2) return 1;
      const int n = t.markerCells(), cells = n + 2;
      const int a = std::clamp(int((x - (cc - side / 2)) / (side / cells)), 0, cells - 1);
      const int b = std::clamp(int((y - (rc - side / 2)) / (side / cells)), 0, cells - 1);
      if (a == 0 || b == 0 || a == cells - 1 || b == cells - 1) return 0;
      return t.marker_bits[size_t((b - 1) * n + (a - 1))];
    }
  }
  const int sx = int(std::floor(x)), sy = int(std::floor(y));
  const bool even = ((sx + sy) % 2 + 2) % 2 == 0;
  return even == t.square00_black ? 0 : 1;
}

struct Look {
  double black = 90, white = 110, background = 125;  // grey levels (8-bit scale)
  double noise = 2.0;                                 // Gaussian, same scale
  double blur = 0.7;                                  // px, the optics
  bool inverted = false;
  bool sixteen_bit = false;
  std::vector<cv::RotatedRect> occluders;  // warm blobs (drawn at 2 x white)
  std::uint64_t seed = 1;
};

cv::Mat render(const cal::Target& t, const cv::Matx33d& H, cv::Size size, const Look& look) {
  const cv::Matx33d Hi = H.inv();
  cv::Mat f(size, CV_32F);
  constexpr int S = 4;  // supersampling per axis
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x) {
      double acc = 0;
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const cv::Vec3d b = Hi * cv::Vec3d(x - 0.5 + (sx + 0.5) / S, y - 0.5 + (sy + 0.5) / S, 1);
          const int v = pattern(t, b[0] / b[2], b[1] / b[2]);
          acc += v < 0 ? look.background : (v ? look.white : look.black);
        }
      f.at<float>(y, x) = float(acc / (S * S));
    }
  for (const auto& o : look.occluders) cv::ellipse(f, o, cv::Scalar(2 * look.white), -1);
  if (look.blur > 0) cv::GaussianBlur(f, f, cv::Size(), look.blur, look.blur);
  if (look.inverted) f = 255.0 - f;
  cv::Mat n(size, CV_32F);
  cv::RNG rng(look.seed);
  rng.fill(n, cv::RNG::NORMAL, 0, look.noise);
  f += n;
  cv::Mat out;
  if (look.sixteen_bit)
    f.convertTo(out, CV_16U, 100.0, 5000);  // as a radiometric camera's counts
  else
    f.convertTo(out, CV_8U);
  return out;
}

// Every detected corner against the truth: the projection of its object point (identified views)
// or of the nearest true corner (grid coordinates only). Returns the RMS; max in `worst`.
double cornerError(const cal::TargetView& v, const cal::Target& t, const cv::Matx33d& H, double& worst,
                   bool by_id) {
  double sq = 0;
  worst = 0;
  for (size_t i = 0; i < v.image_points.size(); ++i) {
    cv::Point2f truth;
    if (by_id) {
      const int id = v.ids[i];
      truth = apply(H, id % t.inner.width, id / t.inner.width);
    } else {
      double best = 1e9;
      for (int r = 0; r < t.inner.height; ++r)
        for (int c = 0; c < t.inner.width; ++c) {
          const cv::Point2f q = apply(H, c, r);
          const double d = cv::norm(q - v.image_points[i]);
          if (d < best) best = d, truth = q;
        }
    }
    const double e = cv::norm(truth - v.image_points[i]);
    sq += e * e;
    worst = std::max(worst, e);
  }
  return std::sqrt(sq / double(std::max<size_t>(v.image_points.size(), 1)));
}

const cv::Size kThermal(382, 288);

// --- chessboard --------------------------------------------------------------------------------

TEST(TargetChessboard, LowContrastNoisyBothPolarities8And16Bit) {
  cal::Target t;
  t.inner = {9, 7};
  t.square_m = 0.05;
  // Square side on the image ~ 22 px; a 20-level contrast with 2 levels of noise (SNR 10).
  const cv::Matx33d H = viewHomography(400, {191, 144}, 0.35, -0.25, 0.3, {4, 3}, 18);
  for (int variant = 0; variant < 4; ++variant) {
    Look look;
    look.inverted = variant & 1;
    look.sixteen_bit = variant & 2;
    look.seed = 10 + variant;
    const cv::Mat img = render(t, H, kThermal, look);
    const auto v = cal::detectTarget(img, t);
    ASSERT_TRUE(v.found) << "variant " << variant << ": " << v.reason;
    // Whole board: every corner, with board indices.
    EXPECT_EQ(int(v.image_points.size()), t.inner.area()) << "variant " << variant;
    EXPECT_TRUE(v.identified);
    double worst = 0;
    const double rms = cornerError(v, t, H, worst, false);
    // 2 levels of noise over a 20-level edge blurred at 0.7 px: ~0.1 px expected per corner.
    EXPECT_LT(rms, 0.15) << "variant " << variant;
    EXPECT_LT(worst, 0.45) << "variant " << variant;
    // Object points form the board's lattice (each detected corner's neighbour one square away).
    for (size_t i = 0; i < v.object_points.size(); ++i) {
      EXPECT_NEAR(std::fmod(v.object_points[i].x / t.square_m + 1e-4, 1.0), 0, 1e-3);
      EXPECT_NEAR(std::fmod(v.object_points[i].y / t.square_m + 1e-4, 1.0), 0, 1e-3);
    }
  }
}

TEST(TargetChessboard, PartialViewCutByTheBorderAndOccludedGetsGridCoordinates) {
  cal::Target t;
  t.inner = {11, 9};
  t.square_m = 0.05;
  // The board's left part leaves the image; a warm hand covers two corners.
  const cv::Matx33d H = viewHomography(420, {191, 144}, -0.2, 0.45, -0.2, {5, 4}, 17, {-120, 10});
  Look look;
  look.occluders.push_back(cv::RotatedRect(apply(H, 8, 2), cv::Size2f(16, 26), 20));
  const cv::Mat img = render(t, H, kThermal, look);
  const auto v = cal::detectTarget(img, t);
  ASSERT_TRUE(v.found) << v.reason;
  EXPECT_FALSE(v.identified);
  // The corners that are in view and not under the hand (and not at the border itself).
  int visible = 0;
  for (int r = 0; r < t.inner.height; ++r)
    for (int c = 0; c < t.inner.width; ++c) {
      const cv::Point2f p = apply(H, c, r);
      if (p.x > 6 && p.y > 6 && p.x < kThermal.width - 7 && p.y < kThermal.height - 7 &&
          cv::norm(p - apply(H, 8, 2)) > 16)
        ++visible;
    }
  EXPECT_GE(int(v.image_points.size()), visible * 8 / 10) << visible << " visible";
  EXPECT_LE(int(v.image_points.size()), t.inner.area());
  double worst = 0;
  EXPECT_LT(cornerError(v, t, H, worst, false), 0.15);
  EXPECT_LT(worst, 0.5);
  // Grid coordinates are consistent: the homography from object points to pixels fits them all.
  std::vector<cv::Point2f> obj;
  for (const auto& o : v.object_points) obj.emplace_back(o.x, o.y);
  const cv::Mat Hf = cv::findHomography(obj, v.image_points, 0);
  std::vector<cv::Point2f> proj;
  cv::perspectiveTransform(obj, proj, Hf);
  for (size_t i = 0; i < proj.size(); ++i) EXPECT_LT(cv::norm(proj[i] - v.image_points[i]), 0.6) << i;
}

TEST(TargetChessboard, NoBoardSaysWhy) {
  cal::Target t;
  Look look;
  cv::Mat img(kThermal, CV_8U, cv::Scalar(120));
  cv::RNG(3).fill(img, cv::RNG::NORMAL, 120, 4);
  const auto v = cal::detectTarget(img, t, {}, "noise");
  EXPECT_FALSE(v.found);
  EXPECT_FALSE(v.reason.empty());
  EXPECT_THROW(cal::detectTarget(cv::Mat(), t), cal::CalibrationError);
  cal::Target bad = t;
  bad.square_m = -1;
  EXPECT_THROW(cal::detectTarget(img, bad), cal::CalibrationError);
}

// --- coded board -------------------------------------------------------------------------------

struct CodedCase {
  const char* name;
  double ax, ay, az;
  cv::Point2d shift;
  bool inverted;
  int min_corners;
};

TEST(TargetCoded, EveryCornerGetsItsBoardIndexInTurnedPartialViewsOfEitherPolarity) {
  const cal::Target t = cal::mrtCodedTarget();
  const CodedCase cases[] = {
      {"upright", 0.2, -0.15, 0.05, {0, 0}, false, 70},
      {"upside down, inverted", -0.1, 0.3, M_PI + 0.1, {0, 0}, true, 70},
      {"quarter turn, steep", 0.6, 0.1, M_PI / 2 - 0.2, {0, 0}, false, 50},
      {"right half cut off, inverted", 0.1, 0.25, -0.3, {110, -10}, true, 30},
      {"top cut off", -0.25, 0.0, 0.4, {-20, -95}, false, 30},
  };
  int k = 0;
  for (const auto& c : cases) {
    const cv::Matx33d H = viewHomography(380, {191, 144}, c.ax, c.ay, c.az, {5, 4}, 20, c.shift);
    Look look;
    look.inverted = c.inverted;
    look.seed = 100 + k++;
    const cv::Mat img = render(t, H, kThermal, look);
    const auto v = cal::detectTarget(img, t);
    ASSERT_TRUE(v.found) << c.name << ": " << v.reason;
    ASSERT_TRUE(v.identified) << c.name << ": " << v.reason;
    EXPECT_GE(int(v.image_points.size()), c.min_corners) << c.name;
    EXPECT_EQ(v.inverted, c.inverted) << c.name;
    for (int id : v.ids) EXPECT_FALSE(t.hidden(id % t.inner.width, id / t.inner.width)) << c.name << " id " << id;
    double worst = 0;
    // By id: a wrong index would be a whole square (~19 px) off. SNR 10 (20 levels, 2 of noise):
    // 0.10-0.16 px measured.
    const double rms = cornerError(v, t, H, worst, true);
    EXPECT_LT(rms, 0.2) << c.name;
    EXPECT_LT(worst, 0.6) << c.name;
  }
}

// The sub-pixel step: the blurred X-corner model fit against the saddle point alone, on rendered
// coded boards (SNR 10) under perspective at two blurs, every corner against its true position.
TEST(TargetCoded, XCornerModelFitIsMoreAccurateThanTheSaddlePoint) {
  const cal::Target t = cal::mrtCodedTarget();
  cal::TargetDetectOptions saddle;
  saddle.corner_model = false;
  for (double blur : {0.7, 1.4}) {
    double sq[2] = {0, 0};
    size_t n[2] = {0, 0};
    for (int pose = 0; pose < 4; ++pose) {
      const cv::Matx33d H = viewHomography(374, {191, 144}, 0.5 * std::sin(pose * 1.7), 0.6 * std::cos(pose * 2.3),
                                           0.4 * pose, {5, 4}, 16 + 3 * pose, {pose * 10.0 - 15, pose * 5.0 - 8});
      Look look;
      look.blur = blur;
      look.inverted = pose & 1;
      look.seed = 200 + pose;
      const cv::Mat img = render(t, H, kThermal, look);
      for (int m = 0; m < 2; ++m) {
        const auto v = cal::detectTarget(img, t, m ? cal::TargetDetectOptions{} : saddle);
        ASSERT_TRUE(v.found && v.identified) << "blur " << blur << " pose " << pose << ": " << v.reason;
        for (size_t i = 0; i < v.image_points.size(); ++i) {
          const cv::Point2f tr = apply(H, v.ids[i] % t.inner.width, v.ids[i] / t.inner.width);
          sq[m] += cv::norm(tr - v.image_points[i]) * cv::norm(tr - v.image_points[i]), ++n[m];
        }
      }
    }
    const double rms_saddle = std::sqrt(sq[0] / double(n[0])), rms_model = std::sqrt(sq[1] / double(n[1]));
    std::printf("blur %.1f px: corner RMS saddle %.3f px, X-corner model %.3f px (%zu, %zu corners)\n", blur,
                rms_saddle, rms_model, n[0], n[1]);
    // Measured: blur 0.7 0.147 -> 0.103 px, blur 1.4 0.263 -> 0.210 px (a stronger blur leaves
    // less edge inside the window). Tolerances: the measured ratio and RMS with some room.
    EXPECT_LT(rms_model, (blur < 1 ? 0.8 : 0.88) * rms_saddle) << "blur " << blur;
    EXPECT_LT(rms_model, blur < 1 ? 0.12 : 0.24) << "blur " << blur;
    EXPECT_GE(n[1], n[0]) << "blur " << blur;
  }
}

// refineChessboardCorners (detectCornersAdaptive's corner_model): the X-corner model after
// cornerSubPix, on the paper's 5 x 7 board rendered as the thermal camera sees it in the pan
// calibration (320 x 240, 8-bit, low contrast, noise, blur, perspective, 9-16 px squares), every
// corner against its true position (the nearest: the detector's order may be turned 180 deg).
TEST(TargetChessboard, CornerModelAfterCornerSubPixOnFullBoards) {
  cal::Target t;
  t.inner = {5, 7};
  const cal::Board board{t.inner, 0.05};
  const cv::Size size(320, 240);
  double sq[2] = {0, 0};
  size_t n[2] = {0, 0};
  int found = 0;
  for (int pose = 0; pose < 8; ++pose) {
    const cv::Matx33d H = viewHomography(343, {160, 120}, 0.35 * std::sin(pose * 1.7), 0.4 * std::cos(pose * 2.3),
                                         0.2 * pose, {2, 3}, 22 + 2 * pose, {pose * 6.0 - 20, pose * 3.0 - 10});
    Look look;
    // As the calibration in the loop's frames after normaliseTo8Bit: the board's two levels
    // 80 DN apart, the background beyond them, noise 2 DN.
    look.black = 70, look.white = 150, look.background = 110;
    look.blur = 0.6 + 0.1 * pose;
    look.noise = 2.0;
    look.inverted = pose & 1;
    look.seed = 300 + pose;
    const cv::Mat img = render(t, H, size, look);
    cal::DetectOptions plain;  // the pan views' options (cornerSubPix, epsilon 0.1 px)
    cal::DetectOptions model = plain;
    model.corner_model = true;
    const auto a = cal::detectCornersAdaptive(img, board, plain), b = cal::detectCornersAdaptive(img, board, model);
    ASSERT_EQ(a.found, b.found) << "pose " << pose;
    if (!a.found) continue;
    ++found;
    for (int m = 0; m < 2; ++m)
      for (const auto& p : (m ? b : a).corners) {
        double best = 1e9;
        for (int r = 0; r < t.inner.height; ++r)
          for (int c = 0; c < t.inner.width; ++c) best = std::min(best, double(cv::norm(apply(H, c, r) - p)));
        sq[m] += best * best, ++n[m];
      }
  }
  ASSERT_GE(found, 6);
  const double rms_subpix = std::sqrt(sq[0] / double(n[0])), rms_model = std::sqrt(sq[1] / double(n[1]));
  std::printf("%d boards: corner RMS cornerSubPix %.3f px, + X-corner model %.3f px\n", found, rms_subpix, rms_model);
  // Measured: see the printout (docs/calibration.md). The model must beat cornerSubPix clearly.
  EXPECT_LT(rms_model, 0.75 * rms_subpix);
  EXPECT_LT(rms_model, 0.12);

  // A start 0.6 px off each corner converges to the same corners; bad input is refused.
  {
    const cv::Matx33d H = viewHomography(343, {160, 120}, 0.3, -0.4, 0.2, {2, 3}, 24);
    Look look;
    look.black = 70, look.white = 150, look.background = 200;
    const cv::Mat img = render(t, H, size, look);
    std::vector<cv::Point2f> truth, start;
    for (int r = 0; r < t.inner.height; ++r)
      for (int c = 0; c < t.inner.width; ++c) {
        truth.push_back(apply(H, c, r));
        start.push_back(truth.back() + cv::Point2f(0.6f * ((c + r) % 2 ? 1.f : -1.f), 0.4f));
      }
    std::vector<char> ok;
    const auto refined = cal::refineChessboardCorners(img, start, t.inner, {}, &ok);
    double worst = 0;
    int fitted = 0;
    for (size_t i = 0; i < refined.size(); ++i) worst = std::max(worst, double(cv::norm(refined[i] - truth[i]))), fitted += ok[i];
    EXPECT_LT(worst, 0.25);
    EXPECT_GE(fitted, int(refined.size()) - 2);
    EXPECT_THROW(cal::refineChessboardCorners(img, std::vector<cv::Point2f>(start.begin(), start.end() - 1), t.inner),
                 cal::CalibrationError);
    EXPECT_THROW(cal::refineChessboardCorners(cv::Mat(), start, t.inner), cal::CalibrationError);
    start[3].x = NAN;
    EXPECT_THROW(cal::refineChessboardCorners(img, start, t.inner), cal::CalibrationError);
  }
}

TEST(TargetCoded, HiddenCornersAndValidation) {
  const cal::Target t = cal::mrtCodedTarget();
  EXPECT_NO_THROW(t.validate());
  // The 4 x 4 field around the marker: 25 corners on or inside it, minus its 4 corners.
  int hidden = 0;
  for (int r = 0; r < t.inner.height; ++r)
    for (int c = 0; c < t.inner.width; ++c) hidden += t.hidden(c, r);
  EXPECT_EQ(hidden, 21);
  EXPECT_FALSE(t.hidden(3, 2));
  EXPECT_TRUE(t.hidden(4, 2));
  cal::Target bad = t;
  bad.marker_bits.pop_back();
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad = t;
  bad.hidden_squares = 3;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(TargetCoded, BoardFileRoundTrip) {
  const fs::path p = fs::temp_directory_path() / ("rc_target_" + std::to_string(::getpid()) + ".yml");
  {
    cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
    fs << "type" << "coded" << "cols" << 11 << "rows" << 9 << "square_m" << 0.0505 << "marker_m" << 0.1615
       << "hidden_squares" << 4 << "marker_bits" << "011/110/010" << "square00_black" << 1;
  }
  const cal::Target t = cal::readTarget(p.string());
  const cal::Target mrt = cal::mrtCodedTarget();
  EXPECT_EQ(t.type, cal::TargetType::Coded);
  EXPECT_EQ(t.inner, mrt.inner);
  EXPECT_EQ(t.marker_bits, mrt.marker_bits);
  EXPECT_DOUBLE_EQ(t.marker_m, mrt.marker_m);
  {
    cv::FileStorage fs(p.string(), cv::FileStorage::WRITE);
    fs << "type" << "coded" << "cols" << 11 << "rows" << 9 << "square_m" << 0.0505 << "marker_bits" << "01x";
  }
  EXPECT_THROW(cal::readTarget(p.string()), std::runtime_error);
  fs::remove(p);
  EXPECT_THROW(cal::readTarget("/nonexistent/board.yml"), std::runtime_error);
}

// --- ChArUco -----------------------------------------------------------------------------------

TEST(TargetCharuco, PartialInvertedNoisyView) {
  cal::Target t;
  t.type = cal::TargetType::Charuco;
  t.inner = {7, 5};  // 8 x 6 squares
  t.square_m = 0.04;
  t.charuco_marker_m = 0.03;
  t.dictionary = cal::parseDictionary("DICT_4X4_50");
  auto board = cv::aruco::CharucoBoard::create(8, 6, 0.04f, 0.03f, cv::aruco::getPredefinedDictionary(t.dictionary));
  constexpr int px_per_square = 60;
  cv::Mat flat;
  board->draw(cv::Size(8 * px_per_square, 6 * px_per_square), flat, 0, 1);
  // Board pixel (u, v) -> board squares with corner (0, 0) at the first inner corner.
  const cv::Matx33d B(1.0 / px_per_square, 0, -1, 0, 1.0 / px_per_square, -1, 0, 0, 1);
  const cv::Matx33d Hb = viewHomography(420, {191, 144}, 0.3, 0.3, 0.2, {3, 2}, 11, {60, 0});  // squares -> px
  const cv::Matx33d H = Hb * B;
  cv::Mat img, f;
  cv::warpPerspective(flat, img, cv::Mat(H), kThermal, cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(180));
  img.convertTo(f, CV_32F, 30.0 / 255, 100);  // 100..130: low contrast
  cv::GaussianBlur(f, f, cv::Size(), 0.7, 0.7);
  f = 255.0 - f;  // cold-on-warm
  cv::Mat n(kThermal, CV_32F);
  cv::RNG(7).fill(n, cv::RNG::NORMAL, 0, 1.5);
  f += n;
  f.convertTo(img, CV_8U);
  const auto v = cal::detectTarget(img, t);
  ASSERT_TRUE(v.found) << v.reason;
  EXPECT_TRUE(v.identified);
  EXPECT_GE(v.image_points.size(), 12u);
  EXPECT_LT(v.image_points.size(), size_t(t.inner.area()));  // a part is outside the image
  double worst = 0;
  // OpenCV's own refinement at 30 levels of contrast, 1.5 of noise: 0.34 px measured.
  const double rms = cornerError(v, t, Hb, worst, true);
  EXPECT_LT(rms, 0.45);
  EXPECT_LT(worst, 1.2);
}

// --- calibration with partial views and outliers ------------------------------------------------

// 16 synthetic views of the board through the lens K, D (the corners inside the image), 0.1 px of
// corner noise.
std::vector<cal::TargetView> syntheticViews(const cal::Target& t, const cv::Matx33d& K, const cv::Vec<double, 5>& D,
                                            std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<cal::TargetView> views;
  for (int k = 0; k < 16; ++k) {
    cal::TargetView v;
    v.source = "view " + std::to_string(k);
    v.image_size = kThermal;
    v.found = true;
    const cv::Vec3d rvec(0.5 * u(rng), 0.5 * u(rng), 0.4 * u(rng));
    const cv::Vec3d tvec(-0.2 + 0.1 * u(rng), -0.15 + 0.08 * u(rng), 0.7 + 0.2 * u(rng));
    std::vector<cv::Point3f> obj;
    for (int r = 0; r < t.inner.height; ++r)
      for (int c = 0; c < t.inner.width; ++c) obj.push_back(t.point(c, r));
    std::vector<cv::Point2f> px;
    cv::projectPoints(obj, rvec, tvec, K, D, px);
    for (size_t i = 0; i < px.size(); ++i) {
      if (px[i].x < 0 || px[i].y < 0 || px[i].x >= kThermal.width || px[i].y >= kThermal.height) continue;
      v.object_points.push_back(obj[i]);
      v.image_points.emplace_back(float(px[i].x + noise(rng)), float(px[i].y + noise(rng)));
    }
    views.push_back(v);
  }
  return views;
}

TEST(TargetCalibrate, PartialViewsAndARejectedOutlierView) {
  cal::Target t;
  t.inner = {9, 7};
  t.square_m = 0.05;
  const cv::Matx33d K(380, 0, 193.5, 0, 380, 142.0, 0, 0, 1);
  const cv::Vec<double, 5> D(-0.3, 0.12, 0, 0, 0);
  std::vector<cal::TargetView> views = syntheticViews(t, K, D, 5);
  for (auto& p : views[3].object_points)  // a mislabelled view: one row shifted by one square
    if (std::abs(p.y - 0.1f) < 1e-4f) p.x += float(t.square_m);
  views[7].image_points[5].x += 4;  // a view with one gross corner
  cal::TargetView none;
  none.source = "empty";
  none.reason = "nothing";
  views.push_back(none);
  const auto r = cal::calibrateTargets(views, t, kThermal);
  EXPECT_EQ(r.found, 16);
  EXPECT_FALSE(r.views[3].used) << r.views[3].reason;
  EXPECT_TRUE(r.views[7].used);
  // The gross corner goes; the 3.4 sigma rule also drops 0.3 % of good corners (a Rayleigh
  // tail), so at most one more of its ~56, and at most 1 % over every used view.
  EXPECT_LE(r.views[7].corners_used, r.views[7].corners - 1);
  EXPECT_GE(r.views[7].corners_used, r.views[7].corners - 2);
  int corners = 0, kept = 0;
  for (const auto& v : r.views)
    if (v.used) corners += v.corners, kept += v.corners_used;
  EXPECT_GE(kept, 0.99 * corners - 1) << kept << " of " << corners;
  EXPECT_FALSE(r.views[16].used);
  EXPECT_EQ(r.used, 15);
  EXPECT_LT(r.result.mean_error, 0.15);  // 0.1 px noise
  EXPECT_NEAR(r.result.fx(), 380, 380 * 0.005);
  EXPECT_NEAR(r.result.cx(), 193.5, 1.5);
  EXPECT_NEAR(r.result.cy(), 142.0, 1.5);
  // Without rejection the mislabelled view stays and pulls the result.
  cal::TargetCalibrateOptions keep;
  keep.reject_outliers = false;
  const auto all = cal::calibrateTargets(views, t, kThermal, keep);
  EXPECT_EQ(all.used, 16);
  EXPECT_GT(all.result.mean_error, 3 * r.result.mean_error);
  // Too few views: a typed error that names the reasons.
  std::vector<cal::TargetView> two(views.begin(), views.begin() + 2);
  EXPECT_THROW(cal::calibrateTargets(two, t, kThermal), cal::CalibrationError);
}

// p1, p2 decided from the data (auto_tangent): kept where the lens has them, fixed at 0 where it
// has none.
TEST(TargetCalibrate, TangentialTermsFromTheData) {
  cal::Target t;
  t.inner = {9, 7};
  t.square_m = 0.05;
  const cv::Matx33d K(380, 0, 193.5, 0, 380, 142.0, 0, 0, 1);
  // A decentred lens: p1, p2 of 0.002 move corners by up to ~0.5 px here, far above the noise.
  const auto with = cal::calibrateTargets(syntheticViews(t, K, {-0.3, 0.12, 0.002, -0.0015, 0}, 8), t, kThermal);
  std::printf("decentred lens: %s\n", with.tangential.c_str());
  EXPECT_FALSE(with.tangent_zeroed) << with.tangential;
  EXPECT_NEAR(with.result.distortion[2], 0.002, 0.0005);
  EXPECT_NEAR(with.result.distortion[3], -0.0015, 0.0005);
  // A centred lens: the held-out error does not improve with them, so they are fixed at 0.
  const auto without = cal::calibrateTargets(syntheticViews(t, K, {-0.3, 0.12, 0, 0, 0}, 9), t, kThermal);
  std::printf("centred lens: %s\n", without.tangential.c_str());
  EXPECT_TRUE(without.tangent_zeroed) << without.tangential;
  EXPECT_EQ(without.result.distortion[2], 0);
  EXPECT_EQ(without.result.distortion[3], 0);
  EXPECT_NEAR(without.result.cx(), 193.5, 1.0);
  EXPECT_NEAR(without.result.cy(), 142.0, 1.0);
  // Asked for: no decision.
  cal::TargetCalibrateOptions zero;
  zero.zero_tangent = true;
  EXPECT_TRUE(cal::calibrateTargets(syntheticViews(t, K, {-0.3, 0.12, 0.002, -0.0015, 0}, 8), t, kThermal, zero)
                  .tangent_zeroed);
  cal::TargetCalibrateOptions bad;
  bad.tangent_folds = 1;
  EXPECT_THROW(cal::calibrateTargets(syntheticViews(t, K, {-0.3, 0.12, 0, 0, 0}, 9), t, kThermal, bad),
               cal::CalibrationError);
}

// --- the real thermal views ---------------------------------------------------------------------

fs::path realData() {
  if (const char* e = std::getenv("RC_SHARED_DATA")) return fs::path(e) / "thermal-board";
  return fs::path(RC_SHARED_DATA_DIR) / "thermal-board";
}

TEST(TargetReal, ThermalCodedBoardMeetsTheIssueGoals) {
  const fs::path dir = realData();
  if (!fs::is_directory(dir / "images")) GTEST_SKIP() << "real data not found at " << dir << " (set RC_SHARED_DATA or lay ../shared/data): real thermal views not tested";
  // The marker's bits and the first square's colour as the printed pattern has them.
  const cv::Mat target = cv::imread((dir / "target.png").string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(target.empty());
  const cal::Target t = cal::mrtCodedTarget();
  {
    // target.png: 100 px squares, corner (0, 0) at (100, 50); the marker's 5 x 5 cells of 64 px.
    const double s = target.cols / 12.0, cell = t.marker_m / t.square_m * s / 5;
    const double x0 = 100 + 5 * s - 2.5 * cell, y0 = 50 + 4 * s - 2.5 * cell;
    for (int b = 1; b <= 3; ++b)
      for (int a = 1; a <= 3; ++a)
        EXPECT_EQ(target.at<uchar>(int(y0 + (b + 0.5) * cell), int(x0 + (a + 0.5) * cell)) > 128,
                  t.marker_bits[size_t((b - 1) * 3 + (a - 1))] == 1)
            << "cell " << a << "," << b;
    EXPECT_LT(target.at<uchar>(100, 150), 128);  // square (0, 0) black
  }
  const auto paths = cal::expandPattern((dir / "images" / "*.png").string());
  std::vector<cal::TargetView> views;
  int found = 0, identified = 0;
  for (const auto& p : paths) {
    views.push_back(cal::detectTarget(cv::imread(p, cv::IMREAD_UNCHANGED), t, {}, p));
    found += views.back().found;
    identified += views.back().identified;
  }
  const cv::Size size = views.front().image_size;
  std::printf("real thermal: %d of %zu found, %d identified\n", found, paths.size(), identified);
  // Goal: a board in >= 90 % of the images (measured: all 30, 29-30 with the marker read).
  EXPECT_GE(found, int(std::ceil(0.9 * double(paths.size()))));
  EXPECT_GE(identified, int(std::ceil(0.8 * double(paths.size()))));
  cal::TargetCalibrateOptions o;
  o.zero_tangent = true;  // as the experiment (docs/calibration.md: the decision from the data flips between halves)
  const auto r = cal::calibrateTargets(views, t, size, o);
  std::printf("real thermal: %d views used, %.4f px, fx %.2f fy %.2f cx %.2f cy %.2f\n", r.used, r.result.mean_error,
              r.result.fx(), r.result.fy(), r.result.cx(), r.result.cy());
  // Goal: RMS <= 0.5 px (measured 0.119 px; 0.182 px with the saddle-point corners alone).
  EXPECT_LE(r.result.mean_error, 0.5);
  EXPECT_GE(r.used, int(0.8 * double(paths.size())));
  // Stability: calibrations on random halves (10 seeded splits). The goal is 1 % between the two
  // halves' fx, fy, cx, cy, every split held to it. With the X-corner model fit the median split
  // measures 0.59 % and the worst 0.75 %; the saddle point alone gave 0.79 % and 1.24 % (the
  // principal point: 15 views fixed it to about +-0.9 px, cv::calibrateCamera's own standard
  // deviation), so this fails if the corner refinement falls back to it.
  std::mt19937_64 rng(16);
  std::vector<double> spread;
  for (int split = 0; split < 10; ++split) {
    std::vector<cal::TargetView> v = views;
    std::shuffle(v.begin(), v.end(), rng);
    const std::vector<cal::TargetView> a(v.begin(), v.begin() + long(v.size() / 2)), b(v.begin() + long(v.size() / 2), v.end());
    const auto ra = cal::calibrateTargets(a, t, size, o).result, rb = cal::calibrateTargets(b, t, size, o).result;
    const double pa[4] = {ra.fx(), ra.fy(), ra.cx(), ra.cy()}, pb[4] = {rb.fx(), rb.fy(), rb.cx(), rb.cy()};
    double worst = 0;
    for (int k = 0; k < 4; ++k) worst = std::max(worst, 200 * std::abs(pa[k] - pb[k]) / (pa[k] + pb[k]));
    spread.push_back(worst);
  }
  std::sort(spread.begin(), spread.end());
  std::printf("real thermal: half-split spread median %.2f %%, worst %.2f %%\n", 0.5 * (spread[4] + spread[5]),
              spread.back());
  EXPECT_LE(0.5 * (spread[4] + spread[5]), 0.75);
  EXPECT_LE(spread.back(), 1.0);
}

}  // namespace
