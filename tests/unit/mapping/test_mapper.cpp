// The mapping pipeline with rc_registration's ICP on a synthetic furnished room: each sweep is
// the room's surfaces within range of the sensor, with range noise, placed in the world with a
// drifting odometry; the estimated poses are compared with the truth.
#include <rc/mapping/map_io.hpp>
#include <rc/mapping/mapper.hpp>

#include <rc/io/cloud.hpp>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

using namespace rc::mapping;

namespace {

Eigen::Isometry3d pose2d(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() << x, y, 0;
  return T;
}

// Points on axis-aligned box surfaces (world), 6 cm apart, with a temperature per box.
struct Room {
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> temp;
  void box(Eigen::Vector3f lo, Eigen::Vector3f hi, float t, bool inside_only = false) {
    const float step = 0.06f;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
        for (float u = lo[a1]; u <= hi[a1]; u += step)
          for (float v = lo[a2]; v <= hi[a2]; v += step) {
            Eigen::Vector3f p;
            p[axis] = side ? hi[axis] : lo[axis];
            p[a1] = u;
            p[a2] = v;
            pts.push_back(p);
            temp.push_back(t);
          }
      }
    (void)inside_only;
  }
};

Room makeRoom() {
  Room r;
  r.box({-3, -2, 0}, {3, 2, 2.5f}, 20.0f);            // walls, floor, ceiling
  r.box({1.0f, 1.2f, 0}, {2.0f, 2.0f, 0.8f}, 30.0f);   // a desk
  r.box({-2.5f, -1.8f, 0}, {-1.9f, -1.2f, 1.6f}, 20.0f);  // a cupboard
  r.box({0.3f, -1.9f, 0}, {0.5f, -1.5f, 0.5f}, 36.0f);  // a warm box
  r.box({-1.0f, 1.6f, 0.9f}, {-0.2f, 2.0f, 1.4f}, 45.0f);  // a radiator on the wall
  return r;
}

Sweep makeSweep(const Room& room, int id, const Eigen::Isometry3d& truth, const Eigen::Isometry3d& odo, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.0f, 0.003f);
  Sweep s;
  s.sweep_id = id;
  s.start_us = 1'000'000 + int64_t(id) * 10'000'000;
  s.end_us = s.start_us + 4'000'000;
  s.T_world_robot_start = odo;
  s.T_world_robot_end = odo;
  const Eigen::Isometry3f T_rw = truth.inverse().cast<float>();
  const Eigen::Isometry3f T_odo = odo.cast<float>();
  const Eigen::Vector3f sensor(0.1f, 0, 0.45f);
  for (size_t i = 0; i < room.pts.size(); ++i) {
    Eigen::Vector3f p = T_rw * room.pts[i];
    const Eigen::Vector3f ray = p - sensor;
    if (ray.norm() > 4.5f) continue;
    p += ray.normalized() * noise(rng);
    s.xyz_world.push_back(T_odo * p);
    s.rgb.insert(s.rgb.end(), {uint8_t(100), uint8_t(110), uint8_t(120)});
    s.temperature_c.push_back(room.temp[i]);
    s.flags.push_back(rc::io::FlagRgb | rc::io::FlagTemperature);
  }
  return s;
}

double angleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / M_PI;
}

struct SimRun {
  std::vector<Eigen::Isometry3d> truth;
  std::vector<Sweep> sweeps;
};

// A loop through the room with odometry that over-turns by 3 % plus 0.03 rad and over-runs by 2 %.
SimRun makeRun(int n, double turn_per_step) {
  const Room room = makeRoom();
  std::mt19937 rng(11);
  SimRun r;
  Eigen::Isometry3d odo = pose2d(-1.5, 0, 0);
  Eigen::Isometry3d truth = odo;
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      const Eigen::Isometry3d step = pose2d(0.25, 0, turn_per_step);
      const Eigen::Isometry3d step_odo = pose2d(0.25 * 1.02, 0, turn_per_step * 1.03 + 0.03);
      truth = truth * step;
      odo = odo * step_odo;
    }
    r.truth.push_back(truth);
    r.sweeps.push_back(makeSweep(room, i + 1, truth, odo, rng));
  }
  return r;
}

std::vector<Eigen::Isometry3d> mapRun(const SimRun& r, MapperMode mode, Mapper** keep = nullptr,
                                      const RegistrationSettings& reg = {}) {
  MapperConfig cfg;
  cfg.mode = mode;
  cfg.registration = reg;
  cfg.loop_min_gap = 3;
  static std::unique_ptr<Mapper> last;
  last = std::make_unique<Mapper>(cfg, mode == MapperMode::Odometry ? nullptr : makeRegistrar(cfg.registration));
  for (const auto& s : r.sweeps) last->addSweep(s);
  if (keep) *keep = last.get();
  std::vector<Eigen::Isometry3d> out;
  for (const auto& p : last->poses()) out.push_back(p.T_world_robot);
  return out;
}

}  // namespace

TEST(Mapper, OdometryModeReproducesOdometry) {
  const SimRun r = makeRun(5, 0.2);
  const auto est = mapRun(r, MapperMode::Odometry);
  ASSERT_EQ(est.size(), 5u);
  for (size_t i = 0; i < est.size(); ++i)
    EXPECT_LT((est[i].matrix() - r.sweeps[i].T_world_robot_start.matrix()).norm(), 1e-9);
  // ... which drifts: the test below must beat this.
  EXPECT_GT((est.back().translation() - r.truth.back().translation()).norm(), 0.05);
}

TEST(Mapper, IcpOdometryRemovesTheOdometryError) {
  const SimRun r = makeRun(6, 0.2);
  Mapper* m = nullptr;
  const auto est = mapRun(r, MapperMode::IcpOdometry, &m);
  for (size_t i = 0; i < est.size(); ++i) {
    EXPECT_LT((est[i].translation() - r.truth[i].translation()).norm(), 0.01) << "sweep " << i;
    EXPECT_LT(angleDeg(est[i], r.truth[i]), 0.3) << "sweep " << i;
  }
  EXPECT_EQ(m->keyframes(), 6);
  ASSERT_TRUE(m->lastReport().has_value());
  EXPECT_TRUE(m->lastReport()->accepted);
  EXPECT_GT(m->lastReport()->outcome.fitness, 0.8);
  // The Hessian is an information: symmetric, positive definite in this well-constrained room.
  const Matrix6d H = m->lastReport()->outcome.hessian;
  EXPECT_LT((H - H.transpose()).norm(), 1e-6 * H.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix6d>(H).eigenvalues().minCoeff(), 0.0);
  // The map keeps the warm box's temperature.
  const MapPoints& map = m->map();
  ASSERT_GT(map.size(), 1000u);
  bool warm = false;
  for (size_t i = 0; i < map.size(); ++i)
    if (map.xyz[i].x() > 0.3f && map.xyz[i].x() < 0.5f && map.xyz[i].y() > -1.9f && map.xyz[i].y() < -1.5f && map.xyz[i].z() > 0.45f &&
        map.xyz[i].z() < 0.55f)
      warm = warm || std::abs(map.temperature_c[i] - 36.0f) < 0.01f;
  EXPECT_TRUE(warm);
}

// The same run with GICP, and with the fixed coarse-to-fine stages instead of the adaptive gate.
TEST(Mapper, IcpOdometryWithGicpAndWithStagedGates) {
  const SimRun r = makeRun(6, 0.2);
  RegistrationSettings gicp;
  gicp.method = "gicp";
  RegistrationSettings staged;
  staged.adaptive_gate = false;
  staged.max_correspondence_m = 0.25;
  for (const RegistrationSettings& reg : {gicp, staged}) {
    const auto est = mapRun(r, MapperMode::IcpOdometry, nullptr, reg);
    for (size_t i = 0; i < est.size(); ++i) {
      EXPECT_LT((est[i].translation() - r.truth[i].translation()).norm(), 0.01) << reg.method << " sweep " << i;
      EXPECT_LT(angleDeg(est[i], r.truth[i]), 0.3) << reg.method << " sweep " << i;
    }
  }
  RegistrationSettings bad;
  bad.adaptive_gate = false;  // a staged gate needs a last stage > 0
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.adaptive_gate = true;
  bad.method = "ndt";
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Mapper, IcpAloneHoldsLargeTurnsWithoutOdometry) {
  // 0.6 rad per step: mode icp uses no odometry at all (the odometry here is wrong by 3 %).
  const SimRun r = makeRun(4, 0.6);
  const auto est = mapRun(r, MapperMode::Icp);
  for (size_t i = 0; i < est.size(); ++i) {
    EXPECT_LT((est[i].translation() - r.truth[i].translation()).norm(), 0.01) << "sweep " << i;
    EXPECT_LT(angleDeg(est[i], r.truth[i]), 0.3) << "sweep " << i;
  }
}

TEST(Mapper, LoopModeClosesLoopsAndStaysOnTruth) {
  // A full circle of 9 steps: the last sweeps see the first place again.
  const SimRun r = makeRun(10, 2 * M_PI / 9);
  Mapper* m = nullptr;
  const auto est = mapRun(r, MapperMode::IcpOdometryLoop, &m);
  EXPECT_GT(m->loopClosures(), 0);
  for (size_t i = 0; i < est.size(); ++i) EXPECT_LT((est[i].translation() - r.truth[i].translation()).norm(), 0.01) << "sweep " << i;
  int loops = 0;
  for (const auto& e : m->graph().edges()) loops += e.kind == EdgeKind::Loop;
  EXPECT_EQ(loops, m->loopClosures());
}

// Tracks that slip within a sweep (a flipper on an edge: the base moves at 40 % of the track
// speed for a second, as the simulator's edge_traction): fusion placed every point by the
// odometry at its stamp, so the sweep's later part lies 9 cm ahead of where it was. Known
// answer: the room's true surfaces and the true start pose.
namespace {

// Distance from p to the nearest face of the room's boxes (closed form per box).
double roomDistance(const Eigen::Vector3d& p) {
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes = {
      {{-3, -2, 0}, {3, 2, 2.5}}, {{1.0, 1.2, 0}, {2.0, 2.0, 0.8}}, {{-2.5, -1.8, 0}, {-1.9, -1.2, 1.6}},
      {{0.3, -1.9, 0}, {0.5, -1.5, 0.5}}, {{-1.0, 1.6, 0.9}, {-0.2, 2.0, 1.4}}};
  double best = 1e9;
  for (const auto& [lo, hi] : boxes) {
    const Eigen::Vector3d out = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
    const double d = out.norm() > 0 ? out.norm() : std::min((p - lo).minCoeff(), (hi - p).minCoeff());
    best = std::min(best, d);
  }
  return best;
}

struct SlipRun {
  std::vector<Sweep> sweeps;
  std::vector<Eigen::Isometry3d> truth_start;
};

// Sweeps of 4 s along +x at 0.15 m/s, each point at a random stamp (a rotating laser's line sees
// most azimuths, so every second of a sweep holds surfaces all round). In sweep `slip_sweep`
// the base moves at 40 % of the track speed over [1.5, 2.5) s.
SlipRun makeSlipRun(int n, int slip_sweep) {
  const Room room = makeRoom();
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  std::uniform_real_distribution<double> stamp(0.0, 4.0);
  const double v = 0.15, T = 4.0;
  SlipRun r;
  double x_true = -1.6;  // the start of each sweep: odometry and truth agree there (a fresh start)
  for (int k = 0; k < n; ++k) {
    const bool slips = k == slip_sweep;
    const bool moves = k > 0;  // the first sweep is taken standing
    auto true_x = [&](double t) { return x_true + (moves ? v * t - (slips ? 0.6 * v * std::clamp(t - 1.5, 0.0, 1.0) : 0.0) : 0.0); };
    auto odo_x = [&](double t) { return x_true + (moves ? v * t : 0.0); };
    Sweep s;
    s.sweep_id = k + 1;
    s.start_us = 1'000'000 + int64_t(k) * 5'000'000;
    s.end_us = s.start_us + int64_t(T * 1e6);
    s.T_world_robot_start = pose2d(odo_x(0), 0, 0);
    s.T_world_robot_end = pose2d(odo_x(T), 0, 0);
    const Eigen::Vector3f sensor(0.1f, 0, 0.45f);
    for (size_t i = 0; i < room.pts.size(); ++i) {
      const double t = stamp(rng);
      Eigen::Vector3f p = room.pts[i] - Eigen::Vector3f(float(true_x(t)), 0, 0);  // the robot frame at t
      const Eigen::Vector3f ray = p - sensor;
      if (ray.norm() > 4.5f) continue;
      p += ray.normalized() * noise(rng);
      s.xyz_world.push_back(p + Eigen::Vector3f(float(odo_x(t)), 0, 0));
      s.temperature_c.push_back(room.temp[i]);
      s.stamps_us.push_back(s.start_us + int64_t(t * 1e6));
    }
    r.sweeps.push_back(std::move(s));
    r.truth_start.push_back(pose2d(true_x(0), 0, 0));
    x_true = true_x(T);
  }
  return r;
}

struct SlipResult {
  double off_share = 0;   // map voxels > 2 cm from the true surfaces
  double start_error_m = 0;  // the slipping sweep's start pose
  std::vector<bool> deskewed;
};

SlipResult mapSlipRun(const SlipRun& r, bool deskew) {
  MapperConfig cfg;
  cfg.mode = MapperMode::IcpOdometry;
  cfg.deskew.enabled = deskew;
  Mapper m(cfg, makeRegistrar(cfg.registration));
  SlipResult out;
  for (const auto& s : r.sweeps) out.deskewed.push_back(m.addSweep(s).deskewed);
  const MapPoints& map = m.map();
  size_t off = 0;
  for (const auto& p : map.xyz) off += roomDistance(p.cast<double>()) > 0.02;
  out.off_share = double(off) / double(map.size());
  out.start_error_m = (m.poses()[2].T_world_robot.translation() - r.truth_start[2].translation()).norm();
  return out;
}

}  // namespace

TEST(Mapper, DeskewUndoesTrackSlipWithinASweep) {
  const SlipRun r = makeSlipRun(4, 2);
  const SlipResult rigid = mapSlipRun(r, false), bent = mapSlipRun(r, true);
  // Rigid sweeps: the slipping one doubles the walls across the motion (9 cm apart; ICP puts
  // the sweep between). Every voxel of those walls from that sweep is off.
  // (measured: 9.1 % of the voxels off, the start pose 4.4 cm off)
  EXPECT_GT(rigid.off_share, 0.05);
  EXPECT_GT(rigid.start_error_m, 0.02);
  // Deskewed: the map lies on the surfaces (3 mm range noise; voxel means within 2 cm), and
  // only the slipping sweep was corrected (the standing one and the clean moving ones kept
  // their shape: their slices found no correction that fits better).
  // (measured: no voxel off, the start pose 0.5 mm off)
  EXPECT_LT(bent.off_share, 0.005);
  EXPECT_LT(bent.start_error_m, 0.005);
  EXPECT_EQ(bent.deskewed, (std::vector<bool>{false, false, true, false}));
}

// Two keyframe sweeps of one wall, the first with a temperature (30 degC), the second 2 cm
// behind it without one (the camera looked elsewhere): the map's surface rule gives every voxel
// of the second the first's temperature; switched off, half the map has none.
TEST(Mapper, MapGivesASurfaceSeenInOneSweepItsTemperatureInTheOther) {
  auto wall = [](int id, double x, double y_robot, float t) {
    Sweep s;
    s.sweep_id = id;
    s.start_us = 1000000 * id;
    s.end_us = s.start_us + 500000;
    s.T_world_robot_start.translation() << 0, y_robot, 0;
    s.T_world_robot_end = s.T_world_robot_start;
    for (int iy = -30; iy < 30; ++iy)
      for (int iz = -30; iz < 30; ++iz) {
        s.xyz_world.emplace_back(float(x), 0.01f * iy + 0.005f, 0.01f * iz + 0.005f);
        s.temperature_c.push_back(t);
      }
    return s;
  };
  for (const bool rule : {true, false}) {
    MapperConfig cfg;
    cfg.mode = MapperMode::Odometry;
    cfg.surface_temperature.enabled = rule;
    Mapper m(cfg, nullptr);
    m.addSweep(wall(0, 2.99, 0.0, 30.0f));
    const AddResult r = m.addSweep(wall(1, 3.01, 0.2, NAN));  // moved 0.2 m: a keyframe
    ASSERT_TRUE(r.pose.keyframe);
    const MapPoints& map = m.map();
    ASSERT_EQ(map.size(), 800u);  // 20 x 20 voxels of 3 cm per sweep, on two layers
    size_t warm = 0;
    for (size_t i = 0; i < map.size(); ++i)
      if (std::isfinite(map.temperature_c[i])) {
        ++warm;
        EXPECT_FLOAT_EQ(map.temperature_c[i], 30.0f);
      }
    EXPECT_EQ(warm, rule ? 800u : 400u);
    EXPECT_EQ(map.surfaceTemperatures(), rule ? 400u : 0u);
  }
}

TEST(Mapper, BadSweepsAreRefusedAndLeaveTheMapperUnchanged) {
  MapperConfig cfg;
  cfg.mode = MapperMode::Odometry;
  Mapper m(cfg, nullptr);
  Sweep empty;
  EXPECT_THROW(m.addSweep(empty), MappingError);
  EXPECT_EQ(m.sweepsAdded(), 0);
  Sweep s;
  s.xyz_world.assign(20, Eigen::Vector3f(1, 0, 0));
  s.start_us = 100;
  s.end_us = 50;  // ends before it starts
  EXPECT_THROW(m.addSweep(s), MappingError);
  cfg.mode = MapperMode::Icp;
  EXPECT_THROW(Mapper(cfg, nullptr), std::invalid_argument);
  cfg.map_voxel_m = 0;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  cfg.map_voxel_m = 0.03;
  cfg.deskew.slice_s = 0;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  cfg.deskew.slice_s = 1;
  cfg.deskew.min_rmse_gain = 1;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  cfg.deskew.min_rmse_gain = 0.05;
  cfg.deskew.recent_sweeps = 0;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  cfg.deskew.recent_sweeps = 5;
  cfg.surface_temperature.normal_tolerance_m = -1;
  EXPECT_THROW(cfg.validate(), std::invalid_argument);
  Sweep bad_stamps;
  bad_stamps.xyz_world.assign(20, Eigen::Vector3f(1, 0, 0));
  bad_stamps.stamps_us.assign(19, 0);
  EXPECT_THROW(bad_stamps.validate(), MappingError);
  EXPECT_THROW(parseMode("slam"), std::invalid_argument);
}

TEST(MapIo, PlyAndPcdWithTemperature) {
  MapPoints m;
  m.voxel_m = 0.05f;
  m.xyz = {{1, 2, 3}};
  m.rgb = {9, 8, 7};
  m.temperature_c = {33.5f};
  m.count = {4};
  const auto dir = std::filesystem::temp_directory_path() / ("rc_mapio_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  saveMap((dir / "m.ply").string(), m);
  saveMap((dir / "m.PCD").string(), m);
  const rc::io::Cloud c = rc::io::readPly((dir / "m.ply").string());
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FLOAT_EQ((*c.find("temperature"))[0], 33.5f);
  EXPECT_EQ(c.red[0], 9);
  EXPECT_NE(c.comment.find("rc-map 1"), std::string::npos);
  EXPECT_TRUE(std::filesystem::file_size(dir / "m.PCD") > 0);
  EXPECT_THROW(saveMap((dir / "m.txt").string(), m), MappingError);
  std::filesystem::remove_all(dir);
}

TEST(MapIo, PosesJsonKeepsItsSchemaAndNineDigits) {
  SweepPose p;
  p.sweep_id = 3;
  p.stamp_us = 12345678901;
  p.keyframe = true;
  p.T_world_robot = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ());  // cos 0.1 = 0.99500416527...
  p.T_world_robot.translation() << 1.0 / 3.0, -2, 0;
  const std::string s = posesJson({p}, "icp_odometry", 1, 0).dump();
  EXPECT_EQ(s,
            "{\n  \"mode\": \"icp_odometry\",\n  \"keyframes\": 1,\n  \"loop_closures\": 0,\n  \"sweeps\": [\n"
            "    {\n      \"sweep_id\": 3,\n      \"stamp_us\": 12345678901,\n      \"keyframe\": true,\n"
            "      \"T_world_robot\": [0.995004165, -0.0998334166, 0, 0.333333333, 0.0998334166, 0.995004165, 0, -2, 0, 0, "
            "1, 0],\n      \"T_world_robot_odometry\": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]\n    }\n  ]\n}");
}
