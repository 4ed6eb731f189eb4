// The voxel pyramid's level 0 against a brute-force grouping: voxels numbered in the
// lexicographic order of their cells, each voxel's points ascending, invalid points left out,
// centroids and covariances the points' own; both sorting paths (radix, and the comparison sort
// for extents too large to pack); per-voxel normals of a plane.
#include <rc/novelty/voxel.hpp>

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <random>

using namespace rc::novelty;

namespace {

using Cell = std::array<int64_t, 3>;

// Checks level 0 of `pyr` against a std::map grouping of `p` at edge h.
void expectMatchesBruteForce(const Points& p, double h, const VoxelPyramid& pyr) {
  std::map<Cell, std::vector<int>> groups;  // std::map: lexicographic order of the cells
  std::vector<bool> valid(p.size(), false);
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d q = p[i].cast<double>();
    if (!q.allFinite()) continue;
    const double inv = 1.0 / h;  // as the library computes the cell
    const Cell c{int64_t(std::floor(q.x() * inv)), int64_t(std::floor(q.y() * inv)), int64_t(std::floor(q.z() * inv))};
    if (std::abs(c[0]) >= (1 << 20) || std::abs(c[1]) >= (1 << 20) || std::abs(c[2]) >= (1 << 20)) continue;
    groups[c].push_back(int(i));
    valid[i] = true;
  }
  const VoxelLevel& L = pyr.levels[0];
  ASSERT_EQ(L.size(), groups.size());
  ASSERT_EQ(L.point_start.size(), L.size() + 1);
  size_t v = 0;
  for (const auto& [cell, items] : groups) {
    const std::vector<int> got(L.point_items.begin() + L.point_start[v], L.point_items.begin() + L.point_start[v + 1]);
    ASSERT_EQ(got, items) << "voxel " << v;  // same points, ascending
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int i : items) m += p[i].cast<double>();
    m /= double(items.size());
    EXPECT_LT((L.centroid[v] - m).norm(), 1e-10 * std::max(1.0, m.norm()));
    EXPECT_EQ(L.count[v], int(items.size()));
    if (items.size() >= 2) {
      Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
      for (int i : items) C += (p[i].cast<double>() - m) * (p[i].cast<double>() - m).transpose();
      C /= double(items.size());
      EXPECT_LT((L.covariance[v] - C).norm(), 1e-12 + 1e-9 * C.norm());
    }
    for (int i : items) EXPECT_EQ(pyr.voxelOfPoint(i), int(v));
    ++v;
  }
  for (size_t i = 0; i < p.size(); ++i) {
    if (!valid[i]) {
      EXPECT_EQ(pyr.voxelOfPoint(i), -1) << "point " << i;
    }
  }
}

}  // namespace

TEST(Pyramid, VoxelsAreTheCellsInLexicographicOrder) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-2.f, 2.f);
  Points p;
  for (int i = 0; i < 200000; ++i) p.emplace_back(u(rng), u(rng), 0.5f * u(rng));
  // Invalid points: non-finite, and beyond +-2^20 voxels.
  p[7] = Eigen::Vector3f(std::nanf(""), 0, 0);
  p[70] = Eigen::Vector3f(0, INFINITY, 0);
  p[700] = Eigen::Vector3f(0, 0, -1e5f);
  const double h = 0.1;
  const VoxelPyramid pyr = buildPyramid(p, h, 3);
  expectMatchesBruteForce(p, h, pyr);
  // Upper levels: every level-0 voxel has a parent whose cell contains its centroid.
  for (int l = 1; l < 3; ++l) {
    const VoxelLevel &C = pyr.levels[l - 1], &L = pyr.levels[l];
    for (size_t v = 0; v < C.size(); ++v) {
      const int parent = L.parent_of_child[v];
      ASSERT_GE(parent, 0);
      EXPECT_EQ((C.centroid[v] * (1.0 / L.voxel_m)).array().floor().matrix(),
                (L.centroid[parent] * (1.0 / L.voxel_m)).array().floor().matrix());
    }
  }
}

TEST(Pyramid, HugeExtentsUseTheComparisonSortWithTheSameOrder) {
  // 1 cm voxels over +-9 km need 21 bits per axis: key and point index do not fit one word.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-9000, 9000);
  std::normal_distribution<float> g(0, 0.004f);
  Points p;
  for (int c = 0; c < 300; ++c) {
    const Eigen::Vector3f centre(float(u(rng)), float(u(rng)), float(u(rng)));
    for (int i = 0; i < 20; ++i) p.push_back(centre + Eigen::Vector3f(g(rng), g(rng), g(rng)));
  }
  const double h = 0.01;
  expectMatchesBruteForce(p, h, buildPyramid(p, h, 2));
}

TEST(Pyramid, PlanarVoxelsHaveThePlaneNormal) {
  // A plane through the origin with normal n, sampled densely with 2 mm noise.
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 0.002);
  Points p;
  for (int i = 0; i < 100000; ++i) p.push_back((u(rng) * e1 + u(rng) * e2 + g(rng) * n).cast<float>());
  const VoxelPyramid pyr = buildPyramid(p, 0.1, 2);
  const VoxelLevel& L = pyr.levels[0];
  int checked = 0;
  for (size_t v = 0; v < L.size(); ++v) {
    if (L.count[v] < 100) continue;  // skip slivers cut by the grid
    EXPECT_LE(L.eigenvalues[v](0), L.eigenvalues[v](1));
    EXPECT_LE(L.eigenvalues[v](1), L.eigenvalues[v](2));
    EXPECT_NEAR(std::sqrt(L.eigenvalues[v](0)), 0.002, 0.0006);
    EXPECT_GT(std::abs(L.normal[v].dot(n)), std::cos(3.0 * M_PI / 180));
    ++checked;
  }
  EXPECT_GT(checked, 50);
}
