// The detector on synthetic rooms (surface samples with noise): no change -> nothing; a box ->
// one appeared object at the box; swapped inputs -> the same box as disappeared; bad input.
#include <rc/novelty/detector.hpp>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <random>

using namespace rc::novelty;

namespace {

struct Room {
  Points pts;
  std::vector<uint8_t> on_box;
};

// Floor and four walls of a 6 x 5 x 2.5 m room sampled every 2.5 cm (with jitter), 5 mm noise;
// optionally a 0.5 x 0.4 x 0.3 m box on the floor at (1.5, 0.8), yaw 20 deg (the floor under it
// is not seen).
Room room(bool with_box, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 0.005);
  std::uniform_real_distribution<double> j(-0.0125, 0.0125);
  Room r;
  const Eigen::Vector3d c(1.5, 0.8, 0.15), half(0.25, 0.2, 0.15);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto inBox = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = R.transpose() * (p - c);
    return (q.cwiseAbs() - half).maxCoeff() < 0;
  };
  auto add = [&](Eigen::Vector3d p, const Eigen::Vector3d& n, bool box) {
    p += n * g(rng);
    r.pts.push_back(p.cast<float>());
    r.on_box.push_back(box);
  };
  const double s = 0.025;
  for (double x = -3; x < 3; x += s)
    for (double y = -2.5; y < 2.5; y += s) {
      const Eigen::Vector3d p(x + j(rng), y + j(rng), 0);
      if (with_box && inBox(p + Eigen::Vector3d(0, 0, 0.01))) continue;
      add(p, Eigen::Vector3d::UnitZ(), false);
    }
  for (double z = 0; z < 2.5; z += s) {
    for (double x = -3; x < 3; x += s) {
      add({x + j(rng), -2.5, z + j(rng)}, Eigen::Vector3d::UnitY(), false);
      add({x + j(rng), 2.5, z + j(rng)}, Eigen::Vector3d::UnitY(), false);
    }
    for (double y = -2.5; y < 2.5; y += s) {
      add({-3, y + j(rng), z + j(rng)}, Eigen::Vector3d::UnitX(), false);
      add({3, y + j(rng), z + j(rng)}, Eigen::Vector3d::UnitX(), false);
    }
  }
  if (with_box) {
    // Top and four sides.
    for (double u = -half.x(); u < half.x(); u += s / 2)
      for (double v = -half.y(); v < half.y(); v += s / 2) add(c + R * Eigen::Vector3d(u, v, half.z()), R.col(2), true);
    for (double u = -half.x(); u < half.x(); u += s / 2)
      for (double w = -half.z(); w < half.z(); w += s / 2) {
        add(c + R * Eigen::Vector3d(u, half.y(), w), R.col(1), true);
        add(c + R * Eigen::Vector3d(u, -half.y(), w), R.col(1), true);
      }
    for (double v = -half.y(); v < half.y(); v += s / 2)
      for (double w = -half.z(); w < half.z(); w += s / 2) {
        add(c + R * Eigen::Vector3d(half.x(), v, w), R.col(0), true);
        add(c + R * Eigen::Vector3d(-half.x(), v, w), R.col(0), true);
      }
  }
  return r;
}

}  // namespace

TEST(Detector, NoChangeGivesNoNovelty) {
  const Room a = room(false, 1), b = room(false, 2);
  const auto r = detectNovelty(a.pts, b.pts);
  EXPECT_EQ(r.objects.size(), 0u);
  size_t changed = 0;
  for (auto c : r.changed_current) changed += c;
  for (auto c : r.changed_reference) changed += c;
  EXPECT_EQ(changed, 0u);
  EXPECT_GT(r.reference_mixture.size(), 4u);
  EXPECT_NEAR(r.noise_sigma_m, 0.005, 0.003);
}

TEST(Detector, FindsTheBoxAndItsShape) {
  const Room a = room(false, 1), b = room(true, 3);
  const auto r = detectNovelty(a.pts, b.pts);
  ASSERT_EQ(r.objects.size(), 1u);
  const auto& o = r.objects[0];
  EXPECT_TRUE(o.appeared);
  EXPECT_LT((o.centroid.head<2>() - Eigen::Vector2d(1.5, 0.8)).norm(), 0.1);
  // Segmentation against the truth: points of the box more than 3 cm above the floor (below,
  // within 6 sigma of the 5 mm noise, the floor explains them; not scored).
  size_t tp = 0, fp = 0, fn = 0;
  for (size_t i = 0; i < b.pts.size(); ++i) {
    const bool truth = b.on_box[i] && b.pts[i].z() > 0.03;
    const bool dontcare = b.on_box[i] && !truth;
    if (dontcare) continue;
    tp += truth && r.changed_current[i];
    fp += !truth && r.changed_current[i];
    fn += truth && !r.changed_current[i];
  }
  EXPECT_GT(double(tp) / (tp + fn), 0.95);
  EXPECT_GT(double(tp) / (tp + fp), 0.95);
  ASSERT_TRUE(o.has_shape);
  std::vector<double> a_sorted = {o.shape.a.x(), o.shape.a.y(), o.shape.a.z()};
  std::sort(a_sorted.begin(), a_sorted.end());
  // The segmented points stop above that band, but the box stands on the floor (z = 0, found in
  // the current map around it), so the fit spans the whole box: its height and centre are the
  // truth's to the noise (5 mm) and the sampling (2.5 cm / 2 on the box).
  EXPECT_TRUE(o.shape.on_plane);
  EXPECT_NEAR(a_sorted[0], 0.15, 0.006);
  EXPECT_NEAR(a_sorted[1], 0.20, 0.01);
  EXPECT_NEAR(a_sorted[2], 0.25, 0.01);
  EXPECT_LT((o.shape.T_world_object.translation() - Eigen::Vector3d(1.5, 0.8, 0.15)).norm(), 0.01);
  // Without the support the old bias is back (the condition the support removes): the centre
  // is more than 1 cm too high.
  DetectorConfig free_cfg;
  free_cfg.fit_on_support = false;
  const auto rf = detectNovelty(a.pts, b.pts, free_cfg);
  ASSERT_EQ(rf.objects.size(), 1u);
  ASSERT_TRUE(rf.objects[0].has_shape);
  EXPECT_FALSE(rf.objects[0].shape.on_plane);
  EXPECT_GT(rf.objects[0].shape.T_world_object.translation().z() - 0.15, 0.01);
}

// The support of an object: the plane under it in its own map (a floor at z = 0.02, 5 mm noise),
// found to the noise; none for an object far above any plane, or without a map around it.
TEST(Detector, SupportPlaneUnderAnObject) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> g(0, 0.005);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  Points floor;
  for (int i = 0; i < 20000; ++i) floor.emplace_back(float(u(rng)), float(u(rng)), float(0.02 + g(rng)));
  // An object (its sides from 6 cm up to 30 cm) at (0.3, -0.2), and the same 0.5 m higher.
  std::vector<Eigen::Vector3d> obj, lifted;
  for (int i = 0; i < 400; ++i) {
    const double ang = 2 * M_PI * i / 400.0, z = 0.06 + 0.24 * (i % 17) / 16.0;
    obj.emplace_back(0.3 + 0.2 * std::cos(ang), -0.2 + 0.2 * std::sin(ang), z);
    lifted.push_back(obj.back() + Eigen::Vector3d(0, 0, 0.5));
  }
  SupportSettings s;
  s.sigma_m = 0.005;
  const auto pl = findSupportPlane(floor, obj, s);
  ASSERT_TRUE(pl.has_value());
  EXPECT_GT(pl->normal.z(), std::cos(0.5 * M_PI / 180));
  EXPECT_NEAR(pl->offset_m / pl->normal.z(), 0.02, 0.002);
  // A tilted floor (4 deg about y), moved by T_map: the plane follows.
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.linear() = Eigen::AngleAxisf(4.0f * float(M_PI) / 180, Eigen::Vector3f::UnitY()).toRotationMatrix();
  const auto tilted = findSupportPlane(floor, obj, s, &T);
  ASSERT_TRUE(tilted.has_value());
  EXPECT_NEAR(std::acos(tilted->normal.z()) * 180 / M_PI, 4.0, 0.3);
  EXPECT_FALSE(findSupportPlane(floor, lifted, s).has_value());
  EXPECT_FALSE(findSupportPlane(Points(100, Eigen::Vector3f(5, 5, 0)), obj, s).has_value());
  EXPECT_THROW(findSupportPlane(floor, {}, s), NoveltyError);
  SupportSettings bad = s;
  bad.max_gap_m = -1;
  EXPECT_THROW(findSupportPlane(floor, obj, bad), NoveltyError);
}

TEST(Detector, SwappedInputsGiveWhatDisappeared) {
  const Room a = room(true, 3), b = room(false, 1);
  const auto r = detectNovelty(a.pts, b.pts);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_FALSE(r.objects[0].appeared);
  EXPECT_LT((r.objects[0].centroid.head<2>() - Eigen::Vector2d(1.5, 0.8)).norm(), 0.1);
}

// Visibility (Viewpoints): a cabinet (0.6 x 0.4 x 1 m at (-2, 1.5)) stands in both rooms; the
// reference saw only the two faces turned to its viewpoint at the room's centre, the current map
// has its back and top too (scanned from elsewhere). Without the test those faces are an appeared
// object; with the reference's viewpoint (behind the box's points it has floor or wall, behind
// the cabinet's back its own front face) only the box is.
TEST(Detector, WhatTheOtherMapNeverSawIsNotAChange) {
  const Eigen::Vector3f c(-2, 1.5, 0.5), h(0.3, 0.2, 0.5);
  auto cabinet = [&](bool all_faces, Points& out) {
    const float s = 0.02f;
    for (float u = -1; u <= 1; u += s / h.y())
      for (float w = -1; w <= 1; w += s / h.z()) {
        out.push_back(c + Eigen::Vector3f(h.x(), u * h.y(), w * h.z()));    // +x, seen
        if (all_faces) out.push_back(c + Eigen::Vector3f(-h.x(), u * h.y(), w * h.z()));
      }
    for (float u = -1; u <= 1; u += s / h.x())
      for (float w = -1; w <= 1; w += s / h.z()) {
        out.push_back(c + Eigen::Vector3f(u * h.x(), -h.y(), w * h.z()));   // -y, seen
        if (all_faces) out.push_back(c + Eigen::Vector3f(u * h.x(), h.y(), w * h.z()));
      }
    if (all_faces)
      for (float u = -1; u <= 1; u += s / h.x())
        for (float v = -1; v <= 1; v += s / h.y()) out.push_back(c + Eigen::Vector3f(u * h.x(), v * h.y(), h.z()));
  };
  // A scan's map: the reference keeps only what its viewpoint sees past the cabinet (slab test).
  const Eigen::Vector3f o_ref(0, 0, 0.5);
  auto hidden = [&](const Eigen::Vector3f& p) {
    const Eigen::Vector3f d = p - o_ref;
    float t0 = 0, t1 = 0.98f;  // up to just before the point
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-9f) {
        if (std::abs(o_ref[k] - c[k]) > h[k]) return false;
        continue;
      }
      float ta = (c[k] - h[k] - o_ref[k]) / d[k], tb = (c[k] + h[k] - o_ref[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
      if (t0 > t1) return false;
    }
    return true;
  };
  Room a, b = room(true, 3);
  for (const auto& p : room(false, 1).pts)
    if (!hidden(p)) a.pts.push_back(p);
  cabinet(false, a.pts);
  const size_t b_room = b.pts.size();
  cabinet(true, b.pts);
  auto nearCabinet = [&](const NoveltyObject& o) { return (o.centroid.head<2>() - Eigen::Vector2d(-2, 1.5)).norm() < 0.5; };
  auto nearBox = [](const NoveltyObject& o) { return (o.centroid.head<2>() - Eigen::Vector2d(1.5, 0.8)).norm() < 0.1; };
  const auto plain = detectNovelty(a.pts, b.pts);
  int unseen = 0;
  for (const auto& o : plain.objects) unseen += o.appeared && nearCabinet(o);
  EXPECT_GE(unseen, 1);  // the condition the test removes is there
  Viewpoints views;
  views.reference = {o_ref};
  views.current = {Eigen::Vector3f(-1, 0, 0.5), Eigen::Vector3f(-2.8, 2.3, 1.5)};
  const auto r = detectNovelty(a.pts, b.pts, DetectorConfig{}, views);
  ASSERT_EQ(r.objects.size(), 1u);
  EXPECT_TRUE(r.objects[0].appeared);
  EXPECT_TRUE(nearBox(r.objects[0]));
  for (size_t i = b_room; i < b.pts.size(); ++i) ASSERT_EQ(r.changed_current[i], 0) << i;
  Viewpoints bad;
  bad.reference = {Eigen::Vector3f(NAN, 0, 0)};
  EXPECT_THROW(detectNovelty(a.pts, b.pts, DetectorConfig{}, bad), NoveltyError);
  bad.reference.clear();
  bad.bin_deg = 0;
  EXPECT_THROW(detectNovelty(a.pts, b.pts, DetectorConfig{}, bad), NoveltyError);
}

TEST(Detector, ResidualMisregistrationIsRemoved) {
  const Room a = room(false, 1), b = room(true, 3);
  Eigen::Isometry3f E = Eigen::Isometry3f::Identity();
  E.linear() = Eigen::AngleAxisf(0.4f * float(M_PI) / 180, Eigen::Vector3f(0.3f, 0.5f, 1).normalized()).toRotationMatrix();
  E.translation() = Eigen::Vector3f(0.012f, -0.008f, 0.01f);
  Points moved = b.pts;
  for (auto& p : moved) p = E * p;
  const auto r = detectNovelty(a.pts, moved);
  EXPECT_EQ(r.objects.size(), 1u);
  // The alignment undoes E (to a few mm over the room).
  const Eigen::Isometry3d residual = r.T_reference_current * E.cast<double>();
  EXPECT_LT(residual.translation().norm(), 0.006);
  EXPECT_LT(Eigen::AngleAxisd(residual.linear()).angle() * 180 / M_PI, 0.1);
}

TEST(Detector, ThreadCountDoesNotChangeTheResult) {
  // Both directions in parallel, parallel loops inside: one worker thread or all give the same
  // segmentation and the same mixtures, bit for bit (with a residual misregistration, so that the
  // alignment and the moved voxels are part of it).
  const Room a = room(false, 1), b = room(true, 3);
  Eigen::Isometry3f E = Eigen::Isometry3f::Identity();
  E.linear() = Eigen::AngleAxisf(0.3f * float(M_PI) / 180, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  E.translation() = Eigen::Vector3f(0.01f, 0.005f, 0);
  Points moved = b.pts;
  for (auto& p : moved) p = E * p;
  DetectorConfig cfg;
  cfg.fit_superquadrics = false;
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return detectNovelty(a.pts, moved, cfg);
  };
  const DetectionResult r1 = run(1), r4 = run(4);
  EXPECT_EQ(r1.changed_current, r4.changed_current);
  EXPECT_EQ(r1.changed_reference, r4.changed_reference);
  ASSERT_EQ(r1.objects.size(), r4.objects.size());
  EXPECT_TRUE(r1.T_reference_current.matrix() == r4.T_reference_current.matrix());
  for (const auto* pair : {&r1.reference_mixture, &r1.current_mixture}) {
    const Mixture& m4 = pair == &r1.reference_mixture ? r4.reference_mixture : r4.current_mixture;
    ASSERT_EQ(pair->size(), m4.size());
    for (size_t j = 0; j < m4.size(); ++j) {
      EXPECT_EQ(pair->components[j].weight, m4.components[j].weight);
      EXPECT_EQ(pair->components[j].mean, m4.components[j].mean);
      EXPECT_EQ(pair->components[j].cov, m4.components[j].cov);
    }
  }
}

TEST(Detector, RejectsBadInput) {
  Points few(10, Eigen::Vector3f::Zero());
  const Room a = room(false, 1);
  EXPECT_THROW(detectNovelty(few, a.pts), NoveltyError);
  EXPECT_THROW(detectNovelty(a.pts, few), NoveltyError);
  DetectorConfig bad;
  bad.voxel_m = -1;
  EXPECT_THROW(detectNovelty(a.pts, a.pts, bad), NoveltyError);
  bad = DetectorConfig{};
  bad.mahalanobis_k = std::nan("");
  EXPECT_THROW(detectNovelty(a.pts, a.pts, bad), NoveltyError);
  Points nan_pts = a.pts;
  for (size_t i = 0; i < nan_pts.size(); i += 7) nan_pts[i].x() = std::nanf("");
  EXPECT_NO_THROW(detectNovelty(a.pts, nan_pts));
}
