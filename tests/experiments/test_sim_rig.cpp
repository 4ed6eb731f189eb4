// The experiments' rig error (tools/experiments/common/sim_rig.hpp): seeded, of the documented
// size, off when disabled; and the calibration errors' closed forms.
#include "sim_calibration.hpp"

#include <gtest/gtest.h>
#include <rc/calibration/extrinsics.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <string>

namespace ex = rc::experiments;
using rc::calibration::rotationError;
using rc::calibration::translationError;

namespace {

std::string rigFile() { return std::string(RC_SOURCE_DIR) + "/etc/rigs/rotating-board.conf"; }

}  // namespace

TEST(SimRig, AssemblyErrorIsSeededAndOfTheDocumentedSize) {
  const ex::SimRig nominal = ex::nominalRig(rigFile());
  const ex::AssemblyErrorConfig cfg;
  const ex::RigTruth a = ex::assembleRig(nominal, 7), b = ex::assembleRig(nominal, 7), c = ex::assembleRig(nominal, 8);
  EXPECT_EQ(a.rig.T_pan_thermal.matrix(), b.rig.T_pan_thermal.matrix());  // the same seed, the same robot
  EXPECT_EQ(a.thermal_clock_offset_s, b.thermal_clock_offset_s);
  EXPECT_NE(a.rig.T_pan_thermal.matrix(), c.rig.T_pan_thermal.matrix());
  // Over many seeds: each mount's error within 5 sigma (3 axes: |t| < 5 sqrt(3) sigma), the clock
  // offset inside its bound, the focal length's spread about 1 %.
  double sum_sq_focal = 0, sum_sq_t = 0;
  const int n = 200;
  for (int s = 1; s <= n; ++s) {
    const ex::RigTruth t = ex::assembleRig(nominal, std::uint64_t(s));
    for (const auto& [T, N] : {std::pair{t.rig.T_robot_head, nominal.T_robot_head}, {t.rig.T_robot_rgb, nominal.T_robot_rgb},
                              {t.rig.T_pan_thermal, nominal.T_pan_thermal}}) {
      EXPECT_LT(translationError(T, N), 5 * std::sqrt(3.0) * cfg.mount_translation_sigma_m);
      EXPECT_LT(rotationError(T, N), 5 * std::sqrt(3.0) * cfg.mount_rotation_sigma_rad);
      sum_sq_t += std::pow(translationError(T, N), 2);
    }
    EXPECT_LE(std::abs(t.thermal_clock_offset_s), cfg.clock_offset_max_s);
    sum_sq_focal += std::pow(t.rig.thermal_model.fx / nominal.thermal_model.fx - 1, 2);
    EXPECT_DOUBLE_EQ(t.rig.thermal_model.fx / nominal.thermal_model.fx, t.rig.thermal_model.fy / nominal.thermal_model.fy);
  }
  // RMS of a chi distribution with 3 (translation) and 1 (focal) degrees: sigma sqrt(k); 200 draws
  // of 3 mounts hold it within ~10 %.
  EXPECT_NEAR(std::sqrt(sum_sq_t / (3 * n)), std::sqrt(3.0) * cfg.mount_translation_sigma_m, 0.15 * std::sqrt(3.0) * cfg.mount_translation_sigma_m);
  EXPECT_NEAR(std::sqrt(sum_sq_focal / n), cfg.focal_sigma_rel, 0.2 * cfg.focal_sigma_rel);
}

TEST(SimRig, DisabledErrorIsTheNominalRig) {
  const ex::SimRig nominal = ex::nominalRig(rigFile());
  ex::AssemblyErrorConfig off;
  off.enabled = false;
  const ex::RigTruth t = ex::assembleRig(nominal, 3, off);
  EXPECT_EQ(t.rig.T_robot_thermal(0.4).matrix(), nominal.T_robot_thermal(0.4).matrix());
  EXPECT_EQ(t.thermal_clock_offset_s, 0.0);
  const auto e = ex::calibrationErrors(nominal, t.rig);
  EXPECT_EQ(e.thermal_mount_mm, 0.0);
  EXPECT_NEAR(e.thermal_px_at_2m, 0.0, 1e-9);
  off.enabled = true;
  off.focal_sigma_rel = -1;
  EXPECT_THROW(ex::assembleRig(nominal, 3, off), std::invalid_argument);
}

TEST(SimRig, CalibrationErrorOfAKnownFocalError) {
  // An estimate whose thermal focal length is 1 % long: a point at the image's edge (0.4 of the
  // width from the centre, the test's outer points: 0.1 and 0.9 of it) moves by 1 % of its offset.
  const ex::SimRig truth = ex::nominalRig(rigFile());
  ex::SimRig est = truth;
  est.thermal_model.fx *= 1.01;
  est.thermal_model.fy *= 1.01;
  const auto e = ex::calibrationErrors(est, truth);
  EXPECT_NEAR(e.thermal_fx_rel, 0.01, 1e-12);
  const double dx = 0.4 * truth.thermal_model.width, dy = 0.4 * truth.thermal_model.height;
  EXPECT_NEAR(e.thermal_px_at_2m, 0.01 * std::hypot(dx + 0.5, dy + 0.5), 1e-6);  // from cx = (w - 1) / 2
  EXPECT_NEAR(e.thermal_mount_mm, 0.0, 1e-9);
}

TEST(SimRig, ChainPixelErrorOfKnownErrors) {
  // The chain's registration figure: zero for the truth itself; a camera turned by 2 mrad about
  // its own optical axis moves a point r pixels from the principal point by 2e-3 r (at most the
  // image's half diagonal, 200 px for 320 x 240: 0.4 px), whatever the laser sees; the laser's
  // whole sweep moved rigidly with the camera (the head moved on the robot) changes nothing.
  const ex::SimRig truth = ex::nominalRig(rigFile());
  const auto zero = ex::calibrationErrors(truth, truth);
  EXPECT_NEAR(zero.thermal_chain_px_mean, 0.0, 1e-9);
  EXPECT_NEAR(zero.thermal_chain_px_mean_worst_pan, 0.0, 1e-9);
  ex::SimRig rolled = truth;
  Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
  R.linear() = Eigen::AngleAxisd(2e-3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  rolled.T_pan_thermal = truth.T_pan_thermal * R;
  const auto e = ex::calibrationErrors(rolled, truth);
  EXPECT_GT(e.thermal_chain_px_mean, 0.02);
  EXPECT_LT(e.thermal_chain_px_max, 2e-3 * std::hypot(160.0, 120.0) + 1e-3);
  EXPECT_GT(e.thermal_chain_px_max, 0.5 * 2e-3 * std::hypot(160.0, 120.0));
  ex::SimRig moved = truth;
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  M.linear() = Eigen::AngleAxisd(5e-3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  M.translation() = Eigen::Vector3d(0.004, -0.003, 0.002);
  moved.T_robot_head = truth.T_robot_head * M;
  moved.T_robot_pan = truth.T_robot_head * M * truth.T_robot_head.inverse() * truth.T_robot_pan;
  EXPECT_NEAR(ex::calibrationErrors(moved, truth).thermal_chain_px_max, 0.0, 1e-6);
}

TEST(SimRig, QuantiseRoundsToTheCount) {
  EXPECT_DOUBLE_EQ(ex::quantise(0.26, 0.1), 0.30000000000000004);
  EXPECT_DOUBLE_EQ(ex::quantise(-0.04, 0.1), -0.0);
  EXPECT_DOUBLE_EQ(ex::quantise(0.123, 0), 0.123);
}
