// Superquadric fits recover known boxes and ellipsoids from surface samples, also from partial
// (single-view) samples and with outliers.
#include <rc/novelty/superquadric.hpp>

#include <gtest/gtest.h>

#include <random>

using namespace rc::novelty;

namespace {

Eigen::Isometry3d pose(double x, double y, double z, double yaw, double tilt) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// Points on the faces of a box of half sizes a (object frame), uniform by area, with noise;
// `visible` keeps faces whose outward normal (world) has a positive dot with `view`.
std::vector<Eigen::Vector3d> boxSurface(const Eigen::Vector3d& a, const Eigen::Isometry3d& T, int n, double noise,
                                        uint64_t seed, const Eigen::Vector3d* view = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, noise);
  std::vector<Eigen::Vector3d> out;
  const double areas[3] = {a.y() * a.z(), a.x() * a.z(), a.x() * a.y()};
  const double total = 2 * (areas[0] + areas[1] + areas[2]);
  while (int(out.size()) < n) {
    double r = (u(rng) + 1) / 2 * total;
    int face = 0;
    for (; face < 5; ++face) {
      if (r < areas[face / 2]) break;
      r -= areas[face / 2];
    }
    const int ax = face / 2;
    const double sgn = face % 2 ? -1 : 1;
    Eigen::Vector3d q(u(rng) * a.x(), u(rng) * a.y(), u(rng) * a.z());
    q(ax) = sgn * a(ax);
    Eigen::Vector3d nrm = Eigen::Vector3d::Zero();
    nrm(ax) = sgn;
    if (view && (T.linear() * nrm).dot(*view) <= 0) continue;
    out.push_back(T * q + T.linear() * nrm * g(rng));
  }
  return out;
}

std::vector<Eigen::Vector3d> ellipsoidSurface(const Eigen::Vector3d& a, const Eigen::Isometry3d& T, int n,
                                              double noise, uint64_t seed, const Eigen::Vector3d* view = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Eigen::Vector3d> out;
  while (int(out.size()) < n) {
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d q = a.cwiseProduct(d);
    const Eigen::Vector3d nrm = q.cwiseQuotient(a.cwiseProduct(a)).normalized();
    if (view && (T.linear() * nrm).dot(*view) <= 0) continue;
    out.push_back(T * q + T.linear() * nrm * noise * g(rng));
  }
  return out;
}

SuperquadricParams truthOf(const Eigen::Vector3d& a, const Eigen::Isometry3d& T, double e) {
  SuperquadricParams s;
  s.a = a, s.e1 = s.e2 = e, s.T_world_object = T;
  return s;
}

}  // namespace

TEST(Superquadric, InsideOutsideAndSurfacePointsAgree) {
  SuperquadricParams s = truthOf({0.3, 0.2, 0.1}, pose(1, 2, 0.5, 0.3, 0.2), 0.6);
  s.e2 = 1.3;
  for (double eta = -1.4; eta < 1.5; eta += 0.3)
    for (double om = -3; om < 3.1; om += 0.5) {
      const Eigen::Vector3d p = surfacePoint(s, eta, om);
      EXPECT_NEAR(insideOutside(s, p), 1.0, 1e-9);
      EXPECT_NEAR(radialDistance(s, p), 0.0, 1e-9);
    }
  EXPECT_LT(insideOutside(s, s.T_world_object.translation() + Eigen::Vector3d(0.01, 0, 0)), 1.0);
  // Radial distance of a point 0.1 m beyond a vertex of an ellipsoid, along the radius: 0.1.
  SuperquadricParams e = truthOf({0.3, 0.2, 0.1}, Eigen::Isometry3d::Identity(), 1.0);
  EXPECT_NEAR(radialDistance(e, Eigen::Vector3d(0.4, 0, 0)), 0.1, 1e-12);
}

TEST(Superquadric, RecoversABox) {
  const Eigen::Vector3d a(0.25, 0.2, 0.15);
  const auto T = pose(1.5, 0.8, 0.15, 20 * M_PI / 180, 0);
  const auto pts = boxSurface(a, T, 3000, 0.003, 1);
  const auto fit = fitSuperquadric(pts, {0.003});
  const auto e = shapeError(fit, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 3.0);
  EXPECT_LT(e.position_m, 0.01);
  EXPECT_LT(e.rotation_deg, 3.0);
  EXPECT_LT(fit.e1, 0.35);
  EXPECT_LT(fit.e2, 0.35);
  EXPECT_LT(fit.residual_m, 0.01);
}

TEST(Superquadric, RecoversAnEllipsoid) {
  const Eigen::Vector3d a(0.4, 0.25, 0.15);
  const auto T = pose(-0.5, 0.3, 0.4, -0.6, 0.4);
  const auto pts = ellipsoidSurface(a, T, 3000, 0.003, 2);
  const auto fit = fitSuperquadric(pts, {0.003});
  const auto e = shapeError(fit, truthOf(a, T, 1.0));
  EXPECT_LT(e.size_pct, 3.0);
  EXPECT_LT(e.position_m, 0.01);
  EXPECT_LT(e.rotation_deg, 3.0);
  EXPECT_NEAR(fit.e1, 1.0, 0.2);
  EXPECT_NEAR(fit.e2, 1.0, 0.2);
}

TEST(Superquadric, PartialViewOfABox) {
  // One viewpoint above and to the side: three faces seen (top and two sides), as a single scan.
  const Eigen::Vector3d a(0.25, 0.2, 0.15);
  const auto T = pose(1.5, 0.8, 0.15, 20 * M_PI / 180, 0);
  const Eigen::Vector3d view = Eigen::Vector3d(-1, -0.6, 0.8).normalized();
  const auto pts = boxSurface(a, T, 2000, 0.003, 3, &view);
  const auto fit = fitSuperquadric(pts, {0.003});
  const auto e = shapeError(fit, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 5.0);
  EXPECT_LT(e.position_m, 0.02);
  EXPECT_LT(e.rotation_deg, 5.0);
}

TEST(Superquadric, PartialViewOfAnEllipsoid) {
  const Eigen::Vector3d a(0.3, 0.3, 0.2);
  const auto T = pose(0, 0, 0.2, 0.2, 0);
  const Eigen::Vector3d view = Eigen::Vector3d(1, 0.2, 0.7).normalized();
  const auto pts = ellipsoidSurface(a, T, 2000, 0.003, 4, &view);
  const auto fit = fitSuperquadric(pts, {0.003});
  const auto e = shapeError(fit, truthOf(a, T, 1.0));
  EXPECT_LT(e.size_pct, 8.0);
  EXPECT_LT(e.position_m, 0.03);
}

TEST(Superquadric, OutliersDoNotPullTheSurface) {
  const Eigen::Vector3d a(0.25, 0.2, 0.15);
  const auto T = pose(0, 0, 0, 0.4, 0);
  auto pts = boxSurface(a, T, 2000, 0.003, 5);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 200; ++i) pts.emplace_back(u(rng), u(rng), u(rng));  // 10 % outliers
  const auto fit = fitSuperquadric(pts, {0.003});
  const auto e = shapeError(fit, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 5.0);
  EXPECT_LT(e.position_m, 0.015);
  EXPECT_LT(e.rotation_deg, 5.0);
}

TEST(Superquadric, RejectsTooFewPoints) {
  EXPECT_THROW(fitSuperquadric(std::vector<Eigen::Vector3d>(5, Eigen::Vector3d::Zero())), NoveltyError);
}
