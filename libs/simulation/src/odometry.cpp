#include <algorithm>
#include <cmath>
#include <rc/geometry/pose.hpp>
#include <rc/simulation/odometry.hpp>
#include <stdexcept>
#include <string>

namespace rc::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Stream ids: fixed, so a model's numbers never depend on which other models exist.
enum : std::uint64_t {
  kSlipLeft = 1,
  kSlipRight = 2,
  kRadius = 3,
  kGyroWhite = 11,
  kGyroWalk = 12,
  kGyroBias = 13,
};

[[noreturn]] void bad(const std::string& msg) { throw std::invalid_argument(msg); }

void check(bool ok, const char* owner, const char* what) {
  if (!ok) bad(std::string(owner) + "." + what);
}

bool finite(double v) { return std::isfinite(v); }

std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

double sinc(double x) { return std::abs(x) < 1e-6 ? 1.0 - x * x / 6.0 : std::sin(x) / x; }

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& phi) {
  const double a = phi.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity() + skew(phi);
  return Eigen::AngleAxisd(a, phi / a).toRotationMatrix();
}

Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < 1e-12) return 2.0 * q.vec();
  return q.vec() * (2.0 * std::atan2(n, q.w()) / n);
}

double pitchOf(const Eigen::Matrix3d& R) { return std::asin(std::clamp(-R(2, 0), -1.0, 1.0)); }

std::int64_t periodOf(double hz) { return static_cast<std::int64_t>(std::llround(1e6 / hz)); }

void checkLater(const RobotState& now, const RobotState& last, const char* who) {
  if (now.stamp_us <= last.stamp_us)
    bad(std::string(who) + ": state at " + std::to_string(now.stamp_us) +
        " us is not later than the previous one (" + std::to_string(last.stamp_us) + " us)");
}

}  // namespace

NoiseStream::NoiseStream(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
  for (auto& v : s_) v = splitmix64(x);
}

double NoiseStream::uniform() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return static_cast<double>(result >> 11) * 0x1.0p-53;
}

double NoiseStream::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * kPi * u2);
}

// --- encoders ----------------------------------------------------------------------------------

void WheelEncoderConfig::validate() const {
  const char* o = "WheelEncoderConfig";
  check(wheel_radius_m > 0 && finite(wheel_radius_m), o, "wheel_radius_m must be > 0");
  check(axis_length_m > 0 && finite(axis_length_m), o, "axis_length_m must be > 0");
  check(ticks_per_rev >= 1, o, "ticks_per_rev must be >= 1");
  check(finite(left_radius_error) && left_radius_error > -0.5 && left_radius_error < 0.5, o,
        "left_radius_error must be in (-0.5, 0.5)");
  check(finite(right_radius_error) && right_radius_error > -0.5 && right_radius_error < 0.5, o,
        "right_radius_error must be in (-0.5, 0.5)");
  check(radius_error_sigma >= 0 && radius_error_sigma < 0.1, o,
        "radius_error_sigma must be in [0, 0.1)");
  check(slip_mean >= 0 && slip_mean < 1, o, "slip_mean must be in [0, 1)");
  check(slip_sigma >= 0 && finite(slip_sigma), o, "slip_sigma must be >= 0");
  check(slip_correlation_m > 0 && finite(slip_correlation_m), o, "slip_correlation_m must be > 0");
  check(turn_slip_gain >= 0 && finite(turn_slip_gain), o, "turn_slip_gain must be >= 0");
  check(climb_slip_gain >= 0 && finite(climb_slip_gain), o, "climb_slip_gain must be >= 0");
}

WheelEncoderConfig WheelEncoderConfig::withoutNoise() const {
  WheelEncoderConfig c = *this;
  c.left_radius_error = c.right_radius_error = c.radius_error_sigma = 0.0;
  c.slip_mean = c.slip_sigma = 0.0;
  return c;
}

WheelEncoderConfig WheelEncoderConfig::kenafTypical() { return WheelEncoderConfig{}; }

WheelEncoderConfig WheelEncoderConfig::robexTypical() {
  WheelEncoderConfig c;
  const RobotConfig robex = RobotConfig::robex();  // its wheels: one home for their geometry
  c.wheel_radius_m = robex.wheel_radius_m;
  c.axis_length_m = robex.axis_length_m;
  c.ticks_per_rev = 40000;
  c.radius_error_sigma = 0.002;
  c.slip_mean = 0.0;
  c.slip_sigma = 0.003;
  c.turn_slip_gain = 0.5;
  c.climb_slip_gain = 2.0;
  return c;
}

WheelEncoderConfig WheelEncoderConfig::typicalFor(const RobotConfig& robot) {
  WheelEncoderConfig c = robot.kind == BaseKind::Tracked ? kenafTypical() : robexTypical();
  c.wheel_radius_m = robot.wheel_radius_m;
  c.axis_length_m = robot.axis_length_m;
  return c;
}

WheelEncoderSim::WheelEncoderSim(WheelEncoderConfig config, const RobotState& start)
    : c_(config), slip_{{config.seed, kSlipLeft}, {config.seed, kSlipRight}}, last_(start) {
  c_.validate();
  NoiseStream radius(c_.seed, kRadius);
  const double el = c_.left_radius_error + c_.radius_error_sigma * radius.normal();
  const double er = c_.right_radius_error + c_.radius_error_sigma * radius.normal();
  r_true_[0] = c_.wheel_radius_m * (1.0 + el);
  r_true_[1] = c_.wheel_radius_m * (1.0 + er);
  // The random ratio starts in its stationary distribution (flat, straight: g = 1).
  const double sd = c_.slip_sigma / std::sqrt(2.0 * c_.slip_correlation_m);
  for (int i = 0; i < 2; ++i) ratio_[i] = sd * slip_[i].normal();
}

double WheelEncoderSim::metresPerTick() const {
  return 2.0 * kPi * c_.wheel_radius_m / c_.ticks_per_rev;
}

EncoderReading WheelEncoderSim::read(const RobotState& now) {
  checkLater(now, last_, "WheelEncoderSim::read");
  const double ds[2] = {now.left_travel_m - last_.left_travel_m,
                        now.right_travel_m - last_.right_travel_m};
  const double g = 1.0 + c_.turn_slip_gain * std::abs(now.rotation_rad_s) +
                   c_.climb_slip_gain * std::abs(pitchOf(now.T_world_robot.linear()));
  EncoderReading r;
  r.stamp_us = now.stamp_us;
  std::int64_t* ticks[2] = {&r.left_ticks, &r.right_ticks};
  const double l = c_.slip_correlation_m;
  const double sd = c_.slip_sigma * std::sqrt(g / (2.0 * l));  // stationary spread of the ratio
  for (int i = 0; i < 2; ++i) {
    // Exact Ornstein-Uhlenbeck step over the distance travelled; the extra travel is the
    // trapezoid of the ratio over it (steps are millimetres, l decimetres).
    const double a = std::exp(-std::abs(ds[i]) / l);
    const double n = slip_[i].normal();  // drawn always, so the stream stays aligned
    const double next = a * ratio_[i] + sd * std::sqrt(1.0 - a * a) * n;
    const double slip = (c_.slip_mean * g + 0.5 * (ratio_[i] + next)) * ds[i];
    ratio_[i] = next;
    angle_rad_[i] += (ds[i] + slip) / r_true_[i];
    *ticks[i] =
        static_cast<std::int64_t>(std::floor(angle_rad_[i] / (2.0 * kPi) * c_.ticks_per_rev));
  }
  last_ = now;
  return r;
}

// --- gyro --------------------------------------------------------------------------------------

void GyroConfig::validate() const {
  const char* o = "GyroConfig";
  check(rate_hz >= 50 && rate_hz <= 1e5, o, "rate_hz must be in [50, 1e5]");
  check(noise_density_rad_s_sqrt_hz >= 0 && finite(noise_density_rad_s_sqrt_hz), o,
        "noise_density_rad_s_sqrt_hz must be >= 0");
  check(bias_random_walk_rad_s_sqrt_s >= 0 && finite(bias_random_walk_rad_s_sqrt_s), o,
        "bias_random_walk_rad_s_sqrt_s must be >= 0");
  check(initial_bias_sigma_rad_s >= 0 && finite(initial_bias_sigma_rad_s), o,
        "initial_bias_sigma_rad_s must be >= 0");
  check(initial_bias_rad_s.allFinite(), o, "initial_bias_rad_s must be finite");
  check(finite(scale_error) && std::abs(scale_error) < 0.5, o,
        "scale_error must be in (-0.5, 0.5)");
}

std::int64_t GyroConfig::periodUs() const { return periodOf(rate_hz); }

GyroConfig GyroConfig::withoutNoise() const {
  GyroConfig c = *this;
  c.noise_density_rad_s_sqrt_hz = c.bias_random_walk_rad_s_sqrt_s = c.initial_bias_sigma_rad_s =
      0.0;
  c.initial_bias_rad_s.setZero();
  c.scale_error = 0.0;
  return c;
}

GyroSim::GyroSim(GyroConfig config, const RobotState& start)
    : c_(config), white_(config.seed, kGyroWhite), walk_(config.seed, kGyroWalk), last_(start) {
  c_.validate();
  NoiseStream b(c_.seed, kGyroBias);
  bias_ = c_.initial_bias_rad_s;
  for (int i = 0; i < 3; ++i) bias_[i] += c_.initial_bias_sigma_rad_s * b.normal();
}

GyroSample GyroSim::measure(const RobotState& now) {
  checkLater(now, last_, "GyroSim::measure");
  const double dt = (now.stamp_us - last_.stamp_us) * 1e-6;
  const Eigen::Vector3d truth =
      logSO3(last_.T_world_robot.linear().transpose() * now.T_world_robot.linear()) / dt;
  GyroSample s;
  s.stamp_us = now.stamp_us;
  for (int i = 0; i < 3; ++i) {
    bias_[i] += c_.bias_random_walk_rad_s_sqrt_s * std::sqrt(dt) * walk_.normal();
    s.rate_rad_s[i] = (1.0 + c_.scale_error) * truth[i] + bias_[i] +
                      c_.noise_density_rad_s_sqrt_hz / std::sqrt(dt) * white_.normal();
  }
  last_ = now;
  return s;
}

// --- wheel odometry ----------------------------------------------------------------------------

void WheelOdometryConfig::validate() const {
  encoders.validate();
  check(rate_hz >= 50 && rate_hz <= 1e5, "WheelOdometryConfig", "rate_hz must be in [50, 1e5]");
  check(unobserved_variance > 0 && finite(unobserved_variance), "WheelOdometryConfig",
        "unobserved_variance must be > 0");
}

std::int64_t WheelOdometryConfig::periodUs() const { return periodOf(rate_hz); }

WheelOdometrySim::WheelOdometrySim(WheelOdometryConfig config, const RobotState& start,
                                   const Eigen::Isometry3d& T_odom_start)
    : c_((config.validate(), config)), enc_(c_.encoders, start) {
  reading_.stamp_us = start.stamp_us;
  const auto xyzrpy = geometry::toXyzRpy(T_odom_start);
  x_ = xyzrpy[0];
  y_ = xyzrpy[1];
  yaw_ = xyzrpy[5];
  est_.stamp_us = start.stamp_us;
  est_.source = "wheel";
  est_.T_odom_robot = geometry::fromXyzRpy(x_, y_, xyzrpy[2], 0, 0, yaw_);
  est_.covariance.setZero();
  for (int i : {2, 3, 4}) est_.covariance(i, i) = c_.unobserved_variance;
}

OdometryEstimate WheelOdometrySim::update(const RobotState& now) {
  const EncoderReading r = enc_.read(now);
  const double k = enc_.metresPerTick();
  const double dl = (r.left_ticks - reading_.left_ticks) * k;
  const double dr = (r.right_ticks - reading_.right_ticks) * k;
  const double dt = (r.stamp_us - reading_.stamp_us) * 1e-6;
  const double B = c_.encoders.axis_length_m;
  const double ds = 0.5 * (dl + dr), dpsi = (dr - dl) / B;
  const double m = yaw_ + 0.5 * dpsi;
  const double chord = ds * sinc(0.5 * dpsi);
  // Covariance: the random slip per side, with the gain the odometry can see (its turn rate).
  const WheelEncoderConfig& e = c_.encoders;
  const double g = 1.0 + e.turn_slip_gain * std::abs(dpsi / dt);
  const double vl = e.slip_sigma * e.slip_sigma * g * std::abs(dl);
  const double vr = e.slip_sigma * e.slip_sigma * g * std::abs(dr);
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(0, 2) = -chord * std::sin(m);
  F(1, 2) = chord * std::cos(m);
  Eigen::Matrix<double, 3, 2> G;
  const double cm = std::cos(m), sm = std::sin(m), h = ds / (2.0 * B);
  G << 0.5 * cm + h * sm, 0.5 * cm - h * sm, 0.5 * sm - h * cm, 0.5 * sm + h * cm, -1.0 / B,
      1.0 / B;
  P_ = F * P_ * F.transpose() + G * Eigen::Vector2d(vl, vr).asDiagonal() * G.transpose();

  x_ += chord * cm;
  y_ += chord * sm;
  yaw_ += dpsi;
  reading_ = r;

  est_.stamp_us = r.stamp_us;
  ++est_.seq;
  const double z = est_.T_odom_robot.translation().z();
  est_.T_odom_robot = geometry::fromXyzRpy(x_, y_, z, 0, 0, yaw_);
  est_.v_robot_m_s = Eigen::Vector3d(ds / dt, 0, 0);
  est_.w_robot_rad_s = Eigen::Vector3d(0, 0, dpsi / dt);
  const int idx[3] = {0, 1, 5};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) est_.covariance(idx[i], idx[j]) = P_(i, j);
  return est_;
}

// --- gyro-based 3D odometry --------------------------------------------------------------------

void Gyro3DOdometryConfig::validate() const {
  tracks.validate();
  gyro.validate();
}

Eigen::Matrix3d rpyCovariance(const Eigen::Matrix3d& P_phi, double roll, double pitch, double yaw) {
  (void)roll;
  Eigen::Matrix3d E;
  E.col(0) = geometry::Rz(yaw) * geometry::Ry(pitch) * Eigen::Vector3d::UnitX();
  E.col(1) = geometry::Rz(yaw) * Eigen::Vector3d::UnitY();
  E.col(2) = Eigen::Vector3d::UnitZ();
  const Eigen::Matrix3d Ei = E.inverse();
  return Ei * P_phi * Ei.transpose();
}

Gyro3DOdometrySim::Gyro3DOdometrySim(Gyro3DOdometryConfig config, const RobotState& start,
                                     const Eigen::Isometry3d& T_odom_start)
    : c_((config.validate(), config)), enc_(c_.tracks, start), gyro_(c_.gyro, start) {
  reading_.stamp_us = start.stamp_us;
  gyro_sample_.stamp_us = start.stamp_us;
  R_ = T_odom_start.linear();
  p_ = T_odom_start.translation();
  const double b0 = c_.gyro.initial_bias_sigma_rad_s;
  P_.bottomRightCorner<3, 3>() = b0 * b0 * Eigen::Matrix3d::Identity();
  est_.stamp_us = start.stamp_us;
  est_.source = "gyro3d";
  est_.T_odom_robot = T_odom_start;
}

OdometryEstimate Gyro3DOdometrySim::update(const RobotState& now) {
  const GyroSample g = gyro_.measure(now);
  const EncoderReading r = enc_.read(now);
  const double k = enc_.metresPerTick();
  const double dl = (r.left_ticks - reading_.left_ticks) * k;
  const double dr = (r.right_ticks - reading_.right_ticks) * k;
  const double dt = (r.stamp_us - reading_.stamp_us) * 1e-6;
  const double ds = 0.5 * (dl + dr);
  const Eigen::Vector3d phi = g.rate_rad_s * dt;
  const Eigen::Matrix3d R0 = R_;
  const Eigen::Matrix3d Rmid = R0 * expSO3(0.5 * phi);
  // Along the arc: the chord of a constant-rate turn is shorter than the distance travelled.
  const Eigen::Vector3d step = Rmid * Eigen::Vector3d(ds * sinc(0.5 * phi.norm()), 0, 0);

  // Error-state covariance: position, world-frame attitude, bias.
  const WheelEncoderConfig& e = c_.tracks;
  const GyroConfig& gc = c_.gyro;
  const double gain = 1.0 + e.turn_slip_gain * std::abs(g.rate_rad_s.z());
  const double var_ds = 0.25 * e.slip_sigma * e.slip_sigma * gain * (std::abs(dl) + std::abs(dr));
  Eigen::Matrix<double, 9, 9> F = Eigen::Matrix<double, 9, 9>::Identity();
  F.block<3, 3>(0, 3) = -skew(step);
  F.block<3, 3>(3, 6) = -R0 * dt;
  Eigen::Matrix<double, 9, 9> Q = Eigen::Matrix<double, 9, 9>::Zero();
  const Eigen::Vector3d heading = Rmid.col(0);
  Q.block<3, 3>(0, 0) = var_ds * heading * heading.transpose();
  Q.block<3, 3>(3, 3) = gc.noise_density_rad_s_sqrt_hz * gc.noise_density_rad_s_sqrt_hz * dt *
                        Eigen::Matrix3d::Identity();
  Q.block<3, 3>(6, 6) = gc.bias_random_walk_rad_s_sqrt_s * gc.bias_random_walk_rad_s_sqrt_s * dt *
                        Eigen::Matrix3d::Identity();
  P_ = F * P_ * F.transpose() + Q;

  p_ += step;
  R_ = R0 * expSO3(phi);
  // Keep R a rotation despite rounding over long runs.
  R_ = Eigen::Quaterniond(R_).normalized().toRotationMatrix();
  reading_ = r;
  gyro_sample_ = g;

  est_.stamp_us = r.stamp_us;
  ++est_.seq;
  est_.T_odom_robot.linear() = R_;
  est_.T_odom_robot.translation() = p_;
  est_.v_robot_m_s = Eigen::Vector3d(ds / dt, 0, 0);
  est_.w_robot_rad_s = g.rate_rad_s;
  const auto rpy = geometry::toXyzRpy(est_.T_odom_robot);
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix3d E;
  E.col(0) = geometry::Rz(rpy[5]) * geometry::Ry(rpy[4]) * Eigen::Vector3d::UnitX();
  E.col(1) = geometry::Rz(rpy[5]) * Eigen::Vector3d::UnitY();
  E.col(2) = Eigen::Vector3d::UnitZ();
  J.block<3, 3>(3, 3) = E.inverse();
  est_.covariance = J * P_.topLeftCorner<6, 6>() * J.transpose();
  return est_;
}

}  // namespace rc::sim
