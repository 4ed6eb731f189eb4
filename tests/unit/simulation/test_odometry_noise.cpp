// Simulated odometry: noise off it equals the truth; systematic errors against closed forms;
// noise on, over many seeds, the drift statistics match the configured noise; seeds reproduce.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/odometry.hpp>
#include <rc/simulation/robot.hpp>
#include <rc/simulation/scene.hpp>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace {

using rc::sim::Gyro3DOdometryConfig;
using rc::sim::Gyro3DOdometrySim;
using rc::sim::GyroConfig;
using rc::sim::GyroSim;
using rc::sim::NoiseStream;
using rc::sim::Path;
using rc::sim::RobotConfig;
using rc::sim::RobotSim;
using rc::sim::RobotState;
using rc::sim::Scene;
using rc::sim::Terrain;
using rc::sim::WheelEncoderConfig;
using rc::sim::WheelOdometryConfig;
using rc::sim::WheelOdometrySim;

constexpr double kPi = 3.14159265358979323846;

std::int64_t us(double s) { return static_cast<std::int64_t>(std::llround(s * 1e6)); }

double yawOf(const Eigen::Isometry3d& T) { return rc::geometry::toXyzRpy(T)[5]; }

// A flat-ground run with straight lines, turns in place and arcs, 60 s.
std::unique_ptr<RobotSim> flatRun() {
  RobotConfig c = RobotConfig::kenaf();
  c.history_s = 100;
  const Path p = Path::parse(
      "speed 0.4\nturnrate 0.8\n"
      "waypoint 2 0\nwaypoint 2 2\nvelocity 0.3 0.6 6\nvelocity 0.2 -0.4 5\nwaypoint 0 0\nturnby "
      "3\n",
      "flat");
  auto r = std::make_unique<RobotSim>(RobotSim::fromPath(c, Terrain::flat(), p, 0));
  r->advanceTo(us(60));
  return r;
}

// Noise-free encoders so fine that ticks do not matter (1e-9 m per tick).
WheelEncoderConfig exactEncoders() {
  WheelEncoderConfig e = WheelEncoderConfig::kenafTypical().withoutNoise();
  e.ticks_per_rev = 400'000'000;
  return e;
}

TEST(Noise, StreamIsPortableAndNormal) {
  NoiseStream a(7, 3), b(7, 3), c(7, 4);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(a.normal(), b.normal());
  EXPECT_NE(NoiseStream(7, 3).normal(), c.normal());
  NoiseStream s(1, 1);
  double m = 0, v = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = s.normal();
    m += x;
    v += x * x;
  }
  m /= n;
  v = v / n - m * m;
  // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
  EXPECT_NEAR(m, 0.0, 0.01);
  EXPECT_NEAR(v, 1.0, 0.015);
}

TEST(WheelOdometry, NoiseOffEqualsTheTruthOnFlatGround) {
  const auto r = flatRun();
  // At the truth's own 1 kHz the same arcs are integrated: rounding only. At 50 Hz one arc per
  // 20 ms spans curvature changes (ramps between commands): O(dk ds^2) per step, 2e-5 m here.
  for (const auto& [hz, tol_p, tol_yaw] :
       {std::tuple{1000.0, 1e-7, 1e-8}, std::tuple{50.0, 5e-5, 1e-7}}) {
    WheelOdometryConfig cfg;
    cfg.encoders = exactEncoders();
    cfg.rate_hz = hz;
    WheelOdometrySim odo(cfg, r->stateAt(0), r->T_world_robot(0));
    double worst_p = 0, worst_yaw = 0;
    for (std::int64_t t = cfg.periodUs(); t <= us(60); t += cfg.periodUs()) {
      const RobotState s = r->stateAt(t);
      const auto e = odo.update(s);
      worst_p =
          std::max(worst_p, (e.T_odom_robot.translation() - s.T_world_robot.translation()).norm());
      worst_yaw =
          std::max(worst_yaw, std::abs(std::remainder(yawOf(e.T_odom_robot) - s.yaw_rad, 2 * kPi)));
      ASSERT_EQ(e.stamp_us, t);
    }
    EXPECT_LT(worst_p, tol_p) << hz << " Hz";
    EXPECT_LT(worst_yaw, tol_yaw) << hz << " Hz";
    EXPECT_EQ(odo.last().source, "wheel");
    EXPECT_EQ(odo.last().seq, std::llround(60 * hz));
  }
}

TEST(WheelOdometry, RealTicksStayWithinTheirResolution) {
  const auto r = flatRun();
  WheelOdometryConfig cfg;
  cfg.encoders = WheelEncoderConfig::kenafTypical().withoutNoise();  // 20000 ticks per rev
  WheelOdometrySim odo(cfg, r->stateAt(0), r->T_world_robot(0));
  double worst_yaw = 0, worst_p = 0;
  for (std::int64_t t = cfg.periodUs(); t <= us(60); t += cfg.periodUs()) {
    const auto e = odo.update(r->stateAt(t));
    worst_yaw =
        std::max(worst_yaw,
                 std::abs(std::remainder(yawOf(e.T_odom_robot) - r->stateAt(t).yaw_rad, 2 * kPi)));
    worst_p = std::max(worst_p,
                       (e.T_odom_robot.translation() - r->T_world_robot(t).translation()).norm());
  }
  // A tick is 2 pi 0.06 / 20000 = 1.9e-5 m; counts are cumulative, so the yaw error stays below
  // two ticks over the axis (1.1e-4 rad) and the position error below that times the ~15 m run.
  const double tick = 2 * kPi * 0.06 / 20000;
  EXPECT_LT(worst_yaw, 2 * tick / 0.33);
  EXPECT_LT(worst_p, 15.0 * 2 * tick / 0.33);
  EXPECT_GT(worst_yaw, 0.0);  // the ticks are real
}

TEST(Gyro3DOdometry, NoiseOffEqualsTheTruthOnFlatGround) {
  const auto r = flatRun();
  Gyro3DOdometryConfig cfg;
  cfg.tracks = exactEncoders();
  cfg.gyro = GyroConfig{}.withoutNoise();
  Gyro3DOdometrySim odo(cfg, r->stateAt(0), r->T_world_robot(0));
  double worst_p = 0, worst_r = 0;
  for (std::int64_t t = cfg.gyro.periodUs(); t <= us(60); t += cfg.gyro.periodUs()) {
    const RobotState s = r->stateAt(t);
    const auto e = odo.update(s);
    worst_p =
        std::max(worst_p, (e.T_odom_robot.translation() - s.T_world_robot.translation()).norm());
    worst_r = std::max(worst_r, rc::geometry::rotationAngle(e.T_odom_robot, s.T_world_robot));
    EXPECT_NEAR((e.w_robot_rad_s - odo.lastGyro().rate_rad_s).norm(), 0.0, 1e-15);
  }
  EXPECT_LT(worst_p, 1e-6);
  EXPECT_LT(worst_r, 1e-9);
  EXPECT_EQ(odo.last().source, "gyro3d");
}

// A long 10 deg slope; the base starts on it (no transition) and drives 3 m up it.
std::unique_ptr<RobotSim> slopeRun(double phi) {
  const Scene s = Scene::parse("material m\nbox centre 0 0 0 size 12 4 0.2 rpy 0 " +
                                   std::to_string(-phi) + " 0 material m\n",
                               "slope");
  RobotConfig c = RobotConfig::kenaf();
  c.history_s = 100;
  const double z0 = (0.1 - 2.0 * std::sin(phi)) / std::cos(phi);  // the top face under x = -2
  auto r = std::make_unique<RobotSim>(c, Terrain::fromScene(std::make_shared<const Scene>(s)), -2.0,
                                      0.0, 0.0, 0, z0);
  r->setSpeed(0, 0.3, 0.0);
  r->setSpeed(us(10), 0.0, 0.0);
  r->advanceTo(us(14));
  return r;
}

TEST(Gyro3DOdometry, NoiseOffFollowsASlopeIn3DWhereWheelOdometryOvershoots) {
  const double phi = 10.0 * kPi / 180.0;
  const auto r = slopeRun(phi);
  Gyro3DOdometryConfig g;
  g.tracks = exactEncoders();
  g.gyro = GyroConfig{}.withoutNoise();
  WheelOdometryConfig w;
  w.encoders = exactEncoders();
  Gyro3DOdometrySim g3(g, r->stateAt(0), r->T_world_robot(0));
  WheelOdometrySim w2(w, r->stateAt(0), r->T_world_robot(0));
  for (std::int64_t t = 5000; t <= us(14); t += 5000) g3.update(r->stateAt(t));
  for (std::int64_t t = 20000; t <= us(14); t += 20000) w2.update(r->stateAt(t));
  const RobotState end = r->stateAt(us(14));
  const Eigen::Vector3d moved = end.T_world_robot.translation() - r->T_world_robot(0).translation();
  ASSERT_NEAR(-rc::geometry::toXyzRpy(end.T_world_robot)[4], phi, 1e-7);
  ASSERT_NEAR(moved.norm(), end.left_travel_m, 1e-6);  // along the slope at track speed
  EXPECT_LT((g3.last().T_odom_robot.translation() - end.T_world_robot.translation()).norm(), 1e-6);
  // 2D odometry puts the whole travel in the plane: it overshoots by 1 / cos(phi).
  const double w_dx =
      w2.last().T_odom_robot.translation().x() - r->T_world_robot(0).translation().x();
  EXPECT_NEAR(w_dx, moved.x() / std::cos(phi), 1e-6);
}

TEST(WheelOdometry, RadiusErrorBendsAStraightLineByTheClosedForm) {
  RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 0.5, 0.0);
  r.advanceTo(us(11));
  WheelOdometryConfig cfg;
  cfg.encoders = exactEncoders();
  cfg.encoders.left_radius_error = 0.01;  // the left wheel is 1 % larger than the odometry thinks
  WheelOdometrySim odo(cfg, r.stateAt(0), r.T_world_robot(0));
  for (std::int64_t t = cfg.periodUs(); t <= us(11); t += cfg.periodUs()) odo.update(r.stateAt(t));
  const double d = r.stateAt(us(11)).left_travel_m;
  const double dl = d / 1.01, dr = d;  // the larger wheel turns less
  // Ticks of 9.4e-10 m: the yaw is good to 2 ticks / B = 6e-9 rad.
  EXPECT_NEAR(yawOf(odo.last().T_odom_robot), (dr - dl) / 0.33, 1e-8);
  // Along the arc of radius R = B (dl + dr) / (2 (dr - dl)): the chord.
  const double yaw = (dr - dl) / 0.33, s = 0.5 * (dl + dr);
  EXPECT_NEAR(odo.last().T_odom_robot.translation().x(), s * std::sin(yaw) / yaw, 1e-7);
  EXPECT_NEAR(odo.last().T_odom_robot.translation().y(), s * (1 - std::cos(yaw)) / yaw, 1e-7);
}

TEST(WheelOdometry, MeanSlipOverstatesDistanceAndTurnsByTheClosedForm) {
  WheelOdometryConfig cfg;
  cfg.encoders = exactEncoders();
  cfg.encoders.slip_mean = 0.05;
  cfg.encoders.turn_slip_gain = 2.0;
  {
    RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
    r.setSpeed(0, 0.5, 0.0);
    r.advanceTo(us(6));
    WheelOdometrySim odo(cfg, r.stateAt(0), r.T_world_robot(0));
    for (std::int64_t t = cfg.periodUs(); t <= us(6); t += cfg.periodUs()) odo.update(r.stateAt(t));
    EXPECT_NEAR(odo.last().T_odom_robot.translation().x(), 1.05 * r.stateAt(us(6)).left_travel_m,
                1e-7);
  }
  {
    // Turning in place at 1 rad/s: the slip ratio is 0.05 (1 + 2 * 1) = 0.15 once at speed.
    RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
    r.setSpeed(0, 0.0, 1.0);
    r.advanceTo(us(6));
    WheelOdometrySim odo(cfg, r.stateAt(0), r.T_world_robot(0));
    double odo_turn = 0;  // unwrapped: the sum of the increments after the ramp (0.5 s)
    for (std::int64_t t = cfg.periodUs(); t <= us(6); t += cfg.periodUs()) {
      const auto e = odo.update(r.stateAt(t));
      if (t > us(1)) odo_turn += e.w_robot_rad_s.z() * cfg.periodUs() * 1e-6;
    }
    const double true_turn = r.stateAt(us(6)).yaw_rad - r.stateAt(us(1)).yaw_rad;
    EXPECT_NEAR(odo_turn / true_turn, 1.15, 1e-6);
  }
}

// Sample variance of x over the runs.
double variance(const std::vector<double>& x) {
  double m = 0, v = 0;
  for (double e : x) m += e;
  m /= x.size();
  for (double e : x) v += (e - m) * (e - m);
  return v / (x.size() - 1);
}

// With N runs the sample variance's relative standard error is sqrt(2 / (N - 1)): 7.1 % for
// N = 400. 25 % is 3.5 of those: a correct model fails about once in 4000 runs, a model whose
// variance is off by a factor 1.5 or more fails every time.
constexpr int kRuns = 400;
constexpr double kVarTol = 0.25;

TEST(WheelOdometry, RandomSlipYawDriftMatchesTheConfiguredWalk) {
  RobotConfig rc = RobotConfig::kenaf();
  rc.history_s = 100;
  RobotSim r(rc, Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 0.5, 0.0);
  r.advanceTo(us(20.5));
  const double L = r.stateAt(us(20)).left_travel_m;
  const double sigma = 0.01, B = 0.33, ell = 0.3;
  std::vector<double> yaw, reported;
  for (int k = 0; k < kRuns; ++k) {
    WheelOdometryConfig cfg;
    cfg.encoders = exactEncoders();
    cfg.encoders.slip_sigma = sigma;
    cfg.encoders.slip_correlation_m = ell;
    cfg.encoders.seed = 1000 + k;
    WheelOdometrySim odo(cfg, r.stateAt(0), r.T_world_robot(0));
    for (std::int64_t t = cfg.periodUs(); t <= us(20); t += cfg.periodUs())
      odo.update(r.stateAt(t));
    yaw.push_back(yawOf(odo.last().T_odom_robot));
    reported.push_back(odo.last().covariance(5, 5));
  }
  // Each side's travel error is the integral of a stationary Ornstein-Uhlenbeck ratio:
  // variance sigma^2 (L - l (1 - exp(-L / l))); yaw = (e_r - e_l) / B.
  const double expect = 2 * sigma * sigma * (L - ell * (1 - std::exp(-L / ell))) / (B * B);
  EXPECT_NEAR(variance(yaw) / expect, 1.0, kVarTol);
  // The reported covariance propagates the long-run walk, sigma^2 per metre (3 % above the
  // exact figure here) times the gain the odometry sees from its own (nearly zero) turn rate.
  const double walk = 2 * sigma * sigma * L / (B * B);
  EXPECT_NEAR(reported[0] / walk, 1.0, 0.05);
}

// Yaw error of a gyro integrated over time at rest, for many seeds.
std::vector<std::vector<double>> gyroYawDrift(const GyroConfig& base,
                                              const std::vector<double>& at_s) {
  RobotConfig rc = RobotConfig::kenaf();
  rc.history_s = 100;
  RobotSim r(rc, Terrain::flat(), 0, 0, 0, 0);
  r.advanceTo(us(at_s.back()));
  std::vector<RobotState> states;
  for (std::int64_t t = 0; t <= us(at_s.back()); t += base.periodUs())
    states.push_back(r.stateAt(t));
  std::vector<std::vector<double>> out(at_s.size());
  for (int k = 0; k < kRuns; ++k) {
    GyroConfig g = base;
    g.seed = 50 + k;
    GyroSim gyro(g, states[0]);
    double yaw = 0;
    std::size_t next = 0;
    for (std::size_t i = 1; i < states.size(); ++i) {
      yaw += gyro.measure(states[i]).rate_rad_s.z() * g.periodUs() * 1e-6;
      if (next < at_s.size() && states[i].stamp_us == us(at_s[next])) out[next++].push_back(yaw);
    }
  }
  return out;
}

TEST(Gyro, WhiteNoiseYawDriftVarianceGrowsLinearlyAtTheAngleRandomWalk) {
  GyroConfig g;
  g.noise_density_rad_s_sqrt_hz = 1.745e-4;  // 0.01 deg/s/sqrt(Hz)
  g.bias_random_walk_rad_s_sqrt_s = 0;
  g.initial_bias_sigma_rad_s = 0;
  const std::vector<double> at = {10, 20, 40};
  const auto yaw = gyroYawDrift(g, at);
  for (std::size_t i = 0; i < at.size(); ++i) {
    const double expect = g.noise_density_rad_s_sqrt_hz * g.noise_density_rad_s_sqrt_hz * at[i];
    EXPECT_NEAR(variance(yaw[i]) / expect, 1.0, kVarTol) << "t = " << at[i];
  }
}

TEST(Gyro, BiasRandomWalkYawDriftVarianceGrowsAsTCubed) {
  GyroConfig g;
  g.noise_density_rad_s_sqrt_hz = 0;
  g.bias_random_walk_rad_s_sqrt_s = 1e-4;
  g.initial_bias_sigma_rad_s = 0;
  const std::vector<double> at = {10, 20, 40};
  const auto yaw = gyroYawDrift(g, at);
  for (std::size_t i = 0; i < at.size(); ++i) {
    const double expect =
        g.bias_random_walk_rad_s_sqrt_s * g.bias_random_walk_rad_s_sqrt_s * std::pow(at[i], 3) / 3;
    EXPECT_NEAR(variance(yaw[i]) / expect, 1.0, kVarTol) << "t = " << at[i];
  }
}

TEST(Gyro, InitialBiasYawDriftGrowsLinearlyInStandardDeviation) {
  GyroConfig g;
  g.noise_density_rad_s_sqrt_hz = 0;
  g.bias_random_walk_rad_s_sqrt_s = 0;
  g.initial_bias_sigma_rad_s = 1e-3;
  const std::vector<double> at = {10, 40};
  const auto yaw = gyroYawDrift(g, at);
  for (std::size_t i = 0; i < at.size(); ++i)
    EXPECT_NEAR(variance(yaw[i]) / std::pow(1e-3 * at[i], 2), 1.0, kVarTol) << "t = " << at[i];
  // And each run's drift is exactly its bias times t.
  EXPECT_NEAR(yaw[1][7] / yaw[0][7], 4.0, 1e-9);
}

TEST(Gyro, NoiseOffMeasuresTheTrueBodyRate) {
  RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
  r.setSpeed(0, 0.2, 0.5);
  r.advanceTo(us(3));
  GyroSim g(GyroConfig{}.withoutNoise(), r.stateAt(us(2)));
  const auto s = g.measure(r.stateAt(us(2) + 5000));
  EXPECT_NEAR(s.rate_rad_s.z(), 0.5, 1e-9);
  EXPECT_NEAR(s.rate_rad_s.head<2>().norm(), 0.0, 1e-12);
  GyroConfig scaled = GyroConfig{}.withoutNoise();
  scaled.scale_error = 0.02;
  scaled.initial_bias_rad_s = Eigen::Vector3d(0, 0, 0.001);
  GyroSim h(scaled, r.stateAt(us(2)));
  EXPECT_NEAR(h.measure(r.stateAt(us(2) + 5000)).rate_rad_s.z(), 0.5 * 1.02 + 0.001, 1e-9);
}

TEST(Gyro3DOdometry, ReportedYawVarianceIsTheGyroModel) {
  RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
  r.advanceTo(us(40));
  Gyro3DOdometryConfig cfg;
  cfg.tracks = exactEncoders();
  const double w = cfg.gyro.noise_density_rad_s_sqrt_hz, b = cfg.gyro.bias_random_walk_rad_s_sqrt_s,
               b0 = cfg.gyro.initial_bias_sigma_rad_s;
  Gyro3DOdometrySim odo(cfg, r.stateAt(0));
  for (std::int64_t t = cfg.gyro.periodUs(); t <= us(40); t += cfg.gyro.periodUs()) {
    const auto e = odo.update(r.stateAt(t));
    if (t % us(10) != 0) continue;
    const double s = t * 1e-6;
    const double expect = w * w * s + b0 * b0 * s * s + b * b * s * s * s / 3;
    EXPECT_NEAR(e.covariance(5, 5) / expect, 1.0, 0.01) << "t = " << s;
    // Isotropic at rest; the estimate's own small tilt mixes the axes a little.
    EXPECT_NEAR(e.covariance(3, 3) / e.covariance(5, 5), 1.0, 1e-4);
    EXPECT_TRUE(e.covariance.isApprox(e.covariance.transpose(), 1e-12));
    using Cov = Eigen::Matrix<double, 6, 6>;
    const Eigen::SelfAdjointEigenSolver<Cov> eig(e.covariance);
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-18);
  }
}

TEST(Odometry, SameSeedSameOutputOtherSeedOtherOutput) {
  const auto r = flatRun();
  auto run = [&](std::uint64_t seed) {
    Gyro3DOdometryConfig cfg;
    cfg.tracks = WheelEncoderConfig::kenafTypical();
    cfg.tracks.seed = seed;
    cfg.gyro.seed = seed;
    Gyro3DOdometrySim odo(cfg, r->stateAt(0));
    std::vector<double> out;
    for (std::int64_t t = 5000; t <= us(30); t += 5000) {
      const auto e = odo.update(r->stateAt(t));
      out.push_back(e.T_odom_robot.translation().x());
      out.push_back(e.w_robot_rad_s.z());
    }
    return out;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

TEST(Odometry, ConfigsAreValidated) {
  WheelOdometryConfig w;
  w.rate_hz = 40;  // outputs come at 50 Hz or more
  EXPECT_THROW(w.validate(), std::invalid_argument);
  EXPECT_EQ(WheelOdometryConfig{}.periodUs(), 20000);
  GyroConfig g;
  g.noise_density_rad_s_sqrt_hz = -1;
  EXPECT_THROW(g.validate(), std::invalid_argument);
  WheelEncoderConfig e;
  e.ticks_per_rev = 0;
  EXPECT_THROW(e.validate(), std::invalid_argument);
  RobotSim r(RobotConfig::kenaf(), Terrain::flat(), 0, 0, 0, 0);
  r.advanceTo(us(1));
  GyroSim gyro(GyroConfig{}, r.stateAt(us(1)));
  EXPECT_THROW(gyro.measure(r.stateAt(us(1))), std::invalid_argument);  // not later
  const auto typical = WheelEncoderConfig::typicalFor(RobotConfig::robex());
  EXPECT_DOUBLE_EQ(typical.wheel_radius_m, 0.10);
  EXPECT_DOUBLE_EQ(typical.axis_length_m, 0.40);
}

}  // namespace
