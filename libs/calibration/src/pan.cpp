#include <rc/calibration/pan.hpp>

#include "lm.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <rc/geometry/pose.hpp>

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

namespace rc::calibration {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using K = CalibrationError::Kind;

Isometry3d panCameraPose(const Isometry3d& T_pan_camera, double pan_rad) {
  Isometry3d P = Isometry3d::Identity();
  P.linear() = rc::geometry::Rz(pan_rad);
  return P * T_pan_camera;
}

void panAxisInCamera(const Isometry3d& T_pan_camera, Vector3d& axis, Vector3d& point) {
  const Isometry3d T_camera_pan = T_pan_camera.inverse();
  axis = T_camera_pan.linear().col(2);
  const Vector3d o = T_camera_pan.translation();  // a point of the axis (the pan frame's origin)
  point = o - axis * axis.dot(o);                 // nearest to the camera centre (0)
}

namespace {

Isometry3d fromCv(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Isometry3d T = Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R(r, c);
  T.translation() = Vector3d(tvec[0], tvec[1], tvec[2]);
  return T;
}

// The four orderings of a W x H grid that map a board onto itself or its mirror images.
std::vector<cv::Point2f> reorder(const std::vector<cv::Point2f>& c, int W, int H, int mode) {
  std::vector<cv::Point2f> out(c.size());
  for (int r = 0; r < H; ++r)
    for (int k = 0; k < W; ++k) {
      const int rr = (mode & 1) ? H - 1 - r : r, kk = (mode & 2) ? W - 1 - k : k;
      out[size_t(r * W + k)] = c[size_t(rr * W + kk)];
    }
  return out;
}

}  // namespace

PanCalibration calibratePan(const rc::geometry::CameraModel& camera, const Board& board, double margin,
                            const std::vector<PanView>& views, const PanOptions& opt) {
  board.validate();
  try {
    camera.validate();
  } catch (const std::exception& e) {
    throw CalibrationError(K::InvalidInput, std::string("pan calibration: camera model: ") + e.what());
  }
  if (views.size() < 3)
    throw CalibrationError(K::TooFewPoints, "pan calibration needs at least 3 board views, got " +
                                                std::to_string(views.size()));
  std::set<long> angles;
  int placements = 0;
  for (const auto& v : views) {
    if (int(v.corners.size()) != board.inner.area())
      throw CalibrationError(K::InvalidInput, "pan calibration: a view has " + std::to_string(v.corners.size()) +
                                                  " corners, the board has " + std::to_string(board.inner.area()));
    if (v.placement < 0 || !std::isfinite(v.pan_rad))
      throw CalibrationError(K::InvalidInput, "pan calibration: bad placement index or pan angle");
    angles.insert(std::lround(v.pan_rad * 1e4));
    placements = std::max(placements, v.placement + 1);
  }
  if (angles.size() < 2)
    throw CalibrationError(K::Degenerate, "pan calibration: all views share one pan angle; turn the pan table");
  if (!opt.known_boards.empty() && int(opt.known_boards.size()) != placements)
    throw CalibrationError(K::InvalidInput, "pan calibration: " + std::to_string(opt.known_boards.size()) +
                                                " known boards for " + std::to_string(placements) + " placements");
  const auto obj = boardPoints(board);
  const int W = board.inner.width, H = board.inner.height;
  const cv::Matx33d Kc(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const cv::Vec<double, 5> D(camera.k1, camera.k2, camera.p1, camera.p2, camera.k3);
  const Isometry3d X0 = opt.nominal_T_pan_camera;
  auto base_cam = [](const Isometry3d& X, double q) { return panCameraPose(X, q); };

  // Per placement: the reference view (first one), its board pose, and every view's ordering.
  std::vector<int> ref(size_t(placements), -1);
  for (size_t i = 0; i < views.size(); ++i)
    if (ref[size_t(views[i].placement)] < 0) ref[size_t(views[i].placement)] = int(i);
  std::vector<Isometry3d> B0(static_cast<size_t>(placements), Isometry3d::Identity());
  for (int j = 0; j < placements; ++j) {
    if (ref[size_t(j)] < 0)
      throw CalibrationError(K::InvalidInput, "pan calibration: placement " + std::to_string(j) + " has no view");
    const auto& v = views[size_t(ref[size_t(j)])];
    cv::Vec3d rvec, tvec;
    cv::solvePnP(obj, v.corners, Kc, D, rvec, tvec);
    B0[size_t(j)] = base_cam(X0, v.pan_rad) * fromCv(rvec, tvec);
  }
  std::vector<std::vector<cv::Point2f>> corners(views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    const auto& v = views[i];
    const Isometry3d T_cam_board = base_cam(X0, v.pan_rad).inverse() * B0[size_t(v.placement)];
    std::vector<Vector2d> pred;
    for (const auto& p : obj) {
      const auto px = camera.project(T_cam_board * Vector3d(p.x, p.y, p.z));
      pred.push_back(px ? *px : Vector2d(1e9, 1e9));
    }
    double best = 1e300;
    for (int mode = 0; mode < 4; ++mode) {
      const auto c = reorder(v.corners, W, H, mode);
      double e = 0;
      for (size_t k = 0; k < c.size(); ++k) e += (Vector2d(c[k].x, c[k].y) - pred[k]).squaredNorm();
      if (e < best) best = e, corners[i] = c;
    }
  }
  const int nv = int(views.size()), np = int(obj.size());
  auto solve = [&](const Isometry3d& Xs, const std::vector<Isometry3d>& Bs, bool boards_free) {
    auto fill = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
      r.resize(2 * nv * np);
      const Isometry3d X = expPose(x.head<6>()) * Xs;
      int k = 0;
      for (int i = 0; i < nv; ++i) {
        const int j = views[size_t(i)].placement;
        const Isometry3d Bj = boards_free ? expPose(x.segment<6>(6 + 6 * j)) * Bs[size_t(j)] : Bs[size_t(j)];
        const Isometry3d T = base_cam(X, views[size_t(i)].pan_rad).inverse() * Bj;
        for (int p = 0; p < np; ++p) {
          const auto px = camera.project(T * Vector3d(obj[size_t(p)].x, obj[size_t(p)].y, obj[size_t(p)].z));
          const cv::Point2f& c = corners[size_t(i)][size_t(p)];
          r(k++) = px ? (px->x() - c.x) / opt.pixel_sigma : 1e6;
          r(k++) = px ? (px->y() - c.y) / opt.pixel_sigma : 1e6;
        }
      }
    };
    const int n = boards_free ? 6 + 6 * placements : 6;
    const Eigen::VectorXd step = Eigen::VectorXd::Constant(n, 1e-6);
    const auto lm = detail::levenbergMarquardt(fill, Eigen::VectorXd::Zero(n), step, 3.0, opt.max_iterations);
    std::pair<Isometry3d, std::vector<Isometry3d>> out{expPose(lm.x.head<6>()) * Xs, Bs};
    if (boards_free)
      for (int j = 0; j < placements; ++j) out.second[size_t(j)] = expPose(lm.x.segment<6>(6 + 6 * j)) * Bs[size_t(j)];
    Eigen::VectorXd r;
    fill(lm.x, r);
    return std::make_pair(out, opt.pixel_sigma * std::sqrt(r.squaredNorm() / double(nv * np)));
  };
  auto [sol, rms] = solve(X0, B0, true);
  Isometry3d X = sol.first;
  std::vector<Isometry3d> B = sol.second;
  // Gauge: the angle about the axis and the offset along it from the nominal mount.
  {
    const Matrix3d M = X0.linear() * X.linear().transpose();
    const double phi = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
    Isometry3d G = Isometry3d::Identity();
    G.linear() = rc::geometry::Rz(phi);
    G.translation().z() = X0.translation().z() - (G.linear() * X.translation()).z();
    X = G * X;
    for (auto& b : B) b = G * b;
  }
  PanCalibration out;
  if (!opt.known_boards.empty()) {
    const double gw = (W - 1) * board.square, gh = (H - 1) * board.square;
    std::vector<Isometry3d> Bk(static_cast<size_t>(placements), Isometry3d::Identity());
    for (int j = 0; j < placements; ++j) {
      double best = 1e300;
      for (int mode = 0; mode < 4; ++mode) {
        const double sx = (mode & 1) ? -1 : 1, sy = (mode & 2) ? -1 : 1;
        Isometry3d V = Isometry3d::Identity();
        V.linear() = Eigen::Vector3d(sx, sy, sx * sy).asDiagonal();
        V.translation() = V.linear() * Vector3d(-gw / 2, -gh / 2, 0);
        const Isometry3d C = opt.known_boards[size_t(j)].T_sensor_board * V;
        const double e = rotationError(C, B[size_t(j)]);
        if (e < best) best = e, Bk[size_t(j)] = C;
      }
    }
    auto [sol2, rms2] = solve(X, Bk, false);
    X = sol2.first;
    B = Bk;
    rms = rms2;
    out.full_pose = true;
  }
  out.T_pan_camera = X;
  out.T_base_board = B;
  out.rms_px = rms;
  out.views = nv;
  panAxisInCamera(X, out.axis_camera, out.axis_point_camera);
  return out;
}


void PanAxisOptions::validate() const {
  if (!(prior_tilt_sigma_rad >= 0) || !std::isfinite(prior_tilt_sigma_rad))
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.prior_tilt_sigma_rad must be finite and >= 0");
  if (!(prior_shift_sigma_m >= 0) || !std::isfinite(prior_shift_sigma_m))
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.prior_shift_sigma_m must be finite and >= 0");
  for (double q : sigma_pan_rad)
    if (!std::isfinite(q)) throw CalibrationError(K::InvalidInput, "PanAxisOptions.sigma_pan_rad must be finite");
  if (!(outline_sigma_m > 0) || !std::isfinite(outline_sigma_m))
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.outline_sigma_m must be finite and > 0");
  if (!(outline_sigma_rad > 0) || !std::isfinite(outline_sigma_rad))
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.outline_sigma_rad must be finite and > 0");
  if (!T_object_outline.matrix().allFinite())
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.T_object_outline must be finite");
  if (!(pan_reading_sigma_rad >= 0) || !std::isfinite(pan_reading_sigma_rad))
    throw CalibrationError(K::InvalidInput, "PanAxisOptions.pan_reading_sigma_rad must be finite and >= 0");
  for (size_t i = 0; i < outlines.size(); ++i) {
    const auto& o = outlines[i];
    if (!o.valid) continue;
    if (!o.centre_laser.allFinite() || !(std::abs(o.axis_laser.norm() - 1) < 1e-6) ||
        !(std::abs(o.normal_laser.norm() - 1) < 1e-6) || !(std::abs(o.axis_laser.dot(o.normal_laser)) < 1e-6))
      throw CalibrationError(K::InvalidInput, "PanAxisOptions.outlines[" + std::to_string(i) +
                                                  "]: centre must be finite, axis and normal orthogonal unit vectors");
  }
}

PanJointResult refinePanAxisJoint(const rc::geometry::CameraModel& camera, const Isometry3d& T_laser_base0,
                                  const Isometry3d& T_pan_camera0, const std::vector<PanJointView>& views,
                                  const std::vector<std::vector<Eigen::Vector3d>>& laser_points,
                                  const JointOptions& opt) {
  PanAxisOptions o;
  o.joint = opt;
  return refinePanAxisJoint(camera, T_laser_base0, T_pan_camera0, views, laser_points, o);
}

PanJointResult refinePanAxisJoint(const rc::geometry::CameraModel& camera, const Isometry3d& T_laser_base0,
                                  const Isometry3d& T_pan_camera0, const std::vector<PanJointView>& views,
                                  const std::vector<std::vector<Eigen::Vector3d>>& laser_points,
                                  const PanAxisOptions& popt) {
  popt.validate();
  const JointOptions& opt = popt.joint;
  try {
    camera.validate();
  } catch (const std::exception& e) {
    throw CalibrationError(K::InvalidInput, std::string("pan axis refinement: camera model: ") + e.what());
  }
  if (!(opt.corner_sigma_px > 0) || !(opt.plane_sigma_m > 0) || opt.max_iterations < 1)
    throw CalibrationError(K::InvalidInput, "pan axis refinement: sigmas must be > 0 and max_iterations >= 1");
  const int np = int(laser_points.size());
  if (np < 2) throw CalibrationError(K::TooFewPoints, "pan axis refinement: needs >= 2 placements");
  std::vector<std::set<double>> pans(static_cast<size_t>(np));
  std::vector<int> first(static_cast<size_t>(np), -1);
  int m = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    const auto& V = views[v];
    if (V.placement < 0 || V.placement >= np)
      throw CalibrationError(K::InvalidInput, "pan axis refinement: view " + std::to_string(v) + " names placement " +
                                                  std::to_string(V.placement) + " of " + std::to_string(np));
    if (V.object_points.size() != V.pixels.size() || V.object_points.size() < 4)
      throw CalibrationError(K::InvalidInput, "pan axis refinement: view " + std::to_string(v) +
                                                  " needs >= 4 corners, as many as pixels");
    if (!std::isfinite(V.pan_rad) || !V.T_camera_object.matrix().allFinite())
      throw CalibrationError(K::InvalidInput, "pan axis refinement: non-finite pan angle or pose");
    pans[size_t(V.placement)].insert(V.pan_rad);
    if (first[size_t(V.placement)] < 0) first[size_t(V.placement)] = int(v);
    m += 2 * int(V.pixels.size());
  }
  for (int p = 0; p < np; ++p) {
    if (pans[size_t(p)].size() < 2)
      throw CalibrationError(K::TooFewPoints, "pan axis refinement: placement " + std::to_string(p) +
                                                  " needs views at >= 2 pan angles");
    if (laser_points[size_t(p)].empty())
      throw CalibrationError(K::TooFewPoints, "pan axis refinement: placement " + std::to_string(p) + " has no laser points");
    m += int(laser_points[size_t(p)].size());
  }
  if (!popt.outlines.empty() && int(popt.outlines.size()) != np)
    throw CalibrationError(K::InvalidInput, "pan axis refinement: " + std::to_string(popt.outlines.size()) +
                                                " outlines for " + std::to_string(np) + " placements");
  int n_outline = 0;
  for (const auto& o : popt.outlines) n_outline += o.valid ? 3 : 0;
  const int n_prior = (popt.prior_tilt_sigma_rad > 0 ? 2 : 0) + (popt.prior_shift_sigma_m > 0 ? 2 : 0);
  m += n_outline + n_prior;
  auto D = [](const Eigen::Vector4d& c) {
    Isometry3d d = Isometry3d::Identity();
    d.linear() = (Eigen::AngleAxisd(c[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(c[1], Eigen::Vector3d::UnitY())).toRotationMatrix();
    d.translation() = Eigen::Vector3d(c[2], c[3], 0);
    return d;
  };
  auto expP = [](const Eigen::Matrix<double, 6, 1>& xi) {
    Isometry3d T = Isometry3d::Identity();
    const Eigen::Vector3d w = xi.head<3>();
    if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    T.translation() = xi.tail<3>();
    return T;
  };
  auto laserCamera = [&](const Isometry3d& T_laser_base, const Isometry3d& T_pan_camera, double q) {
    return Isometry3d(T_laser_base * panCameraPose(T_pan_camera, q));
  };
  // Initial boards in the laser frame from each placement's first view; a view whose board frame
  // is turned 180 deg about its normal against it (the corners found in the other order) maps its
  // object points through that turn.
  std::vector<Isometry3d> board0(static_cast<size_t>(np));
  for (int p = 0; p < np; ++p) {
    const auto& V = views[size_t(first[size_t(p)])];
    board0[size_t(p)] = laserCamera(T_laser_base0, T_pan_camera0, V.pan_rad) * V.T_camera_object;
  }
  std::vector<Isometry3d> F(views.size(), Isometry3d::Identity());  // object (view) -> object (placement)
  for (size_t v = 0; v < views.size(); ++v) {
    const auto& V = views[v];
    const Isometry3d Tb = laserCamera(T_laser_base0, T_pan_camera0, V.pan_rad) * V.T_camera_object;
    const Isometry3d rel = board0[size_t(V.placement)].inverse() * Tb;  // ~ identity or Rz(pi)
    if (rel.linear()(0, 0) < 0) {
      F[v].linear() = rc::geometry::Rz(M_PI);
      // Centre of the corners: the turn is about the grid's centre.
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (const auto& o : V.object_points) c += o;
      c /= double(V.object_points.size());
      F[v].translation() = c - F[v].linear() * c;
    }
  }
  const int n = 10 + 6 * np;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  auto unpack = [&](const Eigen::VectorXd& x, Isometry3d& T_laser_base, Isometry3d& T_pan_camera) {
    T_laser_base = T_laser_base0 * D(Eigen::Vector4d(x.head<4>()));
    T_pan_camera = expP(Vec6(x.segment<6>(4))) * T_pan_camera0;
  };
  auto boardOf = [&](const Eigen::VectorXd& x, int p) { return Isometry3d(board0[size_t(p)] * expP(Vec6(x.segment<6>(10 + 6 * p)))); };
  int n_px = 0;
  for (const auto& V : views) n_px += 2 * int(V.pixels.size());
  // The residuals' layout: every view's corners (in views' order), every placement's laser
  // points, every valid outline's three, the priors. Offsets per block, so that a change of one
  // board's pose recomputes only its placement's residuals (the Jacobian's columns of the boards,
  // 6 per placement, are most of the work).
  std::vector<int> view_off(views.size()), plane_off(static_cast<size_t>(np)), outline_off(static_cast<size_t>(np), -1);
  std::vector<std::vector<int>> views_of(static_cast<size_t>(np));
  {
    int k = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      view_off[v] = k;
      k += 2 * int(views[v].pixels.size());
      views_of[size_t(views[v].placement)].push_back(int(v));
    }
    for (int p = 0; p < np; ++p) {
      plane_off[size_t(p)] = k;
      k += int(laser_points[size_t(p)].size());
    }
    for (int p = 0; p < int(popt.outlines.size()); ++p)
      if (popt.outlines[size_t(p)].valid) outline_off[size_t(p)] = k, k += 3;
  }
  auto viewResiduals = [&](const Eigen::VectorXd& x, const Isometry3d& Tlb, const Isometry3d& Tpc, size_t v, Eigen::VectorXd& r) {
    const auto& V = views[v];
    const Isometry3d T_board_obj = boardOf(x, V.placement) * F[v];
    const Isometry3d T_cam_obj = laserCamera(Tlb, Tpc, V.pan_rad).inverse() * T_board_obj;
    const int k0 = view_off[v];
    int k = k0;
    for (size_t i = 0; i < V.pixels.size(); ++i) {
      const auto px = camera.project(T_cam_obj * V.object_points[i]);
      r(k++) = px ? (px->x() - V.pixels[i].x()) / opt.corner_sigma_px : 1e6;
      r(k++) = px ? (px->y() - V.pixels[i].y()) / opt.corner_sigma_px : 1e6;
    }
    if (popt.pan_reading_sigma_rad > 0) {
      // The reading's own error e (one per view, shared by its corners; prior N(0, s^2)),
      // marginalised: the corners' covariance is sc^2 I + s^2 j j^T, j their image motion per
      // radian of pan; the residuals are whitened by its inverse square root,
      // (I - (1 - 1/sqrt(1 + s^2 |j|^2 / sc^2)) jh jh^T) / sc (r above is already / sc).
      const double h = 1e-5;
      const Isometry3d Tp = laserCamera(Tlb, Tpc, V.pan_rad + h).inverse() * T_board_obj;
      const Isometry3d Tm = laserCamera(Tlb, Tpc, V.pan_rad - h).inverse() * T_board_obj;
      Eigen::VectorXd j(2 * V.pixels.size());
      for (size_t i = 0; i < V.pixels.size(); ++i) {
        const auto pp = camera.project(Tp * V.object_points[i]), pm = camera.project(Tm * V.object_points[i]);
        const Eigen::Vector2d d = (pp && pm) ? Eigen::Vector2d((*pp - *pm) / (2 * h)) : Eigen::Vector2d::Zero();
        j(2 * long(i)) = d.x(), j(2 * long(i) + 1) = d.y();
      }
      const double jn = j.norm();
      if (jn > 0) {
        const Eigen::VectorXd jh = j / jn;
        const double kappa = std::pow(popt.pan_reading_sigma_rad * jn / opt.corner_sigma_px, 2);
        auto seg = r.segment(k0, k - k0);
        seg -= (1 - 1 / std::sqrt(1 + kappa)) * jh.dot(seg) * jh;
      }
    }
  };
  auto placementResiduals = [&](const Eigen::VectorXd& x, int p, Eigen::VectorXd& r) {
    const Isometry3d Tb = boardOf(x, p);
    const Eigen::Vector3d nrm = Tb.linear().col(2);
    const double d = nrm.dot(Tb.translation());
    int k = plane_off[size_t(p)];
    for (const auto& q : laser_points[size_t(p)]) {
      const double orth = nrm.dot(q) - d;
      // JointOptions::range_residuals: the range error along the laser's ray (from the laser
      // frame's origin), as refineExtrinsicsJoint: orthogonal distances tilt each board towards
      // the rays at oblique incidence (docs/calibration.md).
      double c = 1;
      if (opt.range_residuals && q.norm() > 0) {
        c = nrm.dot(q) / q.norm();
        if (std::abs(c) < 0.1) c = c < 0 ? -0.1 : 0.1;
      }
      r(k++) = orth / c / opt.plane_sigma_m;
    }
    // The laser's outline: the board's centre in the outline's plane, and its width direction
    // about the outline's normal (modulo pi: the rectangle is symmetric).
    if (outline_off[size_t(p)] >= 0) {
      k = outline_off[size_t(p)];
      const auto& o = popt.outlines[size_t(p)];
      const Isometry3d To = Tb * popt.T_object_outline;
      const Eigen::Vector3d ey = o.normal_laser.cross(o.axis_laser);
      const Eigen::Vector3d dc = To.translation() - o.centre_laser;
      r(k++) = dc.dot(o.axis_laser) / popt.outline_sigma_m;
      r(k++) = dc.dot(ey) / popt.outline_sigma_m;
      const Eigen::Vector3d bx = To.linear().col(0);
      double ang = std::atan2(bx.dot(ey), bx.dot(o.axis_laser));
      if (ang > M_PI / 2) ang -= M_PI;
      if (ang < -M_PI / 2) ang += M_PI;
      r(k++) = ang / popt.outline_sigma_rad;
    }
  };
  auto fullResiduals = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
    r.resize(m);
    Isometry3d Tlb, Tpc;
    unpack(x, Tlb, Tpc);
    for (size_t v = 0; v < views.size(); ++v) viewResiduals(x, Tlb, Tpc, v, r);
    for (int p = 0; p < np; ++p) placementResiduals(x, p, r);
    int k = m - n_prior;
    if (popt.prior_tilt_sigma_rad > 0)
      for (int i = 0; i < 2; ++i) r(k++) = x[i] / popt.prior_tilt_sigma_rad;
    if (popt.prior_shift_sigma_m > 0)
      for (int i = 2; i < 4; ++i) r(k++) = x[i] / popt.prior_shift_sigma_m;
  };
  // The last point evaluated in full that was not a one-parameter step from the one before (the
  // Jacobian's base point): a step in one board's pose from it recomputes that placement alone.
  Eigen::VectorXd x_cache, r_cache;
  auto fill = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
    if (x_cache.size() == x.size()) {
      int changed = 0, last = -1;
      for (int j = 0; j < n; ++j)
        if (x[j] != x_cache[j]) ++changed, last = j;
      if (changed == 0) {
        r = r_cache;
        return;
      }
      if (changed == 1 && last >= 10) {
        const int p = (last - 10) / 6;
        r = r_cache;
        Isometry3d Tlb, Tpc;
        unpack(x, Tlb, Tpc);
        for (int v : views_of[size_t(p)]) viewResiduals(x, Tlb, Tpc, size_t(v), r);
        placementResiduals(x, p, r);
        return;
      }
      fullResiduals(x, r);
      if (changed > 1) x_cache = x, r_cache = r;
      return;
    }
    fullResiduals(x, r);
    x_cache = x, r_cache = r;
  };
  const Eigen::VectorXd step = Eigen::VectorXd::Constant(n, 1e-6);
  const auto lm = detail::levenbergMarquardt(fill, Eigen::VectorXd::Zero(n), step, opt.huber, opt.max_iterations);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(lm.JtJ);
  if (!(es.eigenvalues()(0) > 1e-12 * es.eigenvalues()(n - 1)))
    throw CalibrationError(K::Degenerate, "pan axis refinement: the data do not constrain every parameter "
                                          "(boards all parallel, or one pan angle per placement?)");
  PanJointResult out;
  unpack(lm.x, out.T_laser_base, out.T_pan_camera);
  out.base_correction = lm.x.head<4>();
  for (int p = 0; p < np; ++p) out.T_laser_board.push_back(boardOf(lm.x, p));
  Eigen::VectorXd r;
  fill(lm.x, r);
  double spx = 0, spl = 0;
  for (int i = 0; i < n_px; ++i) spx += std::pow(r(i) * opt.corner_sigma_px, 2);
  const int n_plane = m - n_prior - n_outline - n_px;
  for (int i = n_px; i < n_px + n_plane; ++i) spl += std::pow(r(i) * opt.plane_sigma_m, 2);
  out.rms_px = std::sqrt(spx / std::max(1, n_px / 2));
  if (popt.pan_reading_sigma_rad > 0) {
    // Each view's reading error, its posterior mean e = -s^2 j^T d / (sc^2 + s^2 |j|^2) from its raw
    // corner residuals d (predicted - detected, px); rms_px: the corners' residual with it applied.
    Isometry3d Tlb, Tpc;
    unpack(lm.x, Tlb, Tpc);
    const double s2 = std::pow(popt.pan_reading_sigma_rad, 2), c2 = std::pow(opt.corner_sigma_px, 2);
    double sc = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      const auto& V = views[v];
      const Isometry3d T_board_obj = boardOf(lm.x, V.placement) * F[v];
      auto res = [&](double dq) {
        const Isometry3d T = laserCamera(Tlb, Tpc, V.pan_rad + dq).inverse() * T_board_obj;
        Eigen::VectorXd d(2 * V.pixels.size());
        for (size_t i = 0; i < V.pixels.size(); ++i) {
          const auto px = camera.project(T * V.object_points[i]);
          const Eigen::Vector2d e = px ? Eigen::Vector2d(*px - V.pixels[i]) : Eigen::Vector2d::Zero();
          d(2 * long(i)) = e.x(), d(2 * long(i) + 1) = e.y();
        }
        return d;
      };
      const double h = 1e-5;
      const Eigen::VectorXd d = res(0), j = (res(h) - res(-h)) / (2 * h);
      const double e = -s2 * j.dot(d) / (c2 + s2 * j.squaredNorm());
      out.pan_error_rad.push_back(e);
      sc += (d + j * e).squaredNorm();
    }
    out.rms_px = std::sqrt(sc / std::max(1, n_px / 2));
  }
  out.rms_plane_m = std::sqrt(spl / std::max(1, n_plane));
  {
    double so = 0, sa = 0;
    const int no = n_outline / 3;
    for (int i = 0; i < no; ++i) {
      const int b = n_px + n_plane + 3 * i;
      so += std::pow(r(b) * popt.outline_sigma_m, 2) + std::pow(r(b + 1) * popt.outline_sigma_m, 2);
      sa += std::pow(r(b + 2) * popt.outline_sigma_rad, 2);
    }
    out.outlines = no;
    out.rms_outline_m = no > 0 ? std::sqrt(so / (2.0 * no)) : 0;
    out.rms_outline_rad = no > 0 ? std::sqrt(sa / no) : 0;
  }
  out.iterations = lm.iterations;
  // The camera pose's 1 sigma: the covariance of (c, T_pan_camera) (the boards marginalised: the
  // block of the full inverse), pushed through the camera pose at each pan angle (numerically).
  {
    const Eigen::MatrixXd cov = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
    const Eigen::MatrixXd C = cov.topLeftCorner(10, 10);
    out.covariance = C;
    out.reduced_chi2 = r.squaredNorm() / double(std::max(1, m - n));
    std::vector<double> qs = popt.sigma_pan_rad;
    for (const auto& V : views) qs.push_back(V.pan_rad);
    std::sort(qs.begin(), qs.end());
    qs.erase(std::unique(qs.begin(), qs.end()), qs.end());
    for (double q : qs) {
      Isometry3d Tlb, Tpc;
      unpack(lm.x, Tlb, Tpc);
      const Isometry3d T0 = laserCamera(Tlb, Tpc, q);
      Eigen::Matrix<double, 6, 10> Jc;
      for (int j = 0; j < 10; ++j) {
        Eigen::VectorXd xp = lm.x;
        const double h = 1e-6;
        xp[j] += h;
        unpack(xp, Tlb, Tpc);
        const Isometry3d T1 = laserCamera(Tlb, Tpc, q);
        const Eigen::AngleAxisd dR(T0.linear().transpose() * T1.linear());
        Jc.block<3, 1>(0, j) = dR.axis() * dR.angle() / h;
        Jc.block<3, 1>(3, j) = (T1.translation() - T0.translation()) / h;
      }
      const Eigen::Matrix<double, 6, 6> S = Jc * C * Jc.transpose();
      out.camera_sigma_rad = std::max(out.camera_sigma_rad, std::sqrt(S.topLeftCorner<3, 3>().trace()));
      out.camera_sigma_m = std::max(out.camera_sigma_m, std::sqrt(S.bottomRightCorner<3, 3>().trace()));
    }
  }
  return out;
}

void perturbPanMount(const PanJointResult& fit, const Eigen::Matrix<double, 10, 1>& delta, Isometry3d& T_laser_base,
                     Isometry3d& T_pan_camera) {
  Isometry3d d = Isometry3d::Identity();
  d.linear() = (Eigen::AngleAxisd(delta[0], Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(delta[1], Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  d.translation() = Eigen::Vector3d(delta[2], delta[3], 0);
  T_laser_base = fit.T_laser_base * d;
  Isometry3d e = Isometry3d::Identity();
  const Eigen::Vector3d w = delta.segment<3>(4);
  if (w.norm() > 0) e.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  e.translation() = delta.segment<3>(7);
  T_pan_camera = e * fit.T_pan_camera;
}

}  // namespace rc::calibration
