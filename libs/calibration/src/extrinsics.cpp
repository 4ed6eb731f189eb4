#include <rc/calibration/extrinsics.hpp>

#include "lm.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace rc::calibration {

using rc::geometry::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

const char* kindName(CalibrationError::Kind kind) {
  switch (kind) {
    case CalibrationError::Kind::TooFewPoints: return "too few points";
    case CalibrationError::Kind::Degenerate: return "degenerate";
    case CalibrationError::Kind::InvalidInput: return "invalid input";
    case CalibrationError::Kind::NotFound: return "not found";
  }
  return "?";
}

namespace {

using K = CalibrationError::Kind;

Matrix3d nearestRotation(const Matrix3d& M) {
  Eigen::JacobiSVD<Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d D = Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  return svd.matrixU() * D * svd.matrixV().transpose();
}


// Ratio of the smallest to the largest spread of a point set (0 = coplanar, collinear).
double planarity(const std::vector<Vector3d>& P, Vector3d* mean_out = nullptr) {
  Vector3d mean = Vector3d::Zero();
  for (const auto& p : P) mean += p;
  mean /= double(P.size());
  Matrix3d C = Matrix3d::Zero();
  for (const auto& p : P) C += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(C);
  if (mean_out) *mean_out = mean;
  const double lmax = es.eigenvalues()(2);
  if (!(lmax > 0)) return 0;
  return std::sqrt(std::max(es.eigenvalues()(0), 0.0) / lmax);
}

// The plane residual of a laser point q (laser frame, its ray from the laser frame's origin),
// metres. along_ray: the range error, the measured range minus the range at which the ray meets
// the plane n.X = d (camera frame); the laser's noise is along its rays, so this is the
// maximum-likelihood residual. The orthogonal distance (along_ray false) equals the range error
// times the cosine of the incidence, and fitting orientations with it is biased towards the
// rays' direction by ~sigma^2 sin(a) cos(a) / (board extent)^2: 0.3-0.6 deg for a 0.3 m board
// and 10 mm of noise at 30-60 deg of incidence.
inline double planeResidual(const Isometry3d& T, const Vector3d& q, const Vector3d& n, double d, bool along_ray) {
  const Vector3d p = T * q;
  const double orth = n.dot(p) - d;
  if (!along_ray) return orth;
  const double range = q.norm();
  if (!(range > 0)) return orth;
  const double c = n.dot(T.linear() * q) / range;  // cos of the incidence, signed
  // Grazing rays: cap the gain so that a residual never explodes.
  const double cmin = 0.1;
  const double cc = std::abs(c) < cmin ? (c < 0 ? -cmin : cmin) : c;
  return orth / cc;
}

}  // namespace

Isometry3d expPose(const Eigen::Matrix<double, 6, 1>& xi) {
  const Vector3d w = xi.head<3>();
  const double a = w.norm();
  Isometry3d T = Isometry3d::Identity();
  T.linear() = a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Matrix3d::Identity();
  T.translation() = xi.tail<3>();
  return T;
}

double translationError(const Isometry3d& e, const Isometry3d& t) {
  return (e.translation() - t.translation()).norm();
}

double rotationError(const Isometry3d& e, const Isometry3d& t) {
  const Eigen::AngleAxisd aa(Matrix3d(e.linear() * t.linear().transpose()));
  return std::abs(aa.angle());
}

LinearExtrinsics linearExtrinsics(const std::vector<Vector3d>& points, const std::vector<Vector2d>& pixels,
                                  double cx, double cy) {
  if (points.size() != pixels.size())
    throw CalibrationError(K::InvalidInput, "linear extrinsics: " + std::to_string(points.size()) +
                                                " points but " + std::to_string(pixels.size()) + " pixels");
  const int n = static_cast<int>(points.size());
  if (n < 7)
    throw CalibrationError(K::TooFewPoints, "linear extrinsics needs at least 7 non-coplanar 3D-2D "
                                            "correspondences, got " + std::to_string(n));
  for (int i = 0; i < n; ++i)
    if (!points[i].allFinite() || !pixels[i].allFinite())
      throw CalibrationError(K::InvalidInput, "linear extrinsics: correspondence " + std::to_string(i) +
                                                  " is not finite");
  if (!std::isfinite(cx) || !std::isfinite(cy))
    throw CalibrationError(K::InvalidInput, "linear extrinsics: principal point is not finite");
  Vector3d mean;
  const double flat = planarity(points, &mean);
  if (flat < 1e-6)
    throw CalibrationError(K::Degenerate, "linear extrinsics: the 3D points are coplanar (thickness/extent " +
                                              std::to_string(flat) + "); use boards in at least two "
                                              "different planes");
  // Conditioning: centre and scale the 3D points, scale the image coordinates.
  double s3 = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    s3 += (points[i] - mean).squaredNorm();
    s2 += (pixels[i] - Vector2d(cx, cy)).squaredNorm();
  }
  s3 = std::sqrt(s3 / n);
  s2 = std::sqrt(s2 / n);
  if (!(s3 > 0) || !(s2 > 0))
    throw CalibrationError(K::Degenerate, "linear extrinsics: all points or all pixels coincide");
  Eigen::MatrixXd A(n, 8);
  std::vector<Vector3d> Q(n);
  std::vector<Vector2d> q(n);
  for (int i = 0; i < n; ++i) {
    Q[i] = (points[i] - mean) / s3;
    q[i] = (pixels[i] - Vector2d(cx, cy)) / s2;
    const double x = q[i].x(), y = q[i].y();
    A.row(i) << y * Q[i].x(), y * Q[i].y(), y * Q[i].z(), y, -x * Q[i].x(), -x * Q[i].y(), -x * Q[i].z(), -x;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  const double ratio = sv.size() > 7 ? sv(7) / std::max(sv(6), 1e-300) : 0.0;
  if (sv(6) < 1e-9 * sv(0))
    throw CalibrationError(K::Degenerate, "linear extrinsics: the system A v = 0 has more than one solution "
                                          "(points coplanar with the camera centre or on a line?)");
  Eigen::Matrix<double, 8, 1> v = svd.matrixV().col(7);
  // Back to unscaled points: the rotation parts were multiplied by s3.
  Vector3d ar1 = v.segment<3>(0), r2 = v.segment<3>(4);
  double aTx = v(3) * s3, Ty = v(7) * s3;  // v(3), v(7) relative to the rotation parts scaled by s3
  // v = g [a r1 s3, a Tx, r2 s3, Ty]: divide the rotation parts by s3 -> g [a r1, a Tx / s3 ...].
  // Equivalently scale everything so that |r2| = 1.
  const double g = r2.norm();
  if (!(g > 0)) throw CalibrationError(K::Degenerate, "linear extrinsics: degenerate solution (r2 = 0)");
  ar1 /= g;
  r2 /= g;
  aTx /= g;
  Ty /= g;
  const double a = ar1.norm();
  Vector3d r1 = ar1 / a;
  double Tx = aTx / a;
  // Sign: a point's camera x and y must have the signs of its image x and y (Z > 0, f > 0).
  double votes = 0;
  for (int i = 0; i < n; ++i) {
    const Vector3d P = points[i] - mean;
    votes += q[i].x() * (r1.dot(P) + Tx) + q[i].y() * (r2.dot(P) + Ty);
  }
  if (votes < 0) {
    r1 = -r1;
    r2 = -r2;
    Tx = -Tx;
    Ty = -Ty;
  }
  Matrix3d R;
  R.row(0) = r1.transpose();
  R.row(1) = r2.transpose();
  R.row(2) = r1.cross(r2).normalized().transpose();
  R = nearestRotation(R);
  // Tx, Ty belong to the rotation before orthonormalisation; keep them (they are small changes).
  // Least squares for fx and Tz: fx X - x Tz = x Z' and (fx/a) Y - y Tz = y Z', Z' = r3.P.
  Eigen::MatrixXd M(2 * n, 2);
  Eigen::VectorXd b(2 * n);
  for (int i = 0; i < n; ++i) {
    const Vector3d P = points[i] - mean;
    const double X = R.row(0).dot(P) + Tx, Y = R.row(1).dot(P) + Ty, Z = R.row(2).dot(P);
    const Vector2d px = pixels[i] - Vector2d(cx, cy);
    M.row(2 * i) << X, -px.x();
    b(2 * i) = px.x() * Z;
    M.row(2 * i + 1) << Y / a, -px.y();
    b(2 * i + 1) = px.y() * Z;
  }
  const Eigen::Vector2d sol = M.colPivHouseholderQr().solve(b);
  const double fx = sol(0), Tz = sol(1);
  if (!(fx > 0) || !std::isfinite(Tz))
    throw CalibrationError(K::Degenerate, "linear extrinsics: no solution with the points in front of the "
                                          "camera (fx = " + std::to_string(fx) + ")");
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  // Camera = R (P - mean) + [Tx, Ty, Tz]  =>  translation = [Tx Ty Tz] - R mean.
  T.translation() = Vector3d(Tx, Ty, Tz) - R * mean;
  LinearExtrinsics out;
  out.T_camera_laser = T;
  out.fx = fx;
  out.fy = fx / a;
  out.singular_ratio = ratio;
  double e2 = 0;
  int behind = 0;
  for (int i = 0; i < n; ++i) {
    const Vector3d c = T * points[i];
    if (!(c.z() > 0)) {
      ++behind;
      continue;
    }
    const Vector2d p(out.fx * c.x() / c.z() + cx, out.fy * c.y() / c.z() + cy);
    e2 += (p - pixels[i]).squaredNorm();
  }
  if (behind > 0)
    throw CalibrationError(K::Degenerate, "linear extrinsics: " + std::to_string(behind) +
                                              " points end up behind the camera (inconsistent input)");
  out.rms_px = std::sqrt(e2 / n);
  return out;
}

RefineResult refineExtrinsics(const rc::geometry::CameraModel& camera, const Isometry3d& initial,
                              const std::vector<Vector3d>& points, const std::vector<Vector2d>& pixels,
                              const std::vector<PlaneConstraint>& planes, const RefineOptions& opt) {
  if (points.size() != pixels.size())
    throw CalibrationError(K::InvalidInput, "refine extrinsics: " + std::to_string(points.size()) +
                                                " points but " + std::to_string(pixels.size()) + " pixels");
  try {
    camera.validate();
  } catch (const std::exception& e) {
    throw CalibrationError(K::InvalidInput, std::string("refine extrinsics: camera model: ") + e.what());
  }
  if (!(opt.pixel_sigma > 0) || !(opt.plane_sigma_m > 0) || opt.max_iterations < 1)
    throw CalibrationError(K::InvalidInput, "refine extrinsics: sigmas must be > 0 and max_iterations >= 1");
  const bool use_c = opt.use_correspondences && !points.empty();
  size_t plane_points = 0;
  if (opt.use_planes)
    for (const auto& p : planes) plane_points += p.laser_points.size();
  const bool use_p = opt.use_planes && plane_points > 0;
  if (!use_c && !use_p)
    throw CalibrationError(K::TooFewPoints, "refine extrinsics: no correspondences and no plane points");
  if (!use_c && planes.size() < 3)
    throw CalibrationError(K::TooFewPoints, "refine extrinsics: planes alone need at least 3 boards, got " +
                                                std::to_string(planes.size()));
  const int nc = use_c ? int(points.size()) : 0;
  const int m = 2 * nc + int(use_p ? plane_points : 0);
  if (m < 6) throw CalibrationError(K::TooFewPoints, "refine extrinsics: fewer than 6 residuals");
  const Isometry3d T0 = initial;
  // A point behind the camera gets a large constant residual (keeps the cost continuous enough).
  auto fill = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
    r.resize(m);
    const Isometry3d T = expPose(x) * T0;
    int k = 0;
    for (int i = 0; i < nc; ++i) {
      const Vector3d c = T * points[i];
      const auto p = camera.project(c);
      if (p) {
        r(k++) = (p->x() - pixels[i].x()) / opt.pixel_sigma;
        r(k++) = (p->y() - pixels[i].y()) / opt.pixel_sigma;
      } else {
        r(k++) = 1e6;
        r(k++) = 1e6;
      }
    }
    if (use_p)
      for (const auto& pl : planes)
        for (const auto& q : pl.laser_points)
          r(k++) = planeResidual(T, q, pl.normal_camera, pl.d_camera, opt.range_residuals) / opt.plane_sigma_m;
  };
  Eigen::VectorXd step(6);
  step << 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6;
  const auto lm = detail::levenbergMarquardt(fill, Eigen::VectorXd::Zero(6), step, opt.huber, opt.max_iterations);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(lm.JtJ);
  if (!(es.eigenvalues()(0) > 1e-10 * es.eigenvalues()(5)))
    throw CalibrationError(K::Degenerate, "refine extrinsics: the data do not constrain all six degrees of "
                                          "freedom (parallel boards?)");
  RefineResult out;
  out.T_camera_laser = expPose(lm.x) * T0;
  out.iterations = lm.iterations;
  out.converged = lm.converged;
  out.covariance = lm.JtJ.inverse();
  double e2 = 0, p2 = 0;
  for (int i = 0; i < nc; ++i) {
    const auto p = camera.project(out.T_camera_laser * points[i]);
    e2 += p ? (*p - pixels[i]).squaredNorm() : 1e12;
  }
  if (use_p)
    for (const auto& pl : planes)
      for (const auto& q : pl.laser_points) {
        const double d = planeResidual(out.T_camera_laser, q, pl.normal_camera, pl.d_camera, opt.range_residuals);
        p2 += d * d;
      }
  out.rms_px = nc ? std::sqrt(e2 / nc) : 0;
  out.rms_plane_m = use_p ? std::sqrt(p2 / double(plane_points)) : 0;
  return out;
}

JointResult refineExtrinsicsJoint(const rc::geometry::CameraModel& camera, const Isometry3d& initial,
                                  const std::vector<JointBoard>& boards, const JointOptions& opt) {
  try {
    camera.validate();
  } catch (const std::exception& e) {
    throw CalibrationError(K::InvalidInput, std::string("joint refinement: camera model: ") + e.what());
  }
  if (!(opt.corner_sigma_px > 0) || !(opt.plane_sigma_m > 0) || opt.max_iterations < 1)
    throw CalibrationError(K::InvalidInput, "joint refinement: sigmas must be > 0 and max_iterations >= 1");
  const int nb = int(boards.size());
  if (nb < 3)
    throw CalibrationError(K::TooFewPoints, "joint refinement: needs at least 3 boards, got " + std::to_string(nb));
  int m = 0;
  for (int b = 0; b < nb; ++b) {
    const auto& B = boards[size_t(b)];
    if (B.object_points.size() != B.pixels.size())
      throw CalibrationError(K::InvalidInput, "joint refinement: board " + std::to_string(b) + " has " +
                                                  std::to_string(B.object_points.size()) + " corners but " +
                                                  std::to_string(B.pixels.size()) + " pixels");
    if (B.object_points.size() < 4 || B.laser_points.empty())
      throw CalibrationError(K::TooFewPoints, "joint refinement: board " + std::to_string(b) +
                                                  " needs >= 4 corners and some laser points");
    for (const auto& p : B.object_points)
      if (!p.allFinite()) throw CalibrationError(K::InvalidInput, "joint refinement: non-finite corner");
    for (const auto& p : B.pixels)
      if (!p.allFinite()) throw CalibrationError(K::InvalidInput, "joint refinement: non-finite pixel");
    for (const auto& p : B.laser_points)
      if (!p.allFinite()) throw CalibrationError(K::InvalidInput, "joint refinement: non-finite laser point");
    if (!B.T_camera_board.matrix().allFinite())
      throw CalibrationError(K::InvalidInput, "joint refinement: non-finite board pose");
    m += 2 * int(B.pixels.size()) + int(B.laser_points.size());
  }
  // Planes must not all be parallel.
  double max_angle = 0;
  for (int i = 0; i < nb; ++i)
    for (int j = i + 1; j < nb; ++j) {
      const double c = std::abs(boards[size_t(i)].T_camera_board.linear().col(2).dot(
          boards[size_t(j)].T_camera_board.linear().col(2)));
      max_angle = std::max(max_angle, std::acos(std::min(1.0, c)));
    }
  if (max_angle < 5.0 * M_PI / 180)
    throw CalibrationError(K::Degenerate, "joint refinement: all boards are (nearly) parallel");
  const int n_focal = opt.estimate_focal ? 1 : 0, n_pp = opt.estimate_principal_point ? 2 : 0;
  const int n = 6 + 6 * nb + n_focal + n_pp;
  const int i_focal = 6 + 6 * nb, i_pp = i_focal + n_focal;
  auto cameraOf = [&](const Eigen::VectorXd& x) {
    rc::geometry::CameraModel c = camera;
    if (n_focal) {
      const double s = std::exp(x(i_focal));
      c.fx *= s;
      c.fy *= s;
    }
    if (n_pp) c.cx += x(i_pp), c.cy += x(i_pp + 1);
    return c;
  };
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  auto boardPose = [&](const Eigen::VectorXd& x, int b) {
    return Isometry3d(expPose(Vec6(x.segment<6>(6 + 6 * b))) * boards[size_t(b)].T_camera_board);
  };
  auto fill = [&](const Eigen::VectorXd& x, Eigen::VectorXd& r) {
    r.resize(m);
    const Isometry3d T = expPose(Vec6(x.head<6>())) * initial;
    const auto cam = cameraOf(x);
    int k = 0;
    for (int b = 0; b < nb; ++b) {
      const auto& B = boards[size_t(b)];
      const Isometry3d Tb = boardPose(x, b);
      for (size_t i = 0; i < B.pixels.size(); ++i) {
        const auto p = cam.project(Tb * B.object_points[i]);
        if (p) {
          r(k++) = (p->x() - B.pixels[i].x()) / opt.corner_sigma_px;
          r(k++) = (p->y() - B.pixels[i].y()) / opt.corner_sigma_px;
        } else {
          r(k++) = 1e6;
          r(k++) = 1e6;
        }
      }
      const Vector3d nrm = Tb.linear().col(2);
      const double d = nrm.dot(Tb.translation());
      for (const auto& q : B.laser_points) r(k++) = planeResidual(T, q, nrm, d, opt.range_residuals) / opt.plane_sigma_m;
    }
  };
  Eigen::VectorXd step = Eigen::VectorXd::Constant(n, 1e-6);
  const auto lm = detail::levenbergMarquardt(fill, Eigen::VectorXd::Zero(n), step, opt.huber, opt.max_iterations);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(lm.JtJ);
  if (!(es.eigenvalues()(0) > 1e-12 * es.eigenvalues()(n - 1)))
    throw CalibrationError(K::Degenerate, "joint refinement: the data do not constrain every parameter "
                                          "(parallel boards, or the focal length with boards all at one distance?)");
  JointResult out;
  out.T_camera_laser = expPose(Vec6(lm.x.head<6>())) * initial;
  out.camera = cameraOf(lm.x);
  for (int b = 0; b < nb; ++b) out.T_camera_board.push_back(boardPose(lm.x, b));
  out.iterations = lm.iterations;
  out.converged = lm.converged;
  const Eigen::MatrixXd cov = lm.JtJ.inverse();
  out.covariance = cov.topLeftCorner<6, 6>();
  double e2 = 0, p2 = 0;
  size_t nc = 0, np = 0;
  for (int b = 0; b < nb; ++b) {
    const auto& B = boards[size_t(b)];
    const Isometry3d& Tb = out.T_camera_board[size_t(b)];
    for (size_t i = 0; i < B.pixels.size(); ++i) {
      const auto p = out.camera.project(Tb * B.object_points[i]);
      e2 += p ? (*p - B.pixels[i]).squaredNorm() : 1e12;
    }
    const Vector3d nrm = Tb.linear().col(2);
    const double d = nrm.dot(Tb.translation());
    for (const auto& q : B.laser_points) {
      const double e = planeResidual(out.T_camera_laser, q, nrm, d, opt.range_residuals);
      p2 += e * e;
    }
    nc += B.pixels.size();
    np += B.laser_points.size();
  }
  out.rms_px = std::sqrt(e2 / double(nc));
  out.rms_plane_m = std::sqrt(p2 / double(np));
  return out;
}

std::array<Vector3d, 4> BoardPose::corners() const {
  const double a = width / 2, b = height / 2;
  return {T_sensor_board * Vector3d(-a, -b, 0), T_sensor_board * Vector3d(a, -b, 0),
          T_sensor_board * Vector3d(a, b, 0), T_sensor_board * Vector3d(-a, b, 0)};
}

Isometry3d rigidFit(const std::vector<Vector3d>& A, const std::vector<Vector3d>& B) {
  if (A.size() != B.size() || A.size() < 3)
    throw CalibrationError(K::TooFewPoints, "rigid fit needs >= 3 point pairs");
  Vector3d ma = Vector3d::Zero(), mb = Vector3d::Zero();
  for (size_t i = 0; i < A.size(); ++i) ma += A[i], mb += B[i];
  ma /= double(A.size());
  mb /= double(B.size());
  Matrix3d H = Matrix3d::Zero();
  for (size_t i = 0; i < A.size(); ++i) H += (B[i] - mb) * (A[i] - ma).transpose();
  Isometry3d T = Isometry3d::Identity();
  T.linear() = nearestRotation(H);
  T.translation() = mb - T.linear() * ma;
  return T;
}

BoardMatch matchBoards(const std::vector<BoardPose>& laser, const std::vector<BoardPose>& cam) {
  if (laser.size() != cam.size())
    throw CalibrationError(K::InvalidInput, "match boards: " + std::to_string(laser.size()) + " laser boards but " +
                                                std::to_string(cam.size()) + " camera boards");
  const size_t n = laser.size();
  if (n < 2) throw CalibrationError(K::TooFewPoints, "match boards: needs at least 2 board poses, got " + std::to_string(n));
  // Normals must not all be parallel.
  double max_angle = 0;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double c = std::abs(cam[i].T_sensor_board.linear().col(2).dot(cam[j].T_sensor_board.linear().col(2)));
      max_angle = std::max(max_angle, std::acos(std::min(1.0, c)));
    }
  if (max_angle < 5.0 * M_PI / 180)
    throw CalibrationError(K::Degenerate, "match boards: all boards are (nearly) parallel; tilt the board "
                                          "differently between poses (>= 5 deg)");
  auto corners = [&](size_t i, bool flip) {
    auto c = laser[i].corners();
    if (flip) std::swap(c[0], c[2]), std::swap(c[1], c[3]);
    return c;
  };
  BoardMatch best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int f0 = 0; f0 < 2; ++f0) {
    const auto l0 = corners(0, f0 == 1);
    const auto c0 = cam[0].corners();
    Isometry3d T = rigidFit({l0.begin(), l0.end()}, {c0.begin(), c0.end()});
    std::vector<bool> flips(n, false);
    flips[0] = f0 == 1;
    for (int round = 0; round < 3; ++round) {
      for (size_t i = (round == 0 ? 1 : 0); i < n; ++i) {
        if (round == 0 && i == 0) continue;
        double cost[2];
        for (int f = 0; f < 2; ++f) {
          const auto l = corners(i, f == 1);
          const auto c = cam[i].corners();
          cost[f] = 0;
          for (int k = 0; k < 4; ++k) cost[f] += (T * l[k] - c[k]).squaredNorm();
        }
        flips[i] = cost[1] < cost[0];
      }
      std::vector<Vector3d> A, B;
      for (size_t i = 0; i < n; ++i) {
        const auto l = corners(i, flips[i]);
        const auto c = cam[i].corners();
        A.insert(A.end(), l.begin(), l.end());
        B.insert(B.end(), c.begin(), c.end());
      }
      T = rigidFit(A, B);
    }
    double total = 0;
    BoardMatch m;
    for (size_t i = 0; i < n; ++i) {
      const auto l = corners(i, flips[i]);
      const auto c = cam[i].corners();
      for (int k = 0; k < 4; ++k) {
        total += (T * l[k] - c[k]).squaredNorm();
        m.laser_points.push_back(l[k]);
        m.camera_points.push_back(c[k]);
      }
    }
    m.flipped = flips;
    m.T_camera_laser_rigid = T;
    m.rigid_rms_m = std::sqrt(total / (4.0 * n));
    if (total < best_cost) best_cost = total, best = m;
  }
  return best;
}

}  // namespace rc::calibration
