#include <rc/calibration/extrinsics.hpp>
#include <rc/calibration/target.hpp>

#include "saddle_grid.hpp"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace rc::calibration {

using K = CalibrationError::Kind;
namespace d = detail;

const char* targetTypeName(TargetType t) {
  switch (t) {
    case TargetType::Chessboard: return "chessboard";
    case TargetType::Coded: return "coded";
    case TargetType::Charuco: return "charuco";
  }
  return "?";
}

TargetType parseTargetType(const std::string& s) {
  if (s == "chessboard") return TargetType::Chessboard;
  if (s == "coded") return TargetType::Coded;
  if (s == "charuco") return TargetType::Charuco;
  throw std::invalid_argument("board type '" + s + "': expected chessboard, coded or charuco");
}

int Target::markerCells() const { return int(std::lround(std::sqrt(double(marker_bits.size())))); }

void Target::validate() const {
  auto bad = [](const std::string& m) { throw std::invalid_argument("target: " + m); };
  if (inner.width < 2 || inner.height < 2) bad("inner: need at least 2 x 2 inner corners");
  if (!(std::isfinite(square_m) && square_m > 0)) bad("square_m must be > 0");
  if (type == TargetType::Coded) {
    const int n = markerCells();
    if (n < 2 || n * n != int(marker_bits.size())) bad("marker_bits: need n x n cells (n >= 2)");
    for (int b : marker_bits)
      if (b != 0 && b != 1) bad("marker_bits: cells are 0 (black) or 1 (white)");
    if (!(marker_m > 0)) bad("marker_m must be > 0");
    if (hidden_squares < 0) bad("hidden_squares must be >= 0");
    if (marker_m > std::max(hidden_squares, 1) * square_m + 1e-9)
      bad("marker_m is larger than the hidden_squares field around it");
    if (hidden_squares % 2 != (inner.width - 1) % 2 || hidden_squares % 2 != (inner.height - 1) % 2)
      bad("hidden_squares: the marker's field must be centred on corners (parity of cols-1, rows-1)");
    if (hidden_squares + 2 > std::min(inner.width, inner.height)) bad("hidden_squares: the field covers the board");
  }
  if (type == TargetType::Charuco) {
    if (!(charuco_marker_m > 0 && charuco_marker_m < square_m)) bad("charuco_marker_m must be in (0, square_m)");
    if (dictionary < 0 || dictionary > cv::aruco::DICT_ARUCO_ORIGINAL + 4) bad("dictionary: unknown");
  }
}

bool Target::hidden(int c, int r) const {
  if (type != TargetType::Coded || hidden_squares <= 0) return false;
  const int cc = (inner.width - 1) / 2, rc = (inner.height - 1) / 2, h = hidden_squares / 2;
  const int dc = std::abs(c - cc), dr = std::abs(r - rc);
  return dc <= h && dr <= h && !(dc == h && dr == h);
}

void TargetDetectOptions::validate() const {
  if (min_corners < 4) throw std::invalid_argument("detect: min_corners must be >= 4");
  if (!(min_spacing_px >= 2 && max_spacing_px > min_spacing_px))
    throw std::invalid_argument("detect: need 2 <= min_spacing_px < max_spacing_px");
  if (!(refine_sigma_frac >= 0 && refine_sigma_frac < 0.5)) throw std::invalid_argument("detect: refine_sigma_frac in [0, 0.5)");
  if (!(corner_radius_frac > 0 && corner_radius_frac <= 1)) throw std::invalid_argument("detect: corner_radius_frac in (0, 1]");
}

void TargetCalibrateOptions::validate() const {
  if (min_views < 1) throw std::invalid_argument("calibrate: min_views must be >= 1");
  if (!(corner_outlier_px > 0)) throw std::invalid_argument("calibrate: corner_outlier_px must be > 0");
  if (!(corner_outlier_sigmas > 1)) throw std::invalid_argument("calibrate: corner_outlier_sigmas must be > 1");
  if (tangent_folds < 2) throw std::invalid_argument("calibrate: tangent_folds must be >= 2");
  if (!(view_outlier_px > 0 && view_outlier_factor > 1)) throw std::invalid_argument("calibrate: view_outlier_*");
  if (min_corners < 4) throw std::invalid_argument("calibrate: min_corners must be >= 4");
  if (max_rounds < 1) throw std::invalid_argument("calibrate: max_rounds must be >= 1");
}

int parseDictionary(const std::string& s) {
  static const std::map<std::string, int> names = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},       {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
      {"DICT_4X4_250", cv::aruco::DICT_4X4_250},     {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000},
      {"DICT_5X5_50", cv::aruco::DICT_5X5_50},       {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_5X5_250", cv::aruco::DICT_5X5_250},     {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000},
      {"DICT_6X6_50", cv::aruco::DICT_6X6_50},       {"DICT_6X6_100", cv::aruco::DICT_6X6_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},     {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000},
      {"DICT_7X7_50", cv::aruco::DICT_7X7_50},       {"DICT_7X7_100", cv::aruco::DICT_7X7_100},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},     {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};
  auto it = names.find(s);
  if (it == names.end()) throw std::invalid_argument("dictionary '" + s + "' is not one of OpenCV's");
  return it->second;
}

Target readTarget(const std::string& path) {
  cv::FileStorage fs;
  Target t;
  auto fail = [&](const std::string& m) { throw std::runtime_error("board file '" + path + "': " + m); };
  try {
    if (!fs.open(path, cv::FileStorage::READ)) fail("cannot read it");
    auto str = [&](const char* k) {
      std::string v;
      if (!fs[k].empty()) fs[k] >> v;
      return v;
    };
    auto num = [&](const char* k, double def) {
      if (fs[k].empty()) return def;
      double v = 0;
      fs[k] >> v;
      return v;
    };
    const std::string type = str("type");
    if (type.empty()) fail("needs 'type' (chessboard, coded or charuco)");
    try {
      t.type = parseTargetType(type);
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
    if (fs["cols"].empty() || fs["rows"].empty() || fs["square_m"].empty()) fail("needs cols, rows and square_m");
    t.inner = {int(num("cols", 0)), int(num("rows", 0))};
    t.square_m = num("square_m", 0);
    if (!fs["square00_black"].empty()) t.square00_black = int(num("square00_black", 1)) != 0;
    t.marker_m = num("marker_m", 0);
    t.hidden_squares = int(num("hidden_squares", 0));
    for (char c : str("marker_bits")) {
      if (c == '0' || c == '1') t.marker_bits.push_back(c - '0');
      else if (c != ' ' && c != '/') fail("marker_bits: only 0, 1 (and spaces or / between rows)");
    }
    const std::string dict = str("dictionary");
    try {
      if (!dict.empty()) t.dictionary = parseDictionary(dict);
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
    t.charuco_marker_m = num("charuco_marker_m", 0);
  } catch (const cv::Exception& e) {
    fail(std::string("not OpenCV YAML/JSON: ") + e.msg);
  }
  try {
    t.validate();
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  return t;
}

Target mrtCodedTarget() {
  Target t;
  t.type = TargetType::Coded;
  t.inner = {11, 9};
  t.square_m = 0.0505;
  t.square00_black = true;
  t.marker_m = 0.1615;
  t.hidden_squares = 4;
  t.marker_bits = {0, 1, 1, 1, 1, 0, 0, 1, 0};  // target.png: 011 / 110 / 010 (white = 1)
  return t;
}

namespace {

using Key = std::pair<int, int>;

// A turn or reflection of the grid onto the board: board = M * local + t.
struct D4 {
  int a, b, c, d;  // M = [a b; c d]
};
constexpr std::array<D4, 8> kD4 = {{{1, 0, 0, 1},
                                    {0, -1, 1, 0},
                                    {-1, 0, 0, -1},
                                    {0, 1, -1, 0},
                                    {-1, 0, 0, 1},
                                    {1, 0, 0, -1},
                                    {0, 1, 1, 0},
                                    {0, -1, -1, 0}}};

struct Placement {
  D4 m{1, 0, 0, 1};
  int tc = 0, tr = 0;
  int matches = 0, mismatches = 0, known = 0;
  bool inverted = false;
  int score() const { return matches - 2 * mismatches; }
};

Key toBoard(const Placement& p, Key l) {
  return {p.m.a * l.first + p.m.b * l.second + p.tc, p.m.c * l.first + p.m.d * l.second + p.tr};
}

bool squareBlack(const Target& t, int c, int r) {
  const bool even = ((c + r) % 2 + 2) % 2 == 0;
  return even == t.square00_black;
}

// Reads the marker for every placement of the grid that keeps its corners on the board; returns
// the best, with its runner-up's score in `second`.
bool identifyCoded(const d::Grid& g, const cv::Mat& light, const Target& t, Placement& best, int& second) {
  std::vector<cv::Point2d> gl, px;
  int imin = INT32_MAX, imax = INT32_MIN, jmin = INT32_MAX, jmax = INT32_MIN;
  for (const auto& [k, p] : g.corners) {
    gl.emplace_back(k.first, k.second), px.emplace_back(p);
    imin = std::min(imin, k.first), imax = std::max(imax, k.first);
    jmin = std::min(jmin, k.second), jmax = std::max(jmax, k.second);
  }
  const cv::Matx33d H = d::fitGridMap(gl, px);  // local grid -> px
  if (H(2, 2) == 0) return false;
  const int n = t.markerCells(), cells = n + 2;
  const double side = t.marker_m / t.square_m;  // in squares
  const double cc = (t.inner.width - 1) / 2.0, rc = (t.inner.height - 1) / 2.0;
  const double cell = side / cells;
  best = Placement{};
  best.matches = -1000;
  second = -1000;
  bool any = false;
  for (const D4& m : kD4) {
    // Board extents of the grid under M: t must keep them inside [0, cols) x [0, rows).
    int bc0 = INT32_MAX, bc1 = INT32_MIN, br0 = INT32_MAX, br1 = INT32_MIN;
    for (int j : {jmin, jmax})
      for (int i : {imin, imax}) {
        const int c = m.a * i + m.b * j, r = m.c * i + m.d * j;
        bc0 = std::min(bc0, c), bc1 = std::max(bc1, c), br0 = std::min(br0, r), br1 = std::max(br1, r);
      }
    for (int tr = -br0; tr + br1 < t.inner.height; ++tr)
      for (int tc = -bc0; tc + bc1 < t.inner.width; ++tc) {
        Placement p;
        p.m = m, p.tc = tc, p.tr = tr;
        int on_hidden = 0;
        for (const auto& [k, q] : g.corners) {
          const Key b = toBoard(p, k);
          if (t.hidden(b.first, b.second)) ++on_hidden;
        }
        if (on_hidden > 2) continue;
        // Board coordinates -> px, from the corners around the marker when there are enough of
        // them (a homography over the whole board is off by the lens distortion).
        cv::Matx33d Hb;
        {
          std::vector<cv::Point2d> bl, bp;
          for (const auto& [k, q] : g.corners) {
            const Key b = toBoard(p, k);
            if (std::abs(b.first - cc) <= 3.5 && std::abs(b.second - rc) <= 3.5)
              bl.emplace_back(b.first, b.second), bp.emplace_back(q);
          }
          Hb = bl.size() >= 8 ? d::fitGridMap(bl, bp) : cv::Matx33d::zeros();
        }
        auto boardToPx = [&](double bc, double br) {
          if (Hb(2, 2) != 0) return d::applyMap(Hb, {bc, br});
          const double x = bc - tc, y = br - tr;  // local = M^T (b - t)
          return d::applyMap(H, {m.a * x + m.c * y, m.b * x + m.d * y});
        };
        // The polarity from the squares next to the detected corners.
        double sum[2] = {0, 0};
        int cnt[2] = {0, 0};
        for (const auto& [k, q] : g.corners) {
          const Key b = toBoard(p, k);
          for (int dr = -1; dr <= 0; ++dr)
            for (int dc = -1; dc <= 0; ++dc) {
              const int sc = b.first + dc, sr = b.second + dr;
              const cv::Point2d c = boardToPx(sc + 0.5, sr + 0.5);
              const float v = d::sample(light, float(c.x), float(c.y));
              if (!std::isfinite(v)) continue;
              const int black = squareBlack(t, sc, sr) ? 1 : 0;
              sum[black] += v, ++cnt[black];
            }
        }
        if (!cnt[0] || !cnt[1]) continue;
        const double white_v = sum[0] / cnt[0], black_v = sum[1] / cnt[1];
        p.inverted = black_v > white_v;
        // The marker's cells, read at their inner half (3 x 3 samples); split into black and
        // white at the largest gap between the two classes (Otsu on the cells themselves: a lone
        // white cell is blurred darker than a white square).
        std::vector<double> val(size_t(cells * cells), std::nan(""));
        for (int b = 0; b < cells; ++b)
          for (int a = 0; a < cells; ++a) {
            double acc = 0;
            int ns = 0;
            for (int sy = -1; sy <= 1; ++sy)
              for (int sx = -1; sx <= 1; ++sx) {
                const double bc = cc - side / 2 + (a + 0.5 + 0.25 * sx) * cell;
                const double br = rc - side / 2 + (b + 0.5 + 0.25 * sy) * cell;
                const cv::Point2d c = boardToPx(bc, br);
                const float v = d::sample(light, float(c.x), float(c.y));
                if (std::isfinite(v)) acc += v, ++ns;
              }
            if (ns == 9) val[size_t(b * cells + a)] = acc / ns;
          }
        double mid = 0.5 * (white_v + black_v);
        {
          std::vector<double> sv;
          for (double x : val)
            if (std::isfinite(x)) sv.push_back(x);
          std::sort(sv.begin(), sv.end());
          double best_between = -1;
          for (size_t cut = 1; cut < sv.size(); ++cut) {
            double m0 = 0, m1 = 0;
            for (size_t q = 0; q < cut; ++q) m0 += sv[q];
            for (size_t q = cut; q < sv.size(); ++q) m1 += sv[q];
            m0 /= double(cut), m1 /= double(sv.size() - cut);
            const double between = double(cut) * double(sv.size() - cut) * (m1 - m0) * (m1 - m0);
            // Only a split between the squares' black and white levels is plausible.
            const double at = 0.5 * (sv[cut - 1] + sv[cut]);
            if (between > best_between && at > std::min(white_v, black_v) && at < std::max(white_v, black_v))
              best_between = between, mid = at;
          }
        }
        for (int b = 0; b < cells; ++b)
          for (int a = 0; a < cells; ++a) {
            const int expect = (a == 0 || b == 0 || a == cells - 1 || b == cells - 1)
                                   ? 0
                                   : t.marker_bits[size_t((b - 1) * n + (a - 1))];
            const double x = val[size_t(b * cells + a)];
            if (!std::isfinite(x)) continue;
            const bool white = (x > mid) != p.inverted;
            ++p.known;
            (int(white) == expect ? p.matches : p.mismatches)++;
          }
        if (p.known < 12) continue;
        any = true;
        if (p.score() > best.score()) {
          second = std::max(second, best.score());
          best = p;
        } else {
          second = std::max(second, p.score());
        }
      }
  }
  return any;
}

// Removes the sparsest outer rows/columns of g until it fits within the board (either way
// round); returns the corners removed, or -1 if more than a quarter would go.
int trimToBoard(d::Grid& g, cv::Size inner) {
  auto fitsAs = [&](const d::Grid& h, int w, int ht) {
    int imin = INT32_MAX, imax = INT32_MIN, jmin = INT32_MAX, jmax = INT32_MIN;
    for (const auto& [k, p] : h.corners) {
      imin = std::min(imin, k.first), imax = std::max(imax, k.first);
      jmin = std::min(jmin, k.second), jmax = std::max(jmax, k.second);
    }
    return std::pair<int, int>{imax - imin + 1 - w, jmax - jmin + 1 - ht};  // excess along i, j
  };
  const size_t n0 = g.corners.size();
  d::Grid best;
  int best_removed = -1;
  for (int turn = 0; turn < 2; ++turn) {
    const int w = turn ? inner.height : inner.width, ht = turn ? inner.width : inner.height;
    d::Grid h = g;
    for (;;) {
      const auto [ei, ej] = fitsAs(h, w, ht);
      if (ei <= 0 && ej <= 0) break;
      if (h.corners.size() < 4) break;
      // The sparsest outer line along the axis with an excess.
      const bool along_i = ei > 0;
      int lo = INT32_MAX, hi = INT32_MIN;
      for (const auto& [k, p] : h.corners) {
        const int c = along_i ? k.first : k.second;
        lo = std::min(lo, c), hi = std::max(hi, c);
      }
      int nlo = 0, nhi = 0;
      for (const auto& [k, p] : h.corners) {
        const int c = along_i ? k.first : k.second;
        nlo += c == lo, nhi += c == hi;
      }
      const int drop = nlo <= nhi ? lo : hi;
      for (auto it = h.corners.begin(); it != h.corners.end();)
        it = ((along_i ? it->first.first : it->first.second) == drop) ? h.corners.erase(it) : std::next(it);
    }
    const auto [ei, ej] = fitsAs(h, w, ht);
    if (ei > 0 || ej > 0) continue;
    const int removed = int(n0 - h.corners.size());
    if (best_removed < 0 || removed < best_removed) best_removed = removed, best = h;
  }
  if (best_removed < 0 || best_removed * 4 > int(n0)) return -1;
  g = best;
  return best_removed;
}

// The image vectors along the grid's two axes at position k (the mean of the steps to its
// neighbours on either side); zero where the grid has no neighbour along that axis.
std::pair<cv::Point2f, cv::Point2f> gridAxes(const d::Grid& g, Key k) {
  auto step = [&](int di, int dj) {
    const auto at = g.corners.find(k);
    const auto fw = g.corners.find({k.first + di, k.second + dj});
    const auto bw = g.corners.find({k.first - di, k.second - dj});
    cv::Point2f s(0, 0);
    int n = 0;
    if (fw != g.corners.end()) s += fw->second - at->second, ++n;
    if (bw != g.corners.end()) s += at->second - bw->second, ++n;
    return n ? s * (1.f / float(n)) : s;
  };
  return {step(1, 0), step(0, 1)};
}

// Sub-pixel refinement of every corner. Saddle point of the image smoothed at a scale from the
// spacing (the start, and the fallback); then, with opt.corner_model, the fit of the blurred
// X-corner model over a window of corner_radius_frac x the distance to the nearest parallel grid
// line (from the corner's own neighbours, so foreshortened views get smaller windows).
void refineCorners(const cv::Mat& unit, std::vector<cv::Point2f>& pts, std::vector<char>& ok,
                   const std::vector<std::pair<cv::Point2f, cv::Point2f>>& axes, double spacing,
                   const TargetDetectOptions& opt, std::vector<char>* model_ok = nullptr) {
  ok.assign(pts.size(), 1);
  if (model_ok) model_ok->assign(pts.size(), 0);
  const double frac = opt.refine_sigma_frac;
  if (frac <= 0 && !opt.corner_model) return;
  if (frac > 0) {
    const double sigma = std::clamp(frac * spacing, 0.4, 4.0);
    const d::Derivatives dv = d::derivatives(unit, sigma);
    for (size_t i = 0; i < pts.size(); ++i)
      ok[i] = d::refineSaddle(dv.dx, dv.dy, dv.dxx, dv.dxy, dv.dyy, pts[i], 0.25 * spacing);
  }
  if (!opt.corner_model) return;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto [u, v] = axes[i];
    const double nu = cv::norm(u), nv = cv::norm(v);
    if (!(nu > 0 && nv > 0)) continue;  // no neighbour along an axis: the saddle point stays
    const double cross = std::abs(double(u.x) * v.y - double(u.y) * v.x);
    const double line_dist = std::min(cross / nu, cross / nv);  // to the nearest parallel grid line
    cv::Point2f q = pts[i];
    if (d::refineXCorner(unit, q, u, v, opt.corner_radius_frac * line_dist, 0.25 * spacing)) {
      pts[i] = q, ok[i] = 1;
      if (model_ok) (*model_ok)[i] = 1;
    }
  }
}

}  // namespace

std::vector<cv::Point2f> refineChessboardCorners(const cv::Mat& image, const std::vector<cv::Point2f>& corners,
                                                 cv::Size inner, const TargetDetectOptions& opt, std::vector<char>* refined) {
  if (image.empty()) throw CalibrationError(K::InvalidInput, "refineChessboardCorners: empty image");
  try {
    opt.validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(K::InvalidInput, e.what());
  }
  if (inner.width < 2 || inner.height < 2 || int(corners.size()) != inner.area())
    throw CalibrationError(K::InvalidInput, "refineChessboardCorners: " + std::to_string(corners.size()) +
                                                " corners for a board of " + std::to_string(inner.width) + " x " +
                                                std::to_string(inner.height));
  for (const auto& c : corners)
    if (!std::isfinite(c.x) || !std::isfinite(c.y))
      throw CalibrationError(K::InvalidInput, "refineChessboardCorners: non-finite corner");
  std::vector<cv::Point2f> pts = corners;
  if (refined) refined->assign(pts.size(), 0);
  const cv::Mat unit = d::toUnitFloat(image);
  if (unit.empty()) return pts;
  // The grid as detectTarget's refinement takes it: (col, row) -> px, the axes from the neighbours.
  d::Grid g;
  for (int r = 0; r < inner.height; ++r)
    for (int c = 0; c < inner.width; ++c) g.corners[{c, r}] = corners[size_t(r * inner.width + c)];
  std::vector<double> steps;
  std::vector<std::pair<cv::Point2f, cv::Point2f>> axes;
  for (int r = 0; r < inner.height; ++r)
    for (int c = 0; c < inner.width; ++c) {
      axes.push_back(gridAxes(g, {c, r}));
      const cv::Point2f p = corners[size_t(r * inner.width + c)];
      if (c + 1 < inner.width) steps.push_back(cv::norm(corners[size_t(r * inner.width + c + 1)] - p));
      if (r + 1 < inner.height) steps.push_back(cv::norm(corners[size_t((r + 1) * inner.width + c)] - p));
    }
  std::nth_element(steps.begin(), steps.begin() + long(steps.size() / 2), steps.end());
  const double spacing = steps[steps.size() / 2];
  if (!(spacing > 1)) return pts;
  std::vector<char> ok;
  refineCorners(unit, pts, ok, axes, spacing, opt, refined);
  // A failed saddle leaves its start unchanged: every corner stays usable.
  return pts;
}

namespace {

TargetView detectCharuco(const cv::Mat& unit, const Target& t, const TargetDetectOptions& opt, TargetView v) {
  cv::Mat img8;
  unit.convertTo(img8, CV_8U, 255.0);
  auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  clahe->apply(img8, img8);
  auto dict = cv::aruco::getPredefinedDictionary(t.dictionary);
  auto board = cv::aruco::CharucoBoard::create(t.inner.width + 1, t.inner.height + 1, float(t.square_m),
                                               float(t.charuco_marker_m), dict);
  auto params = cv::aruco::DetectorParameters::create();
  params->detectInvertedMarker = true;
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  cv::aruco::detectMarkers(img8, dict, corners, ids, params, rejected);
  if (ids.empty()) {
    v.reason = "no ArUco marker of the board's dictionary";
    return v;
  }
  cv::aruco::refineDetectedMarkers(img8, board, corners, ids, rejected);
  std::vector<cv::Point2f> cc;
  std::vector<int> cid;
  cv::aruco::interpolateCornersCharuco(corners, ids, img8, board, cc, cid);
  if (int(cc.size()) < opt.min_corners) {
    v.reason = std::to_string(ids.size()) + " markers, " + std::to_string(cc.size()) + " ChArUco corners (need " +
               std::to_string(opt.min_corners) + ")";
    return v;
  }
  // Spacing for the saddle refinement: median distance between corners adjacent on the board.
  std::map<int, cv::Point2f> by_id;
  for (size_t i = 0; i < cc.size(); ++i) by_id[cid[i]] = cc[i];
  std::vector<double> sp;
  for (const auto& [id, p] : by_id) {
    auto r = by_id.find(id + 1);
    if (r != by_id.end() && (id + 1) % t.inner.width != 0) sp.push_back(cv::norm(r->second - p));
  }
  if (!sp.empty()) {
    std::nth_element(sp.begin(), sp.begin() + long(sp.size() / 2), sp.end());
    v.spacing_px = sp[sp.size() / 2];
  }
  // interpolateCornersCharuco's own cornerSubPix is kept: the saddle refinement of the other
  // boards measured 0.45 px RMS against its 0.34 px on a rendered low-contrast view (the markers
  // reach within 0.125 square of each corner).
  for (size_t i = 0; i < cc.size(); ++i) {
    v.image_points.push_back(cc[i]);
    v.ids.push_back(cid[i]);
    v.object_points.push_back(t.point(cid[i] % t.inner.width, cid[i] / t.inner.width));
  }
  v.identified = true;
  v.found = true;
  v.reason = std::to_string(ids.size()) + " markers";
  return v;
}

}  // namespace

TargetView detectTarget(const cv::Mat& image, const Target& t, const TargetDetectOptions& opt,
                        const std::string& source) {
  if (image.empty()) throw CalibrationError(K::InvalidInput, "target: empty image '" + source + "'");
  try {
    t.validate();
    opt.validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(K::InvalidInput, e.what());
  }
  TargetView v;
  v.source = source;
  v.image_size = image.size();
  const cv::Mat unit = d::toUnitFloat(image);
  if (unit.empty()) {
    v.reason = "no finite pixel";
    return v;
  }
  if (t.type == TargetType::Charuco) return detectCharuco(unit, t, opt, v);

  const cv::Mat norm = d::localContrast(unit, 6.0);
  d::GridOptions go;
  go.min_spacing_px = opt.min_spacing_px;
  go.max_spacing_px = opt.max_spacing_px;
  go.max_span = std::max(t.inner.width, t.inner.height) + 2;
  const auto saddles = d::findSaddles(norm, go);
  if (saddles.size() < 4) {
    v.reason = "no chessboard corners (" + std::to_string(saddles.size()) + " X-corner candidates)";
    return v;
  }
  const auto grids = d::growGrids(unit, saddles, go, 3);
  if (grids.empty()) {
    v.reason = "no grid of corners among " + std::to_string(saddles.size()) + " X-corner candidates";
    return v;
  }
  cv::Mat light;
  cv::GaussianBlur(unit, light, cv::Size(), 1.0, 1.0, cv::BORDER_REFLECT);
  std::string why;
  for (d::Grid g : grids) {
    // A grid larger than the board has picked up X-junctions beyond its rim (a hand or the frame
    // against the outer squares): its sparsest outer rows or columns go until it fits.
    const int trimmed = trimToBoard(g, t.inner);
    if (trimmed < 0) {
      why = "a grid larger than the board";
      continue;
    }
    int imin = INT32_MAX, imax = INT32_MIN, jmin = INT32_MAX, jmax = INT32_MIN;
    for (const auto& [k, p] : g.corners) {
      imin = std::min(imin, k.first), imax = std::max(imax, k.first);
      jmin = std::min(jmin, k.second), jmax = std::max(jmax, k.second);
    }
    const int span_i = imax - imin + 1, span_j = jmax - jmin + 1;
    if (int(g.corners.size()) < opt.min_corners) {
      why = "only " + std::to_string(g.corners.size()) + " corners in a grid (need " + std::to_string(opt.min_corners) + ")";
      continue;
    }
    // Board indices.
    std::vector<std::pair<Key, cv::Point2f>> pts;  // board (col, row) or local grid, px
    bool identified = false;
    Placement pl;
    if (t.type == TargetType::Coded) {
      int second = 0;
      const bool read = identifyCoded(g, light, t, pl, second);
      // Accepted: at most 2 cells wrong of >= 12 read, and no other placement as good.
      if (read && pl.mismatches <= 2 && pl.matches >= 12 && pl.score() - second >= 3) {
        identified = true;
        v.marker_mismatches = pl.mismatches;
        v.inverted = pl.inverted;
      } else if (read) {
        why = "marker not read (best placement " + std::to_string(pl.matches) + " cells right, " +
              std::to_string(pl.mismatches) + " wrong, runner-up score " + std::to_string(second) + ")";
      } else {
        why = "marker outside the view or covered";
      }
    } else if ((span_i == t.inner.width && span_j == t.inner.height) ||
               (span_j == t.inner.width && span_i == t.inner.height)) {
      if (int(g.corners.size()) == t.inner.area()) {
        identified = true;
        // Rows along the board's longer side as boardPoints has them; first corner top-left-most.
        pl.m = span_i == t.inner.width ? D4{1, 0, 0, 1} : D4{0, 1, 1, 0};
        const int c0 = pl.m.a * imin + pl.m.b * jmin, r0 = pl.m.c * imin + pl.m.d * jmin;
        pl.tc = -c0, pl.tr = -r0;
      }
    }
    if (!identified && opt.require_identified) continue;
    // Orientation of the local grid: x along i, y along j as seen (right-handed in the image).
    int flip = 1;
    if (!identified) {
      const auto& c = g.corners;
      cv::Point2f u(0, 0), w(0, 0);
      for (const auto& [k, p] : c) {
        auto r = c.find({k.first + 1, k.second});
        auto dn = c.find({k.first, k.second + 1});
        if (r != c.end()) u += r->second - p;
        if (dn != c.end()) w += dn->second - p;
      }
      flip = (u.x * w.y - u.y * w.x) < 0 ? -1 : 1;
    }
    std::vector<std::pair<cv::Point2f, cv::Point2f>> axes;  // per entry of pts
    for (const auto& [k, p] : g.corners) {
      Key b;
      if (identified) {
        b = toBoard(pl, k);
        if (t.hidden(b.first, b.second)) continue;
      } else {
        b = flip > 0 ? Key{k.first - imin, k.second - jmin} : Key{k.second - jmin, k.first - imin};
      }
      pts.emplace_back(b, p);
      axes.push_back(gridAxes(g, k));
    }
    std::vector<cv::Point2f> px;
    for (const auto& q : pts) px.push_back(q.second);
    std::vector<char> ok;
    refineCorners(unit, px, ok, axes, g.spacing_px, opt);
    for (size_t i = 0; i < pts.size(); ++i) {
      if (!ok[i]) continue;
      const Key b = pts[i].first;
      v.image_points.push_back(px[i]);
      v.object_points.push_back(t.point(b.first, b.second));
      v.ids.push_back(identified ? b.second * t.inner.width + b.first : -1);
    }
    if (int(v.image_points.size()) < opt.min_corners) {
      why = "only " + std::to_string(v.image_points.size()) + " corners after sub-pixel refinement";
      v.image_points.clear(), v.object_points.clear(), v.ids.clear();
      continue;
    }
    v.identified = identified;
    v.spacing_px = g.spacing_px;
    v.found = true;
    if (t.type == TargetType::Coded)
      v.reason = identified ? "marker read (" + std::to_string(pl.mismatches) + " cells wrong)" + (pl.inverted ? ", inverted" : "")
                            : why + "; grid coordinates only";
    else
      v.reason = identified ? "full board" : "partial board, grid coordinates";
    return v;
  }
  v.reason = why.empty() ? "no grid of the board's size" : why;
  return v;
}

// --- calibration with outlier rejection ----------------------------------------------------

TargetCalibration calibrateTargets(const std::vector<TargetView>& views, const Target& t, cv::Size image_size,
                                   const TargetCalibrateOptions& opt) {
  try {
    t.validate();
    opt.validate();
  } catch (const std::invalid_argument& e) {
    throw CalibrationError(K::InvalidInput, e.what());
  }
  if (image_size.width < 1 || image_size.height < 1) throw CalibrationError(K::InvalidInput, "calibrate: bad image size");
  TargetCalibration out;
  out.views.resize(views.size());
  std::vector<std::vector<char>> keep(views.size());
  std::vector<char> active(views.size(), 0);
  for (size_t i = 0; i < views.size(); ++i) {
    ViewReport& r = out.views[i];
    r.source = views[i].source;
    r.found = views[i].found;
    r.corners = int(views[i].image_points.size());
    if (views[i].image_points.size() != views[i].object_points.size())
      throw CalibrationError(K::InvalidInput, "calibrate: view '" + views[i].source + "' has mismatched points");
    if (!views[i].found) {
      r.reason = "not found: " + views[i].reason;
      continue;
    }
    if (views[i].image_size != image_size) {
      r.reason = "image size differs";
      continue;
    }
    if (r.corners < opt.min_corners) {
      r.reason = "too few corners";
      continue;
    }
    ++out.found;
    active[i] = 1;
    keep[i].assign(views[i].image_points.size(), 1);
  }
  int flags = 0;
  if (opt.fix_aspect) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (opt.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (opt.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  cv::Mat Km, D;
  std::vector<cv::Mat> rv, tv;
  std::vector<size_t> order;
  double opencv_rms = 0;
  std::vector<std::vector<double>> res(views.size());
  cv::Mat std_int;
  // Calibrates with the active views' kept corners; residuals of every corner of the active views.
  auto solve = [&]() {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    order.clear();
    for (size_t i = 0; i < views.size(); ++i) {
      if (!active[i]) continue;
      std::vector<cv::Point3f> o;
      std::vector<cv::Point2f> p;
      for (size_t k = 0; k < keep[i].size(); ++k)
        if (keep[i][k]) o.push_back(views[i].object_points[k]), p.push_back(views[i].image_points[k]);
      obj.push_back(o), img.push_back(p), order.push_back(i);
    }
    if (int(order.size()) < opt.min_views) {
      std::string msg = "calibrate: " + std::to_string(order.size()) + " usable views, need " +
                        std::to_string(opt.min_views) + ";";
      for (const auto& r : out.views)
        if (!r.reason.empty()) msg += " " + r.source + ": " + r.reason + ";";
      throw CalibrationError(K::TooFewPoints, msg);
    }
    Km = cv::Mat::eye(3, 3, CV_64F);
    D = cv::Mat::zeros(5, 1, CV_64F);
    try {
      // As cv::calibrateCamera, plus the parameters' standard deviations (fx fy cx cy k1 k2 p1 p2 k3).
      cv::Mat std_ext, per_view;
      opencv_rms = cv::calibrateCamera(obj, img, image_size, Km, D, rv, tv, std_int, std_ext, per_view, flags);
    } catch (const cv::Exception& e) {
      throw CalibrationError(K::Degenerate, "calibrate: cv::calibrateCamera failed: " + e.msg);
    }
    if (!cv::checkRange(Km) || !cv::checkRange(D)) throw CalibrationError(K::Degenerate, "calibrate: diverged");
    double sq = 0;
    size_t n = 0;
    for (size_t a = 0; a < order.size(); ++a) {
      const size_t i = order[a];
      std::vector<cv::Point2f> proj;
      cv::projectPoints(views[i].object_points, rv[a], tv[a], Km, D, proj);
      res[i].resize(proj.size());
      double vs = 0;
      int kept = 0;
      for (size_t k = 0; k < proj.size(); ++k) {
        const cv::Point2f dd = proj[k] - views[i].image_points[k];
        res[i][k] = std::sqrt(double(dd.dot(dd)));
        if (keep[i][k]) sq += res[i][k] * res[i][k], ++n, vs += res[i][k] * res[i][k], ++kept;
      }
      out.views[i].corners_used = kept;
      out.views[i].rms_px = kept ? std::sqrt(vs / kept) : 0;
    }
    return std::sqrt(sq / double(std::max<size_t>(n, 1)));
  };
  // The outlier rounds, until nothing changes; ends with the last selection's solution.
  auto rounds = [&]() {
    bool changed = true;
    if (!opt.reject_outliers) changed = false, solve();
    for (int round = 0; round < opt.max_rounds && changed; ++round) {
      solve();
      changed = false;
      // Corners: judged against this solution (a corner dropped earlier may come back), at a
      // multiple of the noise from the median residual of every corner of the active views.
      std::vector<double> all_res;
      for (size_t i : order) all_res.insert(all_res.end(), res[i].begin(), res[i].end());
      std::nth_element(all_res.begin(), all_res.begin() + long(all_res.size() / 2), all_res.end());
      const double sigma = all_res.empty() ? 0.0 : all_res[all_res.size() / 2] / 1.1774;
      const double corner_thr = std::max(opt.corner_outlier_px, opt.corner_outlier_sigmas * sigma);
      std::vector<double> view_rms;
      for (size_t i : order) {
        int kept = 0;
        double vs = 0;
        for (size_t k = 0; k < keep[i].size(); ++k) {
          const char want = res[i][k] <= corner_thr;
          if (want != keep[i][k]) keep[i][k] = want, changed = true;
          if (want) vs += res[i][k] * res[i][k], ++kept;
        }
        out.views[i].corners_used = kept;
        out.views[i].rms_px = kept ? std::sqrt(vs / kept) : 0;
        view_rms.push_back(out.views[i].rms_px);
      }
      std::vector<double> sorted = view_rms;
      std::nth_element(sorted.begin(), sorted.begin() + long(sorted.size() / 2), sorted.end());
      const double view_thr = std::max(opt.view_outlier_px, opt.view_outlier_factor * sorted[sorted.size() / 2]);
      for (size_t i : order) {
        ViewReport& r = out.views[i];
        if (r.corners_used < opt.min_corners) {
          active[i] = 0, changed = true;
          r.reason = "rejected: " + std::to_string(r.corners_used) + " corners left after outlier removal";
        } else if (r.rms_px > view_thr) {
          active[i] = 0, changed = true;
          char b[96];
          std::snprintf(b, sizeof b, "rejected: reprojection %.3f px > %.3f px", r.rms_px, view_thr);
          r.reason = b;
        }
      }
    }
    if (changed) solve();  // the last selection's solution, so that the reports match the result
  };
  rounds();
  // The tangential terms from the data: k-fold cross-validation over the used views (view a in
  // fold a % k). Each fold's views are held out, the others calibrated with p1, p2 free and with
  // them at 0, and each held-out view's kept corners reprojected through those intrinsics with its
  // own pose (solvePnP from the full solution's). p1, p2 stay free only if that lowers the
  // held-out error by more than its standard error (the one-standard-error rule); else they are
  // fixed at 0 and the rounds run again.
  if (opt.zero_tangent) {
    out.tangential = "zero (asked)";
  } else if (!opt.auto_tangent || !opt.reject_outliers) {
    out.tangential = "free (asked)";
  } else {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    for (size_t i : order) {
      std::vector<cv::Point3f> o;
      std::vector<cv::Point2f> q;
      for (size_t k = 0; k < keep[i].size(); ++k)
        if (keep[i][k]) o.push_back(views[i].object_points[k]), q.push_back(views[i].image_points[k]);
      obj.push_back(o), img.push_back(q);
    }
    const std::vector<cv::Mat> rv_all = rv, tv_all = tv;
    const int folds = std::min<int>(opt.tangent_folds, int(order.size()));
    // Per used view: the mean squared held-out residual of its corners (NaN: not evaluated).
    auto heldOut = [&](int fl) {
      std::vector<double> mse(order.size(), std::numeric_limits<double>::quiet_NaN());
      for (int f = 0; f < folds; ++f) {
        std::vector<std::vector<cv::Point3f>> to;
        std::vector<std::vector<cv::Point2f>> ti;
        for (size_t a = 0; a < order.size(); ++a)
          if (int(a % size_t(folds)) != f) to.push_back(obj[a]), ti.push_back(img[a]);
        if (int(to.size()) < opt.min_views) continue;
        cv::Mat Kf = cv::Mat::eye(3, 3, CV_64F), Df = cv::Mat::zeros(5, 1, CV_64F);
        std::vector<cv::Mat> rf, tf;
        try {
          cv::calibrateCamera(to, ti, image_size, Kf, Df, rf, tf, fl);
        } catch (const cv::Exception&) {
          continue;
        }
        for (size_t a = 0; a < order.size(); ++a) {
          if (int(a % size_t(folds)) != f) continue;
          cv::Mat r = rv_all[a].clone(), tt = tv_all[a].clone();
          cv::solvePnP(obj[a], img[a], Kf, Df, r, tt, true, cv::SOLVEPNP_ITERATIVE);
          std::vector<cv::Point2f> proj;
          cv::projectPoints(obj[a], r, tt, Kf, Df, proj);
          double sq = 0;
          for (size_t k = 0; k < proj.size(); ++k) {
            const cv::Point2f dd = proj[k] - img[a][k];
            sq += double(dd.dot(dd));
          }
          mse[a] = sq / double(std::max<size_t>(proj.size(), 1));
        }
      }
      return mse;
    };
    const auto m_free = heldOut(flags), m_zero = heldOut(flags | cv::CALIB_ZERO_TANGENT_DIST);
    // The one-standard-error rule: the simpler model unless the fuller one's held-out error is
    // lower by more than the standard error of the difference (views as the samples).
    std::vector<double> diff;
    double sum_free = 0, sum_zero = 0;
    for (size_t a = 0; a < order.size(); ++a)
      if (std::isfinite(m_free[a]) && std::isfinite(m_zero[a]))
        diff.push_back(m_free[a] - m_zero[a]), sum_free += m_free[a], sum_zero += m_zero[a];
    double mean = 0, se = 0;
    for (double d : diff) mean += d;
    mean /= double(std::max<size_t>(diff.size(), 1));
    for (double d : diff) se += (d - mean) * (d - mean);
    se = diff.size() > 1 ? std::sqrt(se / double(diff.size() - 1) / double(diff.size())) : 0;
    const double nd = double(std::max<size_t>(diff.size(), 1));
    const double e_free = std::sqrt(sum_free / nd), e_zero = std::sqrt(sum_zero / nd);
    const bool keep_free = diff.size() >= 2 && mean < -se;
    const double p1 = D.at<double>(2), p2 = D.at<double>(3);
    const double s1 = std_int.total() > 7 ? std_int.at<double>(6) : 0, s2 = std_int.total() > 7 ? std_int.at<double>(7) : 0;
    char b[200];
    std::snprintf(b, sizeof b,
                  "p1 %.2g +- %.2g, p2 %.2g +- %.2g; held-out RMS (%d-fold) %.4f px free, %.4f px at 0, "
                  "difference %.2g +- %.2g px^2: ",
                  p1, s1, p2, s2, folds, e_free, e_zero, mean, se);
    out.tangential = b;
    if (keep_free) {
      out.tangential += "free";
    } else {
      out.tangential += "zero";
      flags |= cv::CALIB_ZERO_TANGENT_DIST;
      out.tangent_zeroed = true;
      rounds();
    }
  }
  if (opt.zero_tangent) out.tangent_zeroed = true;
  if (std_int.total() >= 4)
    for (int k = 0; k < 4; ++k) out.sigma_intrinsics[k] = std_int.at<double>(k);
  Result& R = out.result;
  R.board = t.chessboard();
  R.image_size = image_size;
  R.flags = flags;
  R.K = cv::Matx33d(Km.ptr<double>());
  for (int i = 0; i < 5; ++i) R.distortion[i] = D.at<double>(i);
  R.opencv_rms = opencv_rms;
  double sq = 0;
  size_t n = 0;
  for (size_t a = 0; a < order.size(); ++a) {
    const size_t i = order[a];
    ViewReport& r = out.views[i];
    r.used = true;
    r.reason = "used";
    R.images.push_back(views[i].source);
    R.per_view_error.push_back(r.rms_px);
    R.rvecs.emplace_back(rv[a].at<double>(0), rv[a].at<double>(1), rv[a].at<double>(2));
    R.tvecs.emplace_back(tv[a].at<double>(0), tv[a].at<double>(1), tv[a].at<double>(2));
    sq += r.rms_px * r.rms_px * r.corners_used;
    n += size_t(r.corners_used);
    ++out.used;
  }
  out.corners_used = int(n);
  R.mean_error = std::sqrt(sq / double(std::max<size_t>(n, 1)));
  return out;
}

}  // namespace rc::calibration
