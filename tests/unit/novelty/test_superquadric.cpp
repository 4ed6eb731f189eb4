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

// Objects standing on a plane, seen as a laser map sees them: from one side and above, and without
// their lowest band (within a few noise sigma of the floor the detector cannot tell them from it).
namespace {

// Points of `pts` higher than `band` above the plane n . x = d.
std::vector<Eigen::Vector3d> aboveBand(const std::vector<Eigen::Vector3d>& pts, const SupportPlane& pl, double band) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : pts)
    if (pl.normal.dot(p) - pl.offset_m > band) out.push_back(p);
  return out;
}

// Side and top of an upright cylinder (radius r, height h, base centre b, axis n), with noise.
std::vector<Eigen::Vector3d> cylinderSurface(double r, double h, const Eigen::Vector3d& b, const Eigen::Vector3d& n,
                                             int count, double noise, uint64_t seed, const Eigen::Vector3d& view) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, noise);
  const Eigen::Vector3d x = n.unitOrthogonal(), y = n.cross(x);
  std::vector<Eigen::Vector3d> out;
  const double side = 2 * M_PI * r * h, top = M_PI * r * r;
  while (int(out.size()) < count) {
    const double phi = 2 * M_PI * u(rng);
    const Eigen::Vector3d radial = std::cos(phi) * x + std::sin(phi) * y;
    Eigen::Vector3d p, nrm;
    if (u(rng) * (side + top) < side) {
      p = b + r * radial + n * h * u(rng), nrm = radial;
    } else {
      p = b + std::sqrt(u(rng)) * r * radial + n * h, nrm = n;
    }
    if (nrm.dot(view) <= 0) continue;
    out.push_back(p + nrm * g(rng));
  }
  return out;
}

}  // namespace

TEST(Superquadric, OnAPlaneABoxWithoutItsLowestBandKeepsItsHeight) {
  // The box of the novelty scenes (0.5 x 0.4 x 0.3 m, yaw 20 deg) on the floor z = 0, seen from
  // the side and above (top and two sides), its lowest 4 cm missing.
  const Eigen::Vector3d a(0.25, 0.2, 0.15);
  const auto T = pose(1.5, 0.8, 0.15, 20 * M_PI / 180, 0);
  const Eigen::Vector3d view = Eigen::Vector3d(-1, -0.6, 0.5).normalized();
  const SupportPlane floor;  // z = 0
  const auto pts = aboveBand(boxSurface(a, T, 2500, 0.003, 7, &view), floor, 0.04);
  // The condition: a free fit sees a box 26 cm high whose centre is 2 cm up (the middle of the
  // seen 0.04 .. 0.30 m).
  const auto free_fit = fitSuperquadric(pts, {0.003});
  const auto ef = shapeError(free_fit, truthOf(a, T, 0.1));
  EXPECT_GT(ef.position_m, 0.012);
  EXPECT_FALSE(free_fit.on_plane);
  // On the plane: the lowest point on z = 0, so the height and the centre are the truth's.
  const auto fit = fitSuperquadricOnPlane(pts, floor, {0.003});
  EXPECT_TRUE(fit.on_plane);
  const auto e = shapeError(fit, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 2.0);
  EXPECT_LT(e.position_m, 0.006);
  EXPECT_LT(e.rotation_deg, 2.0);
  EXPECT_NEAR(fit.T_world_object.translation().z(), 0.15, 0.004);
  EXPECT_LT(fit.residual_m, 0.006);
  // fitObjectShape prefers it: it explains the points as well as the free fit.
  const auto chosen = fitObjectShape(pts, &floor, {0.003});
  EXPECT_TRUE(chosen.on_plane);
  EXPECT_LT(shapeError(chosen, truthOf(a, T, 0.1)).position_m, 0.006);
}

TEST(Superquadric, OnATiltedPlaneTheBoxStandsAlongItsNormal) {
  // A table top tilted 6 deg about x, 0.7 m high; the box stands on it (its z axis along the
  // normal). Which object axis is vertical is found too: here the long one (the box on its end).
  SupportPlane table;
  table.normal = Eigen::AngleAxisd(6 * M_PI / 180, Eigen::Vector3d::UnitX()) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d base(0.3, -0.2, 0.0);
  table.offset_m = table.normal.dot(base + Eigen::Vector3d(0, 0, 0.7));
  const Eigen::Vector3d a(0.1, 0.08, 0.2);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), table.normal).toRotationMatrix() *
               Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // The centre a3 above the plane along the normal.
  const Eigen::Vector3d on_plane = base + Eigen::Vector3d(0, 0, 0.7) -
                                   table.normal * (table.normal.dot(base + Eigen::Vector3d(0, 0, 0.7)) - table.offset_m);
  T.translation() = on_plane + table.normal * a.z();
  const Eigen::Vector3d view = Eigen::Vector3d(0.8, -1, 0.9).normalized();
  const auto pts = aboveBand(boxSurface(a, T, 2000, 0.002, 8, &view), table, 0.03);
  const auto fit = fitSuperquadricOnPlane(pts, table, {0.002});
  const auto e = shapeError(fit, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 2.5);
  EXPECT_LT(e.position_m, 0.005);
  EXPECT_LT(e.rotation_deg, 2.0);
}

TEST(Superquadric, OnAPlaneCylinderAndBall) {
  const SupportPlane floor;
  {
    // The bin of the novelty scenes: r 0.2 m, 0.5 m high, its lowest 4 cm missing. Truth as a
    // superquadric: a = (r, r, h/2), e1 -> 0 (flat ends), e2 = 1 (round section).
    const auto pts = aboveBand(cylinderSurface(0.2, 0.5, {1.3, 0.7, 0}, Eigen::Vector3d::UnitZ(), 2500, 0.003, 9,
                                               Eigen::Vector3d(-1, -0.8, 0.4).normalized()),
                               floor, 0.04);
    SuperquadricParams truth;
    truth.a = Eigen::Vector3d(0.2, 0.2, 0.25);
    truth.e1 = 0.1, truth.e2 = 1;
    truth.T_world_object.translation() = Eigen::Vector3d(1.3, 0.7, 0.25);
    const auto fit = fitSuperquadricOnPlane(pts, floor, {0.003});
    const auto e = shapeError(fit, truth);
    EXPECT_LT(e.size_pct, 2.5);
    EXPECT_LT(e.position_m, 0.008);
    EXPECT_LT(e.rotation_deg, 2.0);  // the axis (the one size that differs)
    EXPECT_LT(fit.e1, 0.4);
    EXPECT_GT(fit.e2, 0.7);
  }
  {
    // A ball of r 0.25 m resting on the floor (touching it in one point).
    const Eigen::Vector3d a = Eigen::Vector3d::Constant(0.25);
    const auto T = pose(1.4, 0.6, 0.25, 0, 0);
    const Eigen::Vector3d view = Eigen::Vector3d(-1, -0.7, 0.3).normalized();
    const auto pts = aboveBand(ellipsoidSurface(a, T, 2500, 0.003, 10, &view), floor, 0.04);
    const auto fit = fitSuperquadricOnPlane(pts, floor, {0.003});
    const auto e = shapeError(fit, truthOf(a, T, 1.0));
    EXPECT_LT(e.size_pct, 3.0);
    EXPECT_LT(e.position_m, 0.01);
  }
}

TEST(Superquadric, ATiltedObjectKeepsItsFreeFit) {
  // A box leaning 25 deg (resting on an edge, not on a face): no fit with an axis along the
  // floor's normal explains it, so fitObjectShape returns the free fit, which does.
  const Eigen::Vector3d a(0.25, 0.2, 0.15);
  const auto T = pose(0.5, 0.2, 0.25, 0.3, 25 * M_PI / 180);
  const Eigen::Vector3d view = Eigen::Vector3d(-1, -0.6, 0.7).normalized();
  const SupportPlane floor;
  const auto pts = boxSurface(a, T, 2500, 0.003, 11, &view);
  const auto on = fitSuperquadricOnPlane(pts, floor, {0.003});
  const auto chosen = fitObjectShape(pts, &floor, {0.003});
  EXPECT_GT(on.residual_m, 0.01);  // the condition: upright on the floor, it fits badly
  EXPECT_FALSE(chosen.on_plane);
  const auto e = shapeError(chosen, truthOf(a, T, 0.1));
  EXPECT_LT(e.size_pct, 5.0);
  EXPECT_LT(e.position_m, 0.02);
  EXPECT_LT(e.rotation_deg, 5.0);
}

TEST(Superquadric, RejectsABadSupportPlane) {
  const auto pts = boxSurface({0.2, 0.2, 0.2}, pose(0, 0, 0.2, 0, 0), 200, 0.003, 12);
  SupportPlane bad;
  bad.normal = Eigen::Vector3d(0, 0, 2);
  EXPECT_THROW(fitSuperquadricOnPlane(pts, bad), NoveltyError);
  bad.normal = Eigen::Vector3d::UnitZ(), bad.offset_m = NAN;
  EXPECT_THROW(fitSuperquadricOnPlane(pts, bad), NoveltyError);
  EXPECT_THROW(fitSuperquadricOnPlane(std::vector<Eigen::Vector3d>(5, Eigen::Vector3d::Zero()), SupportPlane{}), NoveltyError);
}
