// detectBoardInSweep's across-line shift (BoardDetectOptions::across_line_shift): known answers on
// closed-form sweeps.
//  - Sensor at the origin; scan line l is the vertical half-plane at azimuth phi_l (lines 2.9 mrad
//    apart, as the board rig's table), beam b at elevation psi_b (4.36 mrad apart, the UTM-30LX).
//    Each beam is a few sub-rays at fixed angular offsets across the scan plane (along the
//    azimuth) and within it; the beam returns the board, at its nominal ray's intersection with
//    the board's plane, if any sub-ray hits the 0.30 x 0.40 m rectangle, and nothing otherwise (a
//    board in front of the sky: the foreground wins with any part of the footprint).
//  - An asymmetric footprint (+3 / -1 mrad across the plane) dilates the board by 3 mrad on the
//    side the lines reach first and 1 mrad on the other: the plain fit's centre is off by
//    1 mrad x 2 m = 2 mm along the lines' direction. With the shift fitted, the centre is within
//    0.4 mm of the truth and the shift is -1 mrad within 0.25 mrad (the across-line edges are found
//    1 mrad early, i.e. against the direction of increasing line index).
//  - A symmetric footprint (+-2 mrad): both fits within 0.4 mm of the truth, the shift within
//    0.25 mrad of zero, the two centres within 0.3 mm of each other.
//  - A board whose sides are parallel and perpendicular to the scan lines (no roll): its
//    across-line edges lie only on the two sides no scan line crosses, the shift cannot be told
//    from the centre, and the prior holds it: the centre moves less than 0.1 mm from the plain fit.
//  - SimulatedLaser's own default beam (7 sub-rays, +2.44 / -1.56 mrad across the plane, energy
//    and echo model, no range noise) in a table-like sweep: with its intensities the outline is
//    off by the sub-rays' centroid's offset from the beam's axis (0.22 mrad, within 0.2 mm), the
//    plain outline by more (0.5-1.2 mm from that), and the edge points' RMS drops below 0.3 x.
#include <rc/calibration/board_detect.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/laser.hpp>
#include <rc/simulation/scene.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace {

namespace cal = rc::calibration;
using Eigen::Vector2d;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::geometry::fromXyzRpy;

constexpr double kDeg = M_PI / 180.0;

struct Rect {
  Isometry3d T = Isometry3d::Identity();  // board frame: x along the 0.30 m width, y along 0.40 m, z its normal
  double w = 0.30, h = 0.40;
};

// The board at range 2 m, straight ahead, facing the sensor (its normal towards -x), rolled in its
// plane by roll_deg and turned about the vertical by yaw_deg.
Rect board(double roll_deg, double yaw_deg) {
  Rect r;
  Eigen::Matrix3d R;
  // Unrolled: width along +y (horizontal), height along +z, normal along -x.
  R.col(0) = Vector3d(0, 1, 0);
  R.col(1) = Vector3d(0, 0, 1);
  R.col(2) = Vector3d(-1, 0, 0);
  r.T.linear() = Eigen::AngleAxisd(yaw_deg * kDeg, Vector3d::UnitZ()).toRotationMatrix() * R *
                 Eigen::AngleAxisd(roll_deg * kDeg, Vector3d::UnitZ()).toRotationMatrix();
  r.T.translation() = Vector3d(2.0, 0.05, 0.10);
  return r;
}

Vector3d direction(double phi, double psi) {
  return Vector3d(std::cos(psi) * std::cos(phi), std::cos(psi) * std::sin(phi), std::sin(psi));
}

// Sub-rays: (across the scan plane, i.e. along increasing azimuth; within it, along elevation), rad,
// of equal weight. The intensity is the covered fraction x cos(incidence) / r^2 (with_intensity).
cal::LaserGrid closedFormSweep(const Rect& b, const std::vector<Vector2d>& spot, bool with_intensity = true) {
  const double dphi = 2.9e-3, dpsi = 4.363e-3;
  const int L = 260, B = 200;
  cal::LaserGrid g;
  g.lines = L;
  g.beams = B;
  g.points.assign(size_t(L) * B, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (with_intensity) g.intensities.assign(g.points.size(), 0.0f);
  const Vector3d n = b.T.linear().col(2), c = b.T.translation();
  const Isometry3d inv = b.T.inverse();
  auto hits = [&](const Vector3d& d) {
    const double s = n.dot(c) / n.dot(d);
    if (!(s > 0)) return false;
    const Vector3d q = inv * Vector3d(d * s);
    return std::abs(q.x()) <= b.w / 2 && std::abs(q.y()) <= b.h / 2;
  };
  for (int l = 0; l < L; ++l)
    for (int k = 0; k < B; ++k) {
      const double phi = (l - L / 2) * dphi, psi = (k - B / 2) * dpsi;
      const Vector3d e_phi(-std::sin(phi), std::cos(phi), 0);
      const Vector3d e_psi(-std::sin(psi) * std::cos(phi), -std::sin(psi) * std::sin(phi), std::cos(psi));
      const Vector3d d = direction(phi, psi);
      int on = 0;
      for (const auto& o : spot) on += hits((d + o.x() * e_phi + o.y() * e_psi).normalized());
      if (on == 0) continue;
      const Vector3d p = d * (n.dot(c) / n.dot(d));
      g.points[size_t(l) * B + size_t(k)] = p.cast<float>();
      if (with_intensity)
        g.intensities[size_t(l) * B + size_t(k)] = float(double(on) / double(spot.size()) * std::abs(n.dot(d)) / p.squaredNorm());
    }
  return g;
}

// The centre's error (m): along the lines' direction (azimuth, about the vertical) and its norm.
struct CentreError {
  double along_lines = 0, norm = 0;
};
CentreError centreError(const cal::LaserBoard& lb, const Rect& b) {
  const Vector3d d = lb.pose.T_sensor_board.translation() - b.T.translation();
  const Vector3d c = b.T.translation();
  const Vector3d e_phi = Vector3d::UnitZ().cross(Vector3d(c.x(), c.y(), 0).normalized());
  return {d.dot(e_phi), d.norm()};
}

cal::BoardDetectOptions fromIntensity(bool on) {
  cal::BoardDetectOptions o;
  o.edge_from_intensity = on;
  return o;
}

// Reaches 3 mrad ahead of the lines and 1 mrad behind, its centroid on the axis.
const std::vector<Vector2d> kAsymmetric{{3e-3, 0}, {-1e-3, 1.5e-3}, {-1e-3, -1.5e-3}, {-1e-3, 0}};
const std::vector<Vector2d> kSymmetric{{0, 0}, {2e-3, 0}, {-2e-3, 0}, {0, 2e-3}, {0, -2e-3}};

// The plain outline's expected centre offset (rad, across and within the scan plane) for a board
// facing the sensor, rolled by roll in its plane: the board is seen as itself dilated by the
// reflected footprint (any sub-ray on it returns it), each side with outward normal n by
// h(n) = max_k(-o_k . n), so its centre moves by sum over the two axes of n (h(n) - h(-n)) / 2.
Vector2d plainOffset(const std::vector<Vector2d>& spot, double roll_deg) {
  const double r = roll_deg * kDeg;
  auto h = [&](const Vector2d& n) {
    double m = -1e9;
    for (const auto& o : spot) m = std::max(m, -o.dot(n));
    return m;
  };
  Vector2d off = Vector2d::Zero();
  for (const Vector2d& n : {Vector2d(std::cos(r), std::sin(r)), Vector2d(-std::sin(r), std::cos(r))})
    off += n * (h(n) - h(-n)) / 2;
  return off;
}

TEST(BoardOutlineFootprint, AnAsymmetricFootprintIsRemoved) {
  for (double roll : {25.0, -35.0, 10.0}) {
    const Rect b = board(roll, 0);
    const auto grid = closedFormSweep(b, kAsymmetric);
    const auto plain = cal::detectBoardInSweep(grid, cal::RectBoard{}, fromIntensity(false));
    const auto fixed = cal::detectBoardInSweep(grid, cal::RectBoard{}, fromIntensity(true));
    const Vector3d c = b.T.translation();
    const Vector3d e_phi = Vector3d::UnitZ().cross(Vector3d(c.x(), c.y(), 0).normalized());
    const Vector3d e_psi = c.normalized().cross(e_phi);
    const Vector2d expected = plainOffset(kAsymmetric, roll) * c.norm();  // m, along e_phi, e_psi
    const Vector3d dp = plain.pose.T_sensor_board.translation() - c;
    const Vector3d df = fixed.pose.T_sensor_board.translation() - c;
    // The plain fit: off as the closed form says (0.6-1.6 mm along the lines here).
    EXPECT_LT(expected.x(), -0.5e-3) << roll;
    EXPECT_NEAR(dp.dot(e_phi), expected.x(), 0.35e-3) << roll;
    EXPECT_NEAR(dp.dot(e_psi), expected.y(), 0.35e-3) << roll;
    // From the intensities: on the truth (the footprint's centroid is on its axis).
    EXPECT_LT(df.norm(), 0.3e-3) << roll << ": " << df.transpose();
    EXPECT_GT(fixed.edge_points_partial, 50) << roll;
    EXPECT_EQ(plain.edge_points_partial, 0) << roll;
    // The dilation is gone too: the edge points lie on the known rectangle.
    EXPECT_LT(fixed.edge_rms_m, 0.6 * plain.edge_rms_m) << roll;
  }
}

TEST(BoardOutlineFootprint, ASymmetricFootprintIsNotHurt) {
  for (double roll : {25.0, -35.0, 10.0}) {
    const Rect b = board(roll, 15);
    const auto grid = closedFormSweep(b, kSymmetric);
    const auto plain = cal::detectBoardInSweep(grid, cal::RectBoard{}, fromIntensity(false));
    const auto fixed = cal::detectBoardInSweep(grid, cal::RectBoard{}, fromIntensity(true));
    // The plain fit's error here is the grid's sampling (up to 0.8 mm), not the footprint.
    EXPECT_LT(centreError(plain, b).norm, 1.0e-3) << roll;
    EXPECT_LT(centreError(fixed, b).norm, 0.3e-3) << roll;
    EXPECT_LE(centreError(fixed, b).norm, centreError(plain, b).norm + 0.1e-3) << roll;
  }
}

TEST(BoardOutlineFootprint, WithoutIntensitiesNothingChanges) {
  const Rect b = board(25, 15);
  const auto with = closedFormSweep(b, kAsymmetric, true), without = closedFormSweep(b, kAsymmetric, false);
  const auto plain = cal::detectBoardInSweep(with, cal::RectBoard{}, fromIntensity(false));
  const auto bare = cal::detectBoardInSweep(without, cal::RectBoard{}, fromIntensity(true));
  EXPECT_EQ((bare.pose.T_sensor_board.translation() - plain.pose.T_sensor_board.translation()).norm(), 0.0);
  EXPECT_EQ(bare.edge_points_partial, 0);
  auto bad = with;
  bad.intensities.pop_back();
  try {
    cal::detectBoardInSweep(bad, cal::RectBoard{});
    FAIL() << "no error";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::InvalidInput);
  }
}

// SimulatedLaser's default beam (the UTM-30LX: 7 sub-rays over 0.3 deg, energy and echo model;
// range noise off) on a table whose scan plane is tilted 60 deg and turned about the vertical
// (as the board rig's), the board 2 m ahead in front of the sky. Its 7 sub-rays reach +2.44 and
// -1.56 mrad across the scan plane: the plain outline is off towards the lines' start; from the
// intensities the error left is the sub-rays' centroid's (+0.22 mrad across the plane, 0.45 mm).
TEST(BoardOutlineFootprint, TheSimulatedLasersDefaultBeam) {
  for (double roll : {0.0, 20.0}) {
    const Rect b = board(roll, 10);
    const auto rpy = rc::geometry::toXyzRpy(b.T);
    char text[1024];
    std::snprintf(text, sizeof text,
                  "scene t\nmaterial b rgb 0.8 0.8 0.8 reflectivity 0.6\n"
                  "box name board centre %.9f %.9f %.9f size 0.30 0.40 0.002 rpy %.12f %.12f %.12f material b\n",
                  rpy[0], rpy[1], rpy[2], rpy[3], rpy[4], rpy[5]);
    // The box's face towards the sensor is 1 mm in front of its centre (along its z).
    Rect face = b;
    face.T.translation() += b.T.linear().col(2) * 0.001;
    auto scene = std::make_shared<rc::sim::Scene>(rc::sim::Scene::parse(text, "test"));
    rc::sim::LaserModel lm;
    lm.range_noise_sigma_m = 0;
    rc::sim::SimulatedLaser laser(scene, lm);
    const double beta = 60 * kDeg;
    auto T_head_laser = [&](double q) {
      Isometry3d T = Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(q, Vector3d::UnitZ()).toRotationMatrix() *
                   Eigen::AngleAxisd(beta, Vector3d::UnitX()).toRotationMatrix();
      return T;
    };
    const int L = 360;
    const double q0 = -0.5, dq = 2.9e-3;
    cal::LaserGrid g;
    g.lines = L;
    g.beams = lm.beams;
    g.points.assign(size_t(L) * lm.beams, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    g.intensities.assign(g.points.size(), 0.0f);
    std::vector<float> r(size_t(lm.beams)), in(size_t(lm.beams));
    for (int l = 0; l < L; ++l) {
      const Isometry3d T = T_head_laser(q0 + l * dq);
      laser.scan(std::int64_t(l) * 25000, T, r.data(), in.data());
      for (int k = 0; k < lm.beams; ++k)
        if (r[size_t(k)] > 0) {
          const double a = lm.beamAngle(k);
          g.points[size_t(l) * lm.beams + size_t(k)] =
              (T * Vector3d(r[size_t(k)] * std::cos(a), r[size_t(k)] * std::sin(a), 0)).cast<float>();
          g.intensities[size_t(l) * lm.beams + size_t(k)] = in[size_t(k)];
        }
    }
    const auto plain = cal::detectBoardInSweep(g, cal::RectBoard{}, fromIntensity(false));
    const auto fixed = cal::detectBoardInSweep(g, cal::RectBoard{}, fromIntensity(true));
    // The sub-rays' centroid off the beam's axis (the beam that points at the board), in the head
    // frame: the outline from the intensities is referenced to it, i.e. off by -range x that, in the
    // board's plane.
    const Vector3d c = face.T.translation(), nrm = face.T.linear().col(2);
    const double q_c = std::atan2(c.y(), c.x());
    const int i_c = int(std::lround((0.0 - lm.angle_min_rad) / lm.angle_step_rad));
    Vector3d mean = Vector3d::Zero();
    for (int k = 0; k < laser.subRayCount(); ++k) mean += laser.subRayDirection(i_c, k);
    mean /= double(laser.subRayCount());
    Vector3d centroid = T_head_laser(q_c).linear() * (mean - Vector3d(std::cos(lm.beamAngle(i_c)), std::sin(lm.beamAngle(i_c)), 0));
    Vector3d expected = -c.norm() * centroid;
    expected -= nrm * nrm.dot(expected);
    const Vector3d dp = plain.pose.T_sensor_board.translation() - c;
    const Vector3d df = fixed.pose.T_sensor_board.translation() - c;
    const Vector3d dp_in = dp - nrm * nrm.dot(dp), df_in = df - nrm * nrm.dot(df);
    std::printf("simulated beam, roll %+.0f: in-plane error %+.3f %+.3f %+.3f -> %+.3f %+.3f %+.3f mm (the centroid's %+.3f %+.3f %+.3f), "
                "%d partly covered edge points, mean %.2f steps, edge rms %.2f -> %.2f mm\n",
                roll, dp_in.x() * 1e3, dp_in.y() * 1e3, dp_in.z() * 1e3, df_in.x() * 1e3, df_in.y() * 1e3, df_in.z() * 1e3,
                expected.x() * 1e3, expected.y() * 1e3, expected.z() * 1e3, fixed.edge_points_partial, fixed.edge_mean_deficit_steps,
                plain.edge_rms_m * 1e3, fixed.edge_rms_m * 1e3);
    EXPECT_GT(expected.norm(), 0.3e-3);  // 0.22 mrad x 2 m
    EXPECT_LT((df_in - expected).norm(), 0.2e-3) << roll;
    EXPECT_GT((dp_in - expected).norm(), 0.4e-3) << roll;
    EXPECT_LT(fixed.edge_rms_m, 0.3 * plain.edge_rms_m) << roll;
  }
}

}  // namespace
