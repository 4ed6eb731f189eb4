// Registration with its default settings on real scans (../shared/data, or RC_SHARED_DATA):
// - lidar-pair: two real LiDAR scans and their relative pose (small_gicp's example data; the
//   figures small_gicp reaches on it are in ../shared/data/README.md: GICP 0.057 deg / 0.2 mm,
//   point-to-plane 0.085 deg / 11.9 mm from the identity);
// - octomap-scan: one real scan registered against a copy of itself moved by 0.3 m and 10 deg.
// The settings are the ones rc-register uses without options: voxel from the data (chooseVoxel),
// Params{} (adaptive gate from 1 m, Cauchy kernel), from the identity. Skipped where the data is
// absent.
#include <rc/io/pcd.hpp>
#include <rc/registration/registration.hpp>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using namespace rc::reg;

namespace {

fs::path sharedData() {
  if (const char* env = std::getenv("RC_SHARED_DATA")) return env;
  return RC_SHARED_DATA_DIR;
}

Eigen::Matrix4d readMatrix(const fs::path& p) {
  std::ifstream in(p);
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) in >> T(i / 4, i % 4);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  // The file has 6 significant digits: its rotation is orthonormal to 1e-6 only, which alone
  // moves an angle comparison by a few hundredths of a degree. Use the nearest rotation.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  return T;
}

// "x y z" lines, bzip2-compressed (the bzip2 tool is part of every Debian system).
PointCloud readXyzBz2(const fs::path& p) {
  const std::string cmd = "bzip2 -dc '" + p.string() + "'";
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) throw std::runtime_error("cannot run " + cmd);
  PointCloud c;
  float x, y, z;
  while (std::fscanf(f, "%f %f %f", &x, &y, &z) == 3) c.points.emplace_back(x, y, z);
  pclose(f);
  return c;
}

struct Outcome {
  double rot_deg, trans_m, voxel;
  Result r;
};

// What rc-register does without options (tools/register/main.cpp).
Outcome registerWithDefaults(PointCloud src, PointCloud tgt, Method m, const Eigen::Matrix4d& truth) {
  const double voxel = chooseVoxel(src.size() > tgt.size() ? src : tgt);
  if (voxel > 0) src = voxelDownsample(src, voxel), tgt = voxelDownsample(tgt, voxel);
  Params p;
  p.method = m;
  p.convergence.max_iterations = 50;  // rc-register's default
  const Result r = registerClouds(src, tgt, p);
  const Outcome o{rotationErrorDeg(r.T_target_source, truth), translationError(r.T_target_source, truth), voxel, r};
  std::printf("%s: %.4f deg, %.2f mm (voxel %.4f m, %d iterations, final gate %.3f m)\n", methodName(m).c_str(), o.rot_deg,
              1e3 * o.trans_m, voxel, r.iterations, r.final_gate_m);
  return o;
}

class LidarPair : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = sharedData() / "lidar-pair";
    if (!fs::exists(dir_ / "source.ply") || !fs::exists(dir_ / "target.ply") || !fs::exists(dir_ / "T_target_source.txt"))
      GTEST_SKIP() << "real data not found at " << dir_ << " (set RC_SHARED_DATA or lay ../shared/data)";
    src_ = fromIoCloud(rc::io::readCloud((dir_ / "source.ply").string()));
    tgt_ = fromIoCloud(rc::io::readCloud((dir_ / "target.ply").string()));
    truth_ = readMatrix(dir_ / "T_target_source.txt");
  }
  fs::path dir_;
  PointCloud src_, tgt_;
  Eigen::Matrix4d truth_;
};

}  // namespace

// The goals: GICP within 0.1 deg and 5 mm (small_gicp: 0.057 deg, 0.2 mm).
TEST_F(LidarPair, GicpWithDefaultsMeetsTheGoal) {
  const Outcome o = registerWithDefaults(src_, tgt_, Method::Gicp, truth_);
  EXPECT_TRUE(o.r.converged) << o.r.stop_reason;
  EXPECT_LT(o.rot_deg, 0.1) << "voxel " << o.voxel;
  EXPECT_LT(o.trans_m, 0.005) << "voxel " << o.voxel;
}

// Point-to-plane: the goal, 0.1 deg and 12 mm (small_gicp's point-to-plane: 0.085 deg,
// 11.9 mm). Measured with the defaults (normal-agreement weights): 0.054 deg, 4.1 mm.
TEST_F(LidarPair, PointToPlaneWithDefaults) {
  const Outcome o = registerWithDefaults(src_, tgt_, Method::PointToPlane, truth_);
  EXPECT_TRUE(o.r.converged) << o.r.stop_reason;
  EXPECT_LT(o.rot_deg, 0.1) << "voxel " << o.voxel;
  EXPECT_LT(o.trans_m, 0.012) << "voxel " << o.voxel;
}

// The OctoMap scan against a copy of itself moved by 0.3 m and 10 deg, with defaults: back within
// 5 mm and 0.1 deg. The copy is down-sampled on its own grid (a moved cloud falls into other
// voxels), so the two clouds do not share points.
TEST(OctomapScan, SelfRegistrationFromTenDegreesWithDefaults) {
  const fs::path f = sharedData() / "octomap-scan" / "scan.dat.bz2";
  if (!fs::exists(f)) GTEST_SKIP() << "real data not found at " << f << " (set RC_SHARED_DATA or lay ../shared/data)";
  const PointCloud target = readXyzBz2(f);
  ASSERT_EQ(target.size(), 88206u);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d(0.2, -0.1, 1).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.3, 0.0, 0.0);
  // source = T^-1 * target, so T_target_source = T.
  const PointCloud source = transformed(target, T.inverse());
  for (Method m : {Method::PointToPlane, Method::Gicp}) {
    const Outcome o = registerWithDefaults(source, target, m, T.matrix());
    EXPECT_TRUE(o.r.converged) << methodName(m) << ": " << o.r.stop_reason;
    EXPECT_LT(o.rot_deg, 0.1) << methodName(m) << ", voxel " << o.voxel;
    EXPECT_LT(o.trans_m, 0.005) << methodName(m) << ", voxel " << o.voxel;
  }
}
