// components/novelty: its Slice <-> library conversions. Points from a flat xyz sequence and the
// report's novelties back to xyz are exact (floats copied, not computed); refused inputs name the
// argument; data files stay inside the data folder.
#include "conversions.hpp"

#include <rc/runtime/pose.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace nc = rc::novelty_component;

namespace {

rc::FloatSeq grid(int n) {
  rc::FloatSeq xyz;
  for (int i = 0; i < n; ++i) xyz.insert(xyz.end(), {0.1f * float(i), -2.5f + 0.01f * float(i), 1.0f / float(i + 3)});
  return xyz;
}

std::string argumentOf(const rc::FloatSeq& xyz) {
  try {
    nc::pointsFromXyz(xyz, "xyz");
  } catch (const rc::InvalidArgument& e) {
    return e.argument + ": " + e.reason;
  }
  return "";
}

}  // namespace

TEST(NoveltyComponentConversions, PointsFromXyzAndBackAreExact) {
  const rc::FloatSeq xyz = grid(60);
  const rc::novelty::Points p = nc::pointsFromXyz(xyz, "xyz");
  ASSERT_EQ(p.size(), 60u);
  EXPECT_EQ(p[7].x(), xyz[21]);
  EXPECT_EQ(p[7].z(), xyz[23]);

  rc::novelty::DetectionResult r;
  rc::novelty::NoveltyObject o;
  o.points = p;
  o.centroid = Eigen::Vector3d(1.25, -0.5, 0.75);
  r.objects.push_back(o);
  r.emd = 0.125;
  const rc::NoveltyReport rep = nc::reportToSlice(r, 42, 1000, 60);
  ASSERT_EQ(rep.novelties.size(), 1u);
  EXPECT_EQ(rep.novelties[0].xyz, xyz);  // bit for bit
  const rc::novelty::Points back = nc::pointsFromXyz(rep.novelties[0].xyz, "xyz");
  for (size_t i = 0; i < p.size(); ++i) EXPECT_EQ(back[i], p[i]) << i;
}

TEST(NoveltyComponentConversions, ReportCarriesCountsShapeAndIds) {
  rc::novelty::DetectionResult r;
  r.emd = 0.03125;
  r.seconds = 1.5;
  r.reference_mixture.components.resize(4);
  r.current_mixture.components.resize(6);
  rc::novelty::NoveltyObject a;  // no shape fitted
  a.points = {Eigen::Vector3f(1, 2, 3)};
  a.centroid = Eigen::Vector3d(1, 2, 3);
  rc::novelty::NoveltyObject b;  // a disappeared object with a fitted shape
  b.appeared = false;
  b.points = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0)};
  b.has_shape = true;
  b.shape.a = Eigen::Vector3d(0.5, 0.25, 0.125);
  b.shape.e1 = 0.3, b.shape.e2 = 1.7;
  b.shape.T_world_object.translation() << 4, 5, 6;
  b.shape.residual_m = 0.004;
  r.objects = {a, b};
  const rc::NoveltyReport rep = nc::reportToSlice(r, 123456, 1000, 900);
  EXPECT_EQ(rep.stampUs, 123456);
  EXPECT_EQ(rep.referencePoints, 1000);
  EXPECT_EQ(rep.currentPoints, 900);
  EXPECT_EQ(rep.referenceComponents, 4);
  EXPECT_EQ(rep.currentComponents, 6);
  EXPECT_EQ(rep.emd, 0.03125);
  EXPECT_EQ(rep.seconds, 1.5);
  ASSERT_EQ(rep.novelties.size(), 2u);
  EXPECT_EQ(rep.novelties[0].id, 0);
  EXPECT_TRUE(rep.novelties[0].appeared);
  EXPECT_EQ(rep.novelties[0].points, 1);
  EXPECT_EQ(rep.novelties[0].cy, 2.0);
  EXPECT_EQ(rep.novelties[0].shape.residual, -1);  // no shape
  EXPECT_EQ(rep.novelties[1].id, 1);
  EXPECT_FALSE(rep.novelties[1].appeared);
  EXPECT_EQ(rep.novelties[1].shape.a2, 0.25);
  EXPECT_EQ(rep.novelties[1].shape.e2, 1.7);
  EXPECT_EQ(rep.novelties[1].shape.residual, 0.004);
  EXPECT_EQ(rc::runtime::fromSlice(rep.novelties[1].shape.worldFromObject).translation(), Eigen::Vector3d(4, 5, 6));
}

TEST(NoveltyComponentConversions, RefusedInputsNameTheArgument) {
  rc::FloatSeq xyz = grid(60);
  xyz.pop_back();
  EXPECT_EQ(argumentOf(xyz), "xyz: length 179 is not a multiple of 3");
  EXPECT_EQ(argumentOf(grid(49)), "xyz: fewer than 50 points");
  xyz = grid(60);
  xyz[3 * 10 + 1] = NAN;
  EXPECT_EQ(argumentOf(xyz), "xyz: point 10 is not finite");
}

TEST(NoveltyComponentConversions, DataFilesStayInTheDataFolder) {
  EXPECT_EQ(nc::dataFile("/data", "map.ply"), "/data/map.ply");
  for (const std::string bad : {"../map.ply", "/etc/map.ply", "map.txt"}) {
    try {
      nc::dataFile("/data", bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const rc::InvalidArgument& e) {
      EXPECT_EQ(e.argument, "fileName") << bad;
    }
  }
}
