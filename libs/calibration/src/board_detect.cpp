#include <rc/calibration/board_detect.hpp>

#include "lm.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace rc::calibration {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;
using rc::geometry::Isometry3d;
using K = CalibrationError::Kind;

namespace {

struct PlaneFit {
  Vector3d n = Vector3d::UnitZ();
  double d = 0;
  double rms = 0;
};

PlaneFit fitPlane(const std::vector<Vector3d>& P) {
  Vector3d mean = Vector3d::Zero();
  for (const auto& p : P) mean += p;
  mean /= double(P.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : P) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  PlaneFit f;
  f.n = es.eigenvectors().col(0).normalized();
  if (f.n.dot(mean) > 0) f.n = -f.n;  // towards the sensor (origin)
  f.d = f.n.dot(mean);
  f.rms = std::sqrt(std::max(es.eigenvalues()(0), 0.0) / double(P.size()));
  return f;
}

// Signed-free distance of a 2D point to the boundary of an axis-aligned rectangle |x|<=a, |y|<=b.
double boundaryDistance(const Vector2d& p, double a, double b) {
  const double dx = std::abs(p.x()) - a, dy = std::abs(p.y()) - b;
  if (dx <= 0 && dy <= 0) return std::max(dx, dy);  // inside: minus the distance to the nearest side
  return std::hypot(std::max(dx, 0.0), std::max(dy, 0.0));
}

}  // namespace

LaserBoard detectBoardInSweep(const LaserGrid& grid, const RectBoard& board, const BoardDetectOptions& opt) {
  if (grid.lines < 2 || grid.beams < 2 || grid.points.size() != size_t(grid.lines) * size_t(grid.beams))
    throw CalibrationError(K::InvalidInput, "board in sweep: grid of " + std::to_string(grid.lines) + " x " +
                                                std::to_string(grid.beams) + " with " +
                                                std::to_string(grid.points.size()) + " points");
  if (!(board.width > 0 && board.height > 0))
    throw CalibrationError(K::InvalidInput, "board in sweep: board size must be > 0");
  if (!grid.intensities.empty() && grid.intensities.size() != grid.points.size())
    throw CalibrationError(K::InvalidInput, "board in sweep: " + std::to_string(grid.intensities.size()) +
                                                " intensities for " + std::to_string(grid.points.size()) + " points");
  const bool use_intensity = opt.edge_from_intensity && !grid.intensities.empty();
  const int L = grid.lines, B = grid.beams;
  const size_t N = grid.points.size();
  std::vector<char> available(N, 0);
  std::vector<int> pool;
  for (size_t i = 0; i < N; ++i)
    if (grid.points[i].allFinite() && grid.points[i].squaredNorm() > 0) available[i] = 1, pool.push_back(int(i));
  std::mt19937_64 rng(opt.seed);
  const double thr = opt.plane_threshold_m;
  const double wmax = std::max(board.width, board.height), wmin = std::min(board.width, board.height);
  auto P = [&](int i) { return grid.points[size_t(i)].cast<double>(); };

  for (int plane = 0; plane < opt.max_planes; ++plane) {
    if (int(pool.size()) < opt.min_board_points) break;
    // RANSAC: hypotheses scored on a fixed random sample of the pool.
    std::vector<int> sample;
    {
      const size_t ns = std::min<size_t>(pool.size(), 4000);
      std::sample(pool.begin(), pool.end(), std::back_inserter(sample), ns, rng);
    }
    std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
    Vector3d best_n = Vector3d::UnitZ();
    double best_d = 0;
    int best_count = -1;
    for (int it = 0; it < opt.ransac_iterations; ++it) {
      const Vector3d a = P(pool[pick(rng)]), b = P(pool[pick(rng)]), c = P(pool[pick(rng)]);
      Vector3d n = (b - a).cross(c - a);
      const double nn = n.norm();
      if (nn < 1e-9) continue;
      n /= nn;
      const double d = n.dot(a);
      int count = 0;
      for (int s : sample) count += std::abs(n.dot(P(s)) - d) < thr;
      if (count > best_count) best_count = count, best_n = n, best_d = d;
    }
    // Inliers over the whole pool, refined twice by least squares.
    std::vector<char> inlier(N, 0);
    for (int round = 0; round < 2; ++round) {
      std::vector<Vector3d> pts;
      for (int i : pool) {
        const bool in = std::abs(best_n.dot(P(i)) - best_d) < thr;
        inlier[size_t(i)] = in;
        if (in) pts.push_back(P(i));
      }
      if (pts.size() < 3) break;
      const PlaneFit f = fitPlane(pts);
      best_n = f.n, best_d = f.d;
    }
    for (int i : pool) inlier[size_t(i)] = std::abs(best_n.dot(P(i)) - best_d) < thr;
    // Connected patches on the grid (4-neighbours).
    std::vector<int> label(N, -1);
    std::vector<std::vector<int>> patches;
    for (int i : pool) {
      if (!inlier[size_t(i)] || label[size_t(i)] >= 0) continue;
      std::vector<int> stack{i}, members;
      label[size_t(i)] = int(patches.size());
      while (!stack.empty()) {
        const int k = stack.back();
        stack.pop_back();
        members.push_back(k);
        const int l = k / B, b = k % B;
        const int nb[4][2] = {{l - 1, b}, {l + 1, b}, {l, b - 1}, {l, b + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[0] >= L || q[1] < 0 || q[1] >= B) continue;
          const int j = q[0] * B + q[1];
          if (inlier[size_t(j)] && label[size_t(j)] < 0) label[size_t(j)] = label[size_t(i)], stack.push_back(j);
        }
      }
      patches.push_back(std::move(members));
    }
    for (const auto& patch : patches) {
      if (int(patch.size()) < opt.min_board_points) continue;
      std::vector<Vector3d> pts;
      pts.reserve(patch.size());
      for (int k : patch) pts.push_back(P(k));
      const PlaneFit f = fitPlane(pts);
      // In-plane basis and extents along the principal axes.
      Vector3d mean = Vector3d::Zero();
      for (const auto& p : pts) mean += p;
      mean /= double(pts.size());
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (const auto& p : pts) C += (p - mean) * (p - mean).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      const Vector3d e_long = es.eigenvectors().col(2), e_short = es.eigenvectors().col(1);
      double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
      for (const auto& p : pts) {
        const double s[2] = {(p - mean).dot(e_long), (p - mean).dot(e_short)};
        for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], s[k]), hi[k] = std::max(hi[k], s[k]);
      }
      const double ext_long = hi[0] - lo[0], ext_short = hi[1] - lo[1];
      const double tol = opt.size_tolerance;
      // Loose test first (principal axes follow the sampling density, not only the shape): the
      // patch must fit within the board's diagonal and be at least as wide as its short side.
      const double diag = std::hypot(wmax, wmin);
      if (ext_long > diag * (1 + tol) || ext_short < wmin * (1 - tol) || ext_long < wmax * (1 - tol)) continue;

      // The board. Edge points: run ends along lines and along beam columns, half a step out.
      std::vector<char> on(N, 0);
      for (int k : patch) on[size_t(k)] = 1;
      LaserBoard out;
      out.normal = f.n;
      out.d = f.d;
      out.plane_rms_m = f.rms;
      out.inliers = pts;
      auto onPlane = [&](const Vector3d& p) {
        // Along the ray through p (from the sensor origin) onto the plane.
        const double s = f.d / f.n.dot(p);
        return Vector3d(p * s);
      };
      // The fraction of beam j's footprint on the board (use_intensity): its intensity against the
      // board's own nearby, the median over the patch's deep interior cells (every cell within 2
      // lines and 2 beams on the patch: clear of the partly covered ones) within 6 lines and 6
      // beams of j; 1 where there is none.
      std::vector<char> deep;
      if (use_intensity) {
        deep.assign(N, 0);
        for (int k : patch) {
          const int l = k / B, b = k % B;
          bool all = l >= 2 && l < L - 2 && b >= 2 && b < B - 2;
          for (int dl = -2; dl <= 2 && all; ++dl)
            for (int db = -2; db <= 2 && all; ++db) all = on[size_t((l + dl) * B + b + db)] != 0;
          deep[size_t(k)] = all && std::isfinite(grid.intensities[size_t(k)]) && grid.intensities[size_t(k)] > 0;
        }
      }
      // The reference at j: a plane in (line, beam) fitted to those cells' intensities (the
      // board's intensity changes with range and incidence across it, and the deep cells all lie
      // on one side of an edge cell).
      auto covered = [&](int j) {
        const int l = j / B, b = j % B;
        Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
        Eigen::Vector3d y = Eigen::Vector3d::Zero();
        int n = 0;
        for (int dl = -6; dl <= 6; ++dl)
          for (int db = -6; db <= 6; ++db) {
            const int ll = l + dl, bb = b + db;
            if (ll < 0 || ll >= L || bb < 0 || bb >= B || !deep[size_t(ll * B + bb)]) continue;
            const Eigen::Vector3d x(1.0, dl, db);
            A += x * x.transpose();
            y += x * double(grid.intensities[size_t(ll * B + bb)]);
            ++n;
          }
        const float v = grid.intensities[size_t(j)];
        if (n < 6 || !std::isfinite(v)) return 1.0;
        const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
        double r0 = y(0) / A(0, 0);  // the mean where the cells do not span a plane
        if (ldlt.info() == Eigen::Success && ldlt.rcond() > 1e-9) r0 = ldlt.solve(y)(0);
        if (!(r0 > 0)) return 1.0;
        return std::clamp(double(v) / r0, 0.0, 1.0);
      };
      double deficit_sum = 0;
      auto addEdge = [&](int k, int inner) {
        if (inner < 0 || !on[size_t(inner)]) return;  // need the neighbour inside to extrapolate
        const Vector3d a = onPlane(P(k)), b = onPlane(P(inner));
        double deficit = 0;
        if (use_intensity) {
          // The run's end beams inwards from k while partly covered (at most 8: a line that crosses
          // a side at a glancing angle is partly covered over several beams).
          const int step = k - inner;
          for (int m = 0, j = k; m < 8; ++m, j -= step) {
            if (j < 0 || size_t(j) >= N || !on[size_t(j)]) break;
            if (std::abs(step) == 1 && j / B != k / B) break;  // along a line: not into the next one
            const double f = covered(j);
            if (f > 0.995) break;
            deficit += 1 - f;
          }
          if (deficit > 0) ++out.edge_points_partial, deficit_sum += deficit;
        }
        out.edge_points.push_back(a + (0.5 - deficit) * (a - b));
      };
      for (int l = 0; l < L; ++l)
        for (int b = 0; b < B; ++b) {
          const int k = l * B + b;
          if (!on[size_t(k)]) continue;
          // An edge only where the outward neighbour was measured off the board (not at the
          // sweep's own limits, where the board may simply continue).
          // Two neighbours off in a row, so that a single missing point inside is no edge.
          auto off = [&](int j) { return !on[size_t(j)]; };
          const bool left = b > 1 && off(k - 1) && off(k - 2), right = b < B - 2 && off(k + 1) && off(k + 2);
          const bool up = l > 1 && off(k - B) && off(k - 2 * B), down = l < L - 2 && off(k + B) && off(k + 2 * B);
          if (left && b + 1 < B) addEdge(k, k + 1);
          if (right && b > 0) addEdge(k, k - 1);
          if (up && l + 1 < L) addEdge(k, k + B);
          if (down && l > 0) addEdge(k, k - B);
        }
      if (out.edge_points.size() < 8) continue;
      if (out.edge_points_partial > 0) out.edge_mean_deficit_steps = deficit_sum / double(out.edge_points_partial);
      // 2D frame in the plane.
      const Vector3d origin = onPlane(mean);
      const Vector3d ex = (e_long - f.n * f.n.dot(e_long)).normalized();
      const Vector3d ey = f.n.cross(ex);
      std::vector<Vector2d> q;
      for (const auto& e : out.edge_points) q.emplace_back((e - origin).dot(ex), (e - origin).dot(ey));
      // Long side along x of the fit frame: half sizes a = height/2 (long) ... generic: wmax, wmin.
      const double ha = wmax / 2, hb = wmin / 2;
      auto residuals = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
        r.resize(Eigen::Index(q.size()));
        const double c = std::cos(x(2)), s = std::sin(x(2));
        for (size_t i = 0; i < q.size(); ++i) {
          const Vector2d d = q[i] - Vector2d(x(0), x(1));
          const Vector2d p(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
          r(Eigen::Index(i)) = boundaryDistance(p, ha, hb) / 0.01;
        }
      };
      Eigen::VectorXd x0 = Eigen::VectorXd::Zero(3);
      x0(0) = (lo[0] + hi[0]) / 2;
      x0(1) = (lo[1] + hi[1]) / 2;
      // (lo/hi were measured along e_long/e_short; e_short may be -ey: fix the sign.)
      if (e_short.dot(ey) < 0) x0(1) = -x0(1);
      Eigen::VectorXd step(3);
      step << 1e-6, 1e-6, 1e-6;
      const auto lm = detail::levenbergMarquardt(residuals, x0, step, 2.0, 100);
      Eigen::VectorXd r;
      residuals(lm.x, r);
      out.edge_rms_m = 0.01 * std::sqrt(r.squaredNorm() / double(r.size()));
      {
        // The known rectangle must explain the patch: the edge points' median distance to its
        // boundary within 15 mm, and nearly all board points inside it (2 cm slack).
        std::vector<double> ad(size_t(r.size()));
        for (Eigen::Index i = 0; i < r.size(); ++i) ad[size_t(i)] = 0.01 * std::abs(r(i));
        std::nth_element(ad.begin(), ad.begin() + long(ad.size() / 2), ad.end());
        const double cs = std::cos(lm.x(2)), sn = std::sin(lm.x(2));
        size_t outside = 0;
        for (const auto& p : pts) {
          const Vector3d d3 = onPlane(p) - origin;
          const Vector2d d(d3.dot(ex) - lm.x(0), d3.dot(ey) - lm.x(1));
          const Vector2d pr(cs * d.x() + sn * d.y(), -sn * d.x() + cs * d.y());
          if (std::abs(pr.x()) > ha + 0.02 || std::abs(pr.y()) > hb + 0.02) ++outside;
        }
        if (ad[ad.size() / 2] > 0.015 || outside > pts.size() / 20) continue;
      }
      const double c = std::cos(lm.x(2)), s = std::sin(lm.x(2));
      const Vector3d centre = origin + lm.x(0) * ex + lm.x(1) * ey;
      const Vector3d along_long = c * ex + s * ey, along_short = -s * ex + c * ey;
      // Board frame: x along width, y along height, z away from the sensor (-normal).
      const bool width_is_long = board.width >= board.height;
      Vector3d bx = width_is_long ? along_long : along_short;
      const Vector3d bz = -f.n;
      Vector3d by = bz.cross(bx);
      Isometry3d T = Isometry3d::Identity();
      T.linear().col(0) = bx;
      T.linear().col(1) = by;
      T.linear().col(2) = bz;
      T.translation() = centre;
      out.pose.T_sensor_board = T;
      out.pose.width = board.width;
      out.pose.height = board.height;
      return out;
    }
    // Not this plane: drop its inliers and look for the next one.
    std::vector<int> rest;
    rest.reserve(pool.size());
    for (int i : pool)
      if (!inlier[size_t(i)]) rest.push_back(i);
    if (rest.size() == pool.size()) break;
    pool.swap(rest);
  }
  throw CalibrationError(K::NotFound, "board in sweep: no planar patch of " + std::to_string(board.width) + " x " +
                                          std::to_string(board.height) + " m found");
}

std::vector<Vector3d> interiorPoints(const LaserBoard& b, double inset, double max_off, size_t max_points) {
  const Isometry3d inv = b.pose.T_sensor_board.inverse();
  std::vector<Vector3d> in;
  for (const auto& p : b.inliers) {
    // Inside or outside is decided where the point's ray meets the plane: the ray's direction is
    // exact, only the range is noisy. Testing the noisy point itself would keep, near each side
    // of the rectangle, the points whose range error happens to push them inwards: the kept
    // points' range errors then change sign across the board, which tilts every fitted plane
    // (~0.2 deg at 10 mm of noise, measured against the simulator's truth).
    const double np = b.normal.dot(p);
    const Vector3d q = inv * (std::abs(np) > 1e-9 ? Vector3d(p * (b.d / np)) : p);
    if (std::abs(q.x()) <= b.pose.width / 2 - inset && std::abs(q.y()) <= b.pose.height / 2 - inset &&
        std::abs(b.normal.dot(p) - b.d) <= max_off)
      in.push_back(p);
  }
  if (max_points == 0 || in.size() <= max_points) return in;
  std::vector<Vector3d> out;
  const double stride = double(in.size()) / double(max_points);
  for (size_t i = 0; i < max_points; ++i) out.push_back(in[size_t(i * stride)]);
  return out;
}

cv::Mat normaliseTo8Bit(const cv::Mat& image) {
  if (image.empty()) throw CalibrationError(K::InvalidInput, "normalise: empty image");
  cv::Mat f;
  if (image.channels() != 1) {
    cv::Mat g;
    cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
    g.convertTo(f, CV_32F);
  } else {
    image.convertTo(f, CV_32F);
  }
  std::vector<float> v(f.begin<float>(), f.end<float>());
  v.erase(std::remove_if(v.begin(), v.end(), [](float x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) throw CalibrationError(K::InvalidInput, "normalise: no finite pixel");
  const size_t lo_i = v.size() / 100, hi_i = std::min(v.size() - 1, v.size() * 99 / 100);
  std::nth_element(v.begin(), v.begin() + long(lo_i), v.end());
  const float lo = v[lo_i];
  std::nth_element(v.begin(), v.begin() + long(hi_i), v.end());
  const float hi = v[hi_i];
  cv::Mat out;
  const double scale = hi > lo ? 255.0 / (hi - lo) : 1.0;
  f.convertTo(out, CV_8U, scale, -lo * scale);
  return out;
}

std::optional<ImageBoard> detectBoardInImage(const cv::Mat& image, const Board& board, double margin,
                                             const rc::geometry::CameraModel& camera, const DetectOptions& opt) {
  if (image.empty()) throw CalibrationError(K::InvalidInput, "board in image: empty image");
  cv::Mat gray = image.depth() == CV_8U ? image : normaliseTo8Bit(image);
  const View v = detectCornersAdaptive(gray, board, opt);
  if (!v.found) return std::nullopt;
  ImageBoard out;
  out.corners = v.corners;
  const auto obj = boardPoints(board);
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Vec<double, 5> D(camera.k1, camera.k2, camera.p1, camera.p2, camera.k3);
  cv::Vec3d rvec, tvec;
  if (!cv::solvePnP(obj, v.corners, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE)) return std::nullopt;
  std::vector<cv::Point2f> proj;
  cv::projectPoints(obj, rvec, tvec, K, D, proj);
  double e2 = 0;
  for (size_t i = 0; i < proj.size(); ++i) {
    const cv::Point2f d = proj[i] - v.corners[i];
    e2 += d.dot(d);
  }
  out.pnp_rms_px = std::sqrt(e2 / double(proj.size()));
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R(r, c);
  const Vector3d t(tvec[0], tvec[1], tvec[2]);
  out.T_camera_object = Isometry3d::Identity();
  out.T_camera_object.linear() = Re;
  out.T_camera_object.translation() = t;
  const double gw = (board.inner.width - 1) * board.square, gh = (board.inner.height - 1) * board.square;
  const Vector3d centre = Re * Vector3d(gw / 2, gh / 2, 0) + t;
  const Vector3d bx = Re.col(0);
  Vector3d bz = Re.col(2);
  if (bz.dot(centre) < 0) bz = -bz;  // away from the camera
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = bx;
  T.linear().col(1) = bz.cross(bx);
  T.linear().col(2) = bz;
  T.translation() = centre;
  out.pose.T_sensor_board = T;
  out.pose.width = gw + 2 * margin;
  out.pose.height = gh + 2 * margin;
  return out;
}

rc::geometry::CameraModel cameraModel(const Result& r) {
  rc::geometry::CameraModel m;
  m.width = r.image_size.width;
  m.height = r.image_size.height;
  m.fx = r.fx();
  m.fy = r.fy();
  m.cx = r.cx();
  m.cy = r.cy();
  m.k1 = r.distortion[0];
  m.k2 = r.distortion[1];
  m.p1 = r.distortion[2];
  m.p2 = r.distortion[3];
  m.k3 = r.distortion[4];
  return m;
}

std::vector<JointBoard> jointBoards(const Board& board, const std::vector<ImageBoard>& images,
                                    const std::vector<PlaneConstraint>& planes) {
  if (images.size() != planes.size())
    throw std::invalid_argument("jointBoards: " + std::to_string(images.size()) + " image boards for " +
                                std::to_string(planes.size()) + " laser planes");
  const auto obj = boardPoints(board);
  std::vector<JointBoard> out;
  out.reserve(images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    JointBoard j;
    for (const auto& p : obj) j.object_points.emplace_back(p.x, p.y, p.z);
    for (const auto& c : images[i].corners) j.pixels.emplace_back(c.x, c.y);
    j.T_camera_board = images[i].T_camera_object;
    j.laser_points = planes[i].laser_points;
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace rc::calibration
