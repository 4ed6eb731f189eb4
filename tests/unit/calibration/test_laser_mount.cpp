// Self-calibration of the rotating laser's mount (rc/calibration/laser_mount.hpp) against a known
// synthetic mount error: a parked rotating rig (beta = 60 deg, L = 50 mm) in a box-shaped room,
// ranges ray-cast with the TRUE chain (the laser on its table a few mm and a few tenths of a
// degree off the drawing) plus the UTM-30LX's 10 mm range noise, the beams' points computed with
// the NOMINAL chain. What the fusion needs is the sweep's shape: the estimated chain's points must
// match the true ones up to one rigid motion (the gauge the method cannot see and the camera
// calibration absorbs). That is measured by the RMS distance after the best rigid alignment (Kabsch)
// of the same beams computed by both chains, noise-free.
#include <rc/calibration/laser_mount.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <random>

namespace {

namespace cal = rc::calibration;
using Eigen::Vector3d;
using rc::geometry::Isometry3d;
using rc::geometry::KinematicChain;

constexpr double kDeg = M_PI / 180;

// The distance from o (inside) along unit d to the walls of the box [lo, hi].
double castBox(const Vector3d& o, const Vector3d& d, const Vector3d& lo, const Vector3d& hi) {
  double t = INFINITY;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 1e-12) t = std::min(t, (hi[a] - o[a]) / d[a]);
    if (d[a] < -1e-12) t = std::min(t, (lo[a] - o[a]) / d[a]);
  }
  return t;
}

struct Room {
  Vector3d lo{-3.0, -2.5, 0.0}, hi{4.0, 3.0, 2.8};
  Isometry3d T_room_head = Isometry3d::Identity();
};

// One full turn (plus a little) of the table, `lines` lines of `beams` beams over 270 deg.
std::vector<cal::LaserBeam> sweep(const Room& room, const KinematicChain& truth, int lines, int beams, double noise_m,
                                  std::uint64_t seed, bool floor_only = false, double cone_rad = 0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, noise_m);
  std::vector<cal::LaserBeam> out;
  for (int l = 0; l < lines; ++l) {
    const double q = 2 * M_PI * (l + 0.5) / lines - M_PI + 0.01;
    for (int b = 0; b < beams; ++b) {
      const double th = -135 * kDeg + 270 * kDeg * b / (beams - 1);
      const Isometry3d T = room.T_room_head * truth.T_head_laser(q);
      const Vector3d d = T.linear() * Vector3d(std::cos(th), std::sin(th), std::tan(cone_rad)).normalized();
      const Vector3d o = T.translation();
      double r;
      if (floor_only) {
        r = d.z() < -1e-6 ? -o.z() / d.z() : INFINITY;
      } else {
        r = castBox(o, d, room.lo, room.hi);
      }
      cal::LaserBeam beam;
      beam.beam_rad = float(th);
      beam.joint_rad = q;
      beam.range_m = std::isfinite(r) && r < 30 ? float(r + (noise_m > 0 ? n(rng) : 0.0)) : 0.0f;
      out.push_back(beam);
    }
  }
  // Wrap-around: the last line reaches the first's angle plus a full turn.
  return out;
}

// The calibration yard (etc/scenes/calib-board.scene): open ground, one wall `wall_m` ahead of
// the head (facing it; the head 0.6 m above the ground), nothing else; no return from the sky.
// The table turns as in sweep(); the head's heading about z is `yaw`.
std::vector<cal::LaserBeam> yardSweep(const KinematicChain& truth, double yaw, double wall_m, int lines, int beams,
                                      double noise_m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, noise_m);
  Isometry3d T_yard_head = Isometry3d::Identity();
  T_yard_head.translation() = Vector3d(0, 0, 0.6);
  T_yard_head.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  std::vector<cal::LaserBeam> out;
  for (int l = 0; l < lines; ++l) {
    const double q = 2 * M_PI * (l + 0.5) / lines - M_PI + 0.01;
    const Isometry3d T = T_yard_head * truth.T_head_laser(q);
    for (int b = 0; b < beams; ++b) {
      const double th = -135 * kDeg + 270 * kDeg * b / (beams - 1);
      const Vector3d d = T.linear() * Vector3d(std::cos(th), std::sin(th), 0);
      const Vector3d o = T.translation();
      double r = INFINITY;
      if (d.z() < -1e-9) r = std::min(r, -o.z() / d.z());                         // the ground
      if (d.x() > 1e-9) {                                                          // the wall, 4 m tall
        const double t = (wall_m - o.x()) / d.x();
        if ((o + t * d).z() < 4.0) r = std::min(r, t);
      }
      cal::LaserBeam beam;
      beam.beam_rad = float(th);
      beam.joint_rad = q;
      beam.range_m = std::isfinite(r) && r < 30 ? float(r + n(rng)) : 0.0f;
      out.push_back(beam);
    }
  }
  return out;
}

KinematicChain withMountError(const KinematicChain& nominal, const Vector3d& rot, const Vector3d& t) {
  KinematicChain c = nominal;
  Isometry3d d = Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(rot.norm(), rot.normalized()).toRotationMatrix();
  d.translation() = t;
  c.T_joint_laser = nominal.T_joint_laser * d;  // the error in the laser's own frame, as rigs are assembled
  return c;
}

// RMS distance between the same beams' noise-free points by `estimate` and by `truth`, after the
// best rigid alignment (the gauge): rc::calibration::chainShapeError, ranges every 0.5 m.
double shapeError(const KinematicChain& estimate, const KinematicChain& truth) {
  return rc::calibration::chainShapeError(estimate, truth, 0.5).rms_m;
}

class LaserMount : public ::testing::Test {
 protected:
  void SetUp() override {
    nominal = KinematicChain::rotating(60 * kDeg, 0.05);
    // About 1.5 sigma of the simulated rigs' assembly error on every axis (sim_rig.hpp: 2 mm, 0.17 deg).
    truth = withMountError(nominal, Vector3d(0.004, -0.005, 0.003), Vector3d(0.003, -0.002, 0.004));
    room.T_room_head.translation() = Vector3d(0.3, -0.2, 0.6);
    room.T_room_head.linear() = Eigen::AngleAxisd(20 * kDeg, Vector3d::UnitZ()).toRotationMatrix();
  }
  KinematicChain nominal, truth;
  Room room;
};

TEST_F(LaserMount, RecoversTheSweepsShapeFromItsTwoHalfTurns) {
  // The error this test must see: the nominal chain bends the sweep by millimetres (18.7 mm RMS).
  const double before = shapeError(nominal, truth);
  ASSERT_GT(before, 10e-3);
  const auto beams = sweep(room, truth, 720, 541, 0.010, 7);  // 0.5 deg lines and beams
  const auto res = cal::selfCalibrateLaserMount(beams, nominal);
  const double after = shapeError(res.chain, truth);
  // Measured 0.16-0.6 mm (360-720 lines): the 10 mm range noise leaves a small bias along the
  // weakest direction of a box room (a tilt about v with a shift along u); 1 mm is 5 % of the
  // bend, far below what the nominal chain leaves.
  EXPECT_LT(after, 1.0e-3) << "before " << before << " m";
  EXPECT_GT(res.matches, 5000);
  // The residual after is the two patches' centroids' noise along the normal (16 points each of
  // 10 mm along the beam, within 60 deg of the normal: ~3.5 mm), and lower than before.
  EXPECT_LT(res.rms_after_m, 0.6 * res.rms_before_m);
  EXPECT_LT(res.rms_after_m, 0.005);
  for (int i = 0; i < 4; ++i) EXPECT_LT(res.sigma[i], 2e-4) << i;
  EXPECT_GE(res.iterations, 2);
}

TEST_F(LaserMount, AnOpenYardWithOneWallAsTheExperimentsCalibrateIn) {
  // The experiments' calibration yard: the ground (dense beams near the rig, grazing beyond 1.2 m)
  // and one wall 7 m away, at three headings. With patches of the 16 nearest points, the floor's
  // patches at 1 m spanned about a centimetre, as much as the range noise: their normals were
  // noise and held the correction near its start: that estimator left 3.9 mm RMS of shape error
  // after its 10 iterations (18.7 mm before). Patches over a fixed radius and the scan line's
  // smoothing: 0.9 mm in 3 iterations (measured; 0.5 deg lines and beams, half the experiments'
  // density, which take 0.3 mm). The rays here are ideal (no cone): the cone is not estimated, as it
  // is weakly held by so sparse a yard (1.8 mm with it).
  std::vector<std::vector<cal::LaserBeam>> turns;
  for (int k = 0; k < 3; ++k) turns.push_back(yardSweep(truth, 0.3 + 2 * M_PI * k / 3, 7.0, 720, 541, 0.010, 11 + k));
  cal::MountSelfCalibrationOptions o;
  o.estimate_beam_elevation = false;
  const auto res = cal::selfCalibrateLaserMount(turns, nominal, o);
  const double before = shapeError(nominal, truth);
  const double after = shapeError(res.chain, truth);
  EXPECT_LT(after, 1.5e-3) << "before " << before << " m";
  EXPECT_LT(res.rms_after_m, 0.6 * res.rms_before_m);
  EXPECT_LE(res.iterations, 6);
}

TEST_F(LaserMount, BeamsOffTheScanPlaneAreAConeNotAMountError) {
  // Every beam 0.3 mrad out of the scan plane (a flat cone, as a spot's centre off the mirror's
  // plane gives: the simulated UTM-30LX's 7 sub-rays have their centroid 0.22 mrad off). No chain
  // holds a cone; estimated beside the mount, it does not bend the mount's estimate.
  const double cone = 0.3e-3;
  const auto beams = sweep(room, truth, 720, 541, 0.010, 7, false, cone);
  const auto res = cal::selfCalibrateLaserMount(beams, nominal);
  EXPECT_NEAR(res.beam_elevation_rad, cone, 0.05e-3);
  EXPECT_GT(res.beam_elevation_sigma_rad, 0.0);
  EXPECT_LT(shapeError(res.chain, truth), 1.0e-3);
}

TEST_F(LaserMount, ANominalRigNeedsNoCorrection) {
  const auto beams = sweep(room, nominal, 720, 541, 0.010, 3);
  const auto res = cal::selfCalibrateLaserMount(beams, nominal);
  EXPECT_LT(shapeError(res.chain, nominal), 1.0e-3);
  EXPECT_LT(res.correction.head<2>().norm(), 1e-3);  // rad
  EXPECT_LT(res.correction.tail<2>().norm(), 1e-3);  // m
}

TEST_F(LaserMount, BadInputGivesTypedErrors) {
  auto half = sweep(room, truth, 360, 271, 0.01, 1);
  half.resize(half.size() / 2);  // half a turn
  try {
    cal::selfCalibrateLaserMount(half, nominal);
    FAIL() << "half a turn accepted";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::InvalidInput);
  }
  auto none = sweep(room, truth, 360, 271, 0.01, 1);
  for (auto& b : none) b.range_m = 0;
  try {
    cal::selfCalibrateLaserMount(none, nominal);
    FAIL() << "no returns accepted";
  } catch (const cal::CalibrationError& e) {
    EXPECT_EQ(e.kind(), cal::CalibrationError::Kind::TooFewPoints);
  }
  auto nan = sweep(room, truth, 360, 271, 0.01, 1);
  nan[10].joint_rad = NAN;
  EXPECT_THROW(cal::selfCalibrateLaserMount(nan, nominal), cal::CalibrationError);
  cal::MountSelfCalibrationOptions o;
  o.neighbours = 2;
  EXPECT_THROW(cal::selfCalibrateLaserMount(sweep(room, truth, 360, 271, 0.01, 1), nominal, o), std::invalid_argument);
}

TEST_F(LaserMount, ALonePlaneIsRefused) {
  // Only the floor, seen from 0.6 m: mostly at grazing incidence, and a plane cannot tell the four
  // parameters apart: too few matches or a degenerate system, never a confident answer.
  const auto beams = sweep(room, truth, 360, 271, 0.01, 5, true);
  try {
    cal::selfCalibrateLaserMount(beams, nominal);
    FAIL() << "a lone plane accepted";
  } catch (const cal::CalibrationError& e) {
    EXPECT_TRUE(e.kind() == cal::CalibrationError::Kind::Degenerate ||
                e.kind() == cal::CalibrationError::Kind::TooFewPoints)
        << e.what();
  }
}

}  // namespace
