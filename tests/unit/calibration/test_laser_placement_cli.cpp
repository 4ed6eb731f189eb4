// `rc-calibrate laser-placement` end to end on a synthetic recording with a known placement
// error, and its library pieces (rc/calibration/placement_rig.hpp).
//
// The recording: a rotating laser (etc/rigs/rotating.conf's chain: beta 60 deg, L 0.05 m; 541
// beams of 0.5 deg, 40 lines/s, the table at one turn in 2 s: 80 lines a sweep) on a robot that
// stops for each sweep in a furnished box room (14 x 10 x 3 m, six boxes) and between sweeps
// drives straight or turns in place (13 sweeps, 6 legs of 1.4-1.5 m, 6 turns of 0.5-0.9 rad);
// ranges ray-cast exactly and given 3 mm of Gaussian noise; wheel odometry at 50 Hz whose
// translation is the truth divided by 1.02 (s = 1.02). The laser head truly sits at
// T_true = X_err^-1 * T_drawing, with T_drawing the rig file's Rig.RobotFromHead and X_err a
// rotation of (6, -5, 8) mrad and a translation of (2, -2, 0) mm: the rig file places every sweep
// at X_err * p, as a mounting error does. The command must find X_err and write T_true. The same
// drive without stops (sweeps taken while moving) is corrected by about half (a limit of the
// method, docs/calibration.md).
#include <rc/calibration/placement_rig.hpp>
#include <rc/geometry/kinematics.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/recording/recording.hpp>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace cal = rc::calibration;
namespace rec = rc::recording;
namespace fs = std::filesystem;
using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

const std::string kRigText =
    "# test rig: etc/rigs/rotating.conf's laser and mounts\n"
    "Rig.Kind=rotating\n"
    "Rig.Beta=1.0471975512\n"
    "Rig.L=0.05\n"
    "Rig.HeadFromJoint=0 0 0 0 0 0\n"
    "Rig.RobotFromHead=0 0 0.60 0 0 0\n"
    "Rig.Camera.RobotFromCamera=0.15 0 0.55 0 0 0\n"
    "Rig.Thermal.RobotFromPan=0.10 0 0.80 0 0 0\n"
    "Rig.Thermal.PanFromCamera=0.03 0 0.05 0 0 0\n"
    "Rig.Thermal.Portrait=true\n";

Vector3d rotvec(const Eigen::Matrix3d& R) {
  const AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Isometry3d makeX(const Vector3d& w, const Vector3d& t) {
  Isometry3d X = Isometry3d::Identity();
  if (w.norm() > 0) X.linear() = AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  X.translation() = t;
  return X;
}

std::string tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rc_laser_placement_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// --- The synthetic drive ---------------------------------------------------------------------

struct Box {
  Vector3d lo, hi;
};

// Distance along the unit ray (o, d) to the first surface: the room's walls from inside, the
// boxes from outside. +inf when nothing is hit.
double castRay(const Vector3d& o, const Vector3d& d) {
  static const Box room{{-3, -5, 0}, {11, 5, 3}};
  static const std::vector<Box> boxes = {{{2.0, 2.4, 0}, {2.4, 2.8, 3}},      // a pillar
                                         {{4.0, -3.2, 0}, {5.0, -2.2, 1}},    // a table
                                         {{-2.5, 1.0, 0}, {-1.8, 3.0, 1.5}},  // a cupboard
                                         {{8.5, -3.0, 0}, {9.2, -2.4, 0.6}},  // a crate
                                         {{0.5, -4.9, 0}, {1.5, -4.3, 2.0}},  // a shelf
                                         {{9.5, 3.0, 0}, {9.9, 3.4, 3}}};     // a pillar
  double best = INFINITY;
  for (int a = 0; a < 3; ++a) {  // leaving the room
    if (std::abs(d[a]) < 1e-12) continue;
    const double t = ((d[a] > 0 ? room.hi[a] : room.lo[a]) - o[a]) / d[a];
    if (t > 0) best = std::min(best, t);
  }
  for (const auto& b : boxes) {  // entering a box (slabs)
    double t0 = 0, t1 = INFINITY;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        miss = o[a] < b.lo[a] || o[a] > b.hi[a];
        continue;
      }
      double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      miss = t0 > t1;
    }
    if (!miss && t0 > 0) best = std::min(best, t0);
  }
  return best;
}

// The robot's stops: planar poses (x, y, yaw) of the truth. Moves alternate: a straight leg, a
// turn in place.
std::vector<Vector3d> stops(bool turns, int moves) {
  const double legs[] = {1.5, 1.5, 1.4, 1.5, 1.5, 1.4};
  const double yaws[] = {0.5, -0.9, 0.7, 0.6, -0.8, -0.5};
  std::vector<Vector3d> s = {Vector3d(0, 0, 0)};
  for (int m = 0; m < moves; ++m) {
    Vector3d p = s.back();
    if (!turns || m % 2 == 0) {
      const double d = legs[(turns ? m / 2 : m) % 6];
      p.x() += d * std::cos(p.z());
      p.y() += d * std::sin(p.z());
    } else {
      p.z() += yaws[(m / 2) % 6];
    }
    s.push_back(p);
  }
  return s;
}

Isometry3d planar(const Vector3d& p) { return rc::geometry::fromXyzRpy(p.x(), p.y(), 0, 0, 0, p.z()); }

struct Drive {
  Isometry3d T_robot_head_true;
  double odometry_scale = 1.02;  // true translation / odometry's
  bool stops = true;             // false: no stops, every sweep taken while moving to the next pose
};

// Writes the recording of a stop-and-go drive through `poses`: a sweep (one table turn) at each
// stop, 1 s of driving between stops (no lines then), odometry throughout. Without stops: sweep k
// is taken while the robot moves from pose k to pose k + 1 (the last one standing), back to back.
void writeDrive(const std::string& path, const std::vector<Vector3d>& poses, const Drive& drive) {
  const rc::geometry::KinematicChain chain = rc::geometry::KinematicChain::rotating(1.0471975512, 0.05);
  const int beams = 541, lines = 80;
  const double step = 0.5 * M_PI / 180, amin = -135 * M_PI / 180, line_s = 0.025, beam_s = 0.025 / 1440;
  const double table_rad_s = 2 * M_PI / (lines * line_s);
  const int64_t t0 = 1'000'000, sweep_us = int64_t(lines * line_s * 1e6), move_us = drive.stops ? 1'000'000 : 0;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.003);

  rec::WriterOptions wo;
  wo.sync = false;
  wo.background_flush = false;
  rec::Writer w(path, wo);
  rec::LaserInfoMsg info;
  info.stamp_us = t0;
  info.model = "synthetic";
  info.beams = beams;
  info.angle_min_rad = float(amin);
  info.angle_step_rad = float(step);
  info.beam_time_s = float(beam_s);
  info.line_period_s = float(line_s);
  info.range_min_m = 0.023f;
  info.range_max_m = 30.0f;
  info.kind = "rotating";
  auto to34 = [](const Isometry3d& T) {
    rec::Pose34 p;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) p[size_t(4 * r + c)] = T.matrix()(r, c);
    return p;
  };
  info.T_head_joint = to34(chain.T_head_joint);
  info.axis_x = chain.axis.x();
  info.axis_y = chain.axis.y();
  info.axis_z = chain.axis.z();
  info.T_joint_laser = to34(chain.T_joint_laser);
  w.write(info);

  // The truth's planar pose at t: standing at stop k during its sweep, then moving to k + 1.
  const int64_t period = sweep_us + move_us;
  auto poseAt = [&](int64_t t) {
    const int64_t rel = std::max<int64_t>(0, t - t0);
    const size_t k = size_t(rel / period);
    if (k + 1 >= poses.size()) return poses.back();
    const int64_t in = rel - int64_t(k) * period;
    const double s = !drive.stops ? double(in) / double(sweep_us)
                     : in <= sweep_us ? 0.0 : double(in - sweep_us) / double(move_us);
    return Vector3d(poses[k] + s * (poses[k + 1] - poses[k]));
  };
  const int64_t t_end = t0 + int64_t(poses.size() - 1) * period + sweep_us + 500'000;
  int64_t odo_seq = 0, line_seq = 0;
  int64_t next_odo = t0;
  auto odometryUntil = [&](int64_t t) {
    for (; next_odo <= t; next_odo += 20'000) {
      const Vector3d p = poseAt(next_odo);
      rec::OdometryMsg o;
      o.stamp_us = next_odo;
      o.seq = odo_seq++;
      o.source = "wheel";
      o.x = p.x() / drive.odometry_scale;
      o.y = p.y() / drive.odometry_scale;
      o.qw = std::cos(p.z() / 2);
      o.qz = std::sin(p.z() / 2);
      w.write(o);
    }
  };
  for (size_t k = 0; k < poses.size(); ++k) {
    const int64_t start = t0 + int64_t(k) * period;
    Isometry3d T_world_head = planar(poses[k]) * drive.T_robot_head_true;
    for (int l = 0; l < lines; ++l) {
      const int64_t ls = start + int64_t(l * line_s * 1e6);
      odometryUntil(ls);
      rec::LaserLineMsg m;
      m.stamp_us = ls;
      m.seq = line_seq++;
      m.sweep_id = int(k);
      m.beam_time_s = float(beam_s);
      m.angle_min_rad = float(amin);
      m.angle_step_rad = float(step);
      for (int b = 0; b < beams; ++b) {
        const double tb = double(ls - start) * 1e-6 + b * beam_s;
        const double q = std::fmod(table_rad_s * tb, 2 * M_PI);
        const double th = amin + b * step;
        if (!drive.stops) T_world_head = planar(poseAt(ls + int64_t(b * beam_s * 1e6))) * drive.T_robot_head_true;
        const Vector3d o = T_world_head * chain.point(0, th, q);
        const Vector3d d = (T_world_head * chain.point(1, th, q) - o).normalized();
        const double r = castRay(o, d);
        m.ranges_m.push_back(std::isfinite(r) && r < 30 ? float(r + noise(rng)) : 0.0f);
        m.intensities.push_back(1000.0f);
        m.joint_rad.push_back(float(q));
      }
      w.write(m);
    }
    rec::SweepReadyMsg sr;
    sr.sweep_id = int(k);
    sr.lines = lines;
    sr.start_us = start;
    sr.end_us = start + int64_t((lines - 1) * line_s * 1e6) + int64_t(beams * beam_s * 1e6);
    odometryUntil(sr.end_us);
    w.write(sr);
  }
  odometryUntil(t_end);
  w.close();
}

struct CliRun {
  int status = -1;
  std::string out, err;
};

CliRun runCalibrate(const std::string& args, const std::string& dir) {
  const std::string o = dir + "/stdout.txt", e = dir + "/stderr.txt";
  const std::string cmd = std::string("'") + RC_CALIBRATE_BIN + "' " + args + " > '" + o + "' 2> '" + e + "'";
  const int st = std::system(cmd.c_str());
  CliRun r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = readText(o);
  r.err = readText(e);
  return r;
}

int lineCount(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

const Isometry3d kDrawing = rc::geometry::fromXyzRpy(0, 0, 0.60, 0, 0, 0);
const Isometry3d kXerr = makeX(Vector3d(0.006, -0.005, 0.008), Vector3d(0.002, -0.002, 0));

// --- The command ------------------------------------------------------------------------------

TEST(LaserPlacementCli, RecoversAKnownPlacementErrorFromARecordedDrive) {
  const std::string dir = tempDir("drive");
  Drive drive;
  drive.T_robot_head_true = kXerr.inverse() * kDrawing;
  writeDrive(dir + "/drive.rcrec", stops(true, 12), drive);
  writeText(dir + "/rig.conf", kRigText);
  const CliRun r = runCalibrate("laser-placement --recording '" + dir + "/drive.rcrec' --rig '" + dir +
                                 "/rig.conf' --out '" + dir + "/new.conf'",
                             dir);
  std::printf("%s%s", r.out.c_str(), r.err.c_str());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("status ok"), std::string::npos);
  EXPECT_NE(r.out.find("odometry scale"), std::string::npos);

  auto keys = rc::geometry::PropertiesFile::load(dir + "/new.conf");
  const Isometry3d head = rc::geometry::readRig(keys).T_robot_head;
  const Isometry3d rgb = rc::geometry::readCameraMount(keys).T_robot_body;
  const Isometry3d pan = rc::geometry::readThermalMount(keys).T_robot_pan;
  // The rotation: 11.7 mrad of error before; after, what is left of it (measured 0.10 mrad: the
  // pairs' rotation residual is 0.22 mrad RMS after the estimate, averaged over 12 pairs).
  // Tolerance 0.5 mrad; a command that did not correct, applied X instead of X^-1, or mixed up
  // the frames leaves 11.7 mrad or more.
  const Isometry3d left = head * drive.T_robot_head_true.inverse();
  const Vector3d w_left = rotvec(left.rotation());
  std::printf("left: rotation %.3f %.3f %.3f mrad (%.3f), translation %.2f %.2f %.2f mm\n", w_left.x() * 1e3,
              w_left.y() * 1e3, w_left.z() * 1e3, w_left.norm() * 1e3, left.translation().x() * 1e3,
              left.translation().y() * 1e3, left.translation().z() * 1e3);
  EXPECT_LT(w_left.norm(), 0.5e-3);
  // The translation is observed weakly (across the turn axes, held by a 5 mm prior; measured 2.4
  // mm left of 2.8): it must stay within the prior's 5 mm.
  EXPECT_LT(left.translation().norm(), 0.005);
  // The mounts calibrated against the laser move with the head: their pose relative to it is kept
  // (to the rig file's 1e-6 m / 1e-8 rad digits).
  const Isometry3d rgb0 = rc::geometry::fromXyzRpy(0.15, 0, 0.55, 0, 0, 0);
  const Isometry3d pan0 = rc::geometry::fromXyzRpy(0.10, 0, 0.80, 0, 0, 0);
  EXPECT_LT(((head.inverse() * rgb).matrix() - (kDrawing.inverse() * rgb0).matrix()).norm(), 1e-5);
  EXPECT_LT(((head.inverse() * pan).matrix() - (kDrawing.inverse() * pan0).matrix()).norm(), 1e-5);
  // The odometry's scale, 1.02: observed by 2.4 m of straight legs against registrations good to
  // millimetres; 0.005 is a quarter of the 2 % it corrects.
  const auto p = r.out.find("odometry scale ");
  ASSERT_NE(p, std::string::npos);
  EXPECT_NEAR(std::stod(r.out.substr(p + 15)), 1.02, 0.005);
  // Every other line of the rig file is kept.
  const std::string text = readText(dir + "/new.conf");
  for (const char* l : {"Rig.Kind=rotating\n", "Rig.Beta=1.0471975512\n", "Rig.Thermal.PanFromCamera=0.03 0 0.05 0 0 0\n"})
    EXPECT_NE(text.find(l), std::string::npos) << l;
  fs::remove_all(dir);
}

TEST(LaserPlacementCli, ADriveWithoutStopsIsCorrectedToo) {
  const std::string dir = tempDir("moving");
  Drive drive;
  drive.T_robot_head_true = kXerr.inverse() * kDrawing;
  drive.stops = false;
  writeDrive(dir + "/drive.rcrec", stops(true, 12), drive);
  writeText(dir + "/rig.conf", kRigText);
  const CliRun r = runCalibrate("laser-placement --recording '" + dir + "/drive.rcrec' --rig '" + dir +
                                    "/rig.conf' --out '" + dir + "/new.conf'",
                                dir);
  std::printf("%s%s", r.out.c_str(), r.err.c_str());
  ASSERT_EQ(r.status, 0) << r.err;
  auto keys = rc::geometry::PropertiesFile::load(dir + "/new.conf");
  const Isometry3d left = rc::geometry::readRig(keys).T_robot_head * drive.T_robot_head_true.inverse();
  const Vector3d w_left = rotvec(left.rotation());
  std::printf("left: rotation %.3f %.3f %.3f mrad (%.3f), translation %.2f %.2f %.2f mm\n", w_left.x() * 1e3,
              w_left.y() * 1e3, w_left.z() * 1e3, w_left.norm() * 1e3, left.translation().x() * 1e3,
              left.translation().y() * 1e3, left.translation().z() * 1e3);
  // Every sweep taken while driving 1.4-1.5 m or turning 0.5-0.9 rad: the sweeps are deskewed by
  // the (2 % short) odometry and the pairs taken between the sweeps' mean-stamp frames
  // (PlacementMotions fed the recording's odometry and each sweep's beam stamps), where a sweep
  // scanned while the robot turns carries X as one rigid motion to first order. Measured: 11.7 ->
  // 0.095 mrad (rotation vector -0.02, -0.09, 0.03 mrad left), as good as the stop-and-go drive's
  // 0.10 (between start frames, the method before: 5.9 mrad, a gain of about one half).
  // Required: the stop-and-go test's 0.5 mrad (a margin of 5 over the measured 0.095; the
  // estimate's own 1 sigma, 3-8 mrad, is set by the 4 mrad pair noise it assumes, far above this
  // drive's), the translation within the 5 mm prior (2.8 -> 2.8 mm: unobserved, held by the prior)
  // and the odometry scale within 0.01 of 1.02 (measured 1.0229 +- 0.0084: 3 times the 0.003 off).
  EXPECT_LT(w_left.norm(), 0.5e-3);
  EXPECT_LT(left.translation().norm(), 0.005);
  const size_t p = r.out.find("odometry scale ");
  ASSERT_NE(p, std::string::npos);
  EXPECT_NEAR(std::stod(r.out.substr(p + 15)), 1.02, 0.01);
  fs::remove_all(dir);
}

TEST(LaserPlacementCli, StraightLegsOnlyAreRefusedAsDegenerate) {
  const std::string dir = tempDir("straight");
  Drive drive;
  drive.T_robot_head_true = kXerr.inverse() * kDrawing;
  writeDrive(dir + "/drive.rcrec", stops(false, 6), drive);
  writeText(dir + "/rig.conf", kRigText);
  const CliRun r = runCalibrate("laser-placement --recording '" + dir + "/drive.rcrec' --rig '" + dir +
                                 "/rig.conf' --out '" + dir + "/new.conf'",
                             dir);
  std::printf("%s", r.err.c_str());
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("Degenerate"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/new.conf"));
  fs::remove_all(dir);
}

TEST(LaserPlacementCli, TooFewMotionsIsBadInput) {
  const std::string dir = tempDir("short");
  Drive drive;
  drive.T_robot_head_true = kDrawing;
  writeDrive(dir + "/drive.rcrec", stops(true, 2), drive);  // 3 sweeps: 2 pairs < 6
  writeText(dir + "/rig.conf", kRigText);
  const CliRun r = runCalibrate("laser-placement --recording '" + dir + "/drive.rcrec' --rig '" + dir +
                                 "/rig.conf' --out '" + dir + "/new.conf'",
                             dir);
  std::printf("%s", r.err.c_str());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("2 motion pairs, need 6"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/new.conf"));
  fs::remove_all(dir);
}

TEST(LaserPlacementCli, BadInputIsOneLineAndExitTwo) {
  const std::string dir = tempDir("bad");
  writeText(dir + "/rig.conf", kRigText);
  writeText(dir + "/not_a_recording.rcrec", "hello\n");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"laser-placement --recording '" + dir + "/missing.rcrec' --rig '" + dir + "/rig.conf' --out '" + dir + "/o.conf'",
       "no recording"},
      {"laser-placement --recording '" + dir + "/not_a_recording.rcrec' --rig '" + dir + "/rig.conf' --out '" + dir +
           "/o.conf'",
       "is not a recording"},
      {"laser-placement --recording '" + dir + "/not_a_recording.rcrec' --rig '" + dir + "/missing.conf' --out '" +
           dir + "/o.conf'",
       "missing.conf"},
      {"laser-placement --rig '" + dir + "/rig.conf' --out '" + dir + "/o.conf'", "--recording FILE.rcrec is required"},
      {"laser-placement --recording x --rig y --out z --voxel fast", "--voxel needs a number"},
      {"laser-placement --recording x --rig y --out z --mapper-mode odometry", "--mapper-mode must be"},
      {"laser-placement --frobnicate", "unknown option"}};
  for (const auto& [args, expect] : cases) {
    const CliRun r = runCalibrate(args, dir);
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(expect), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.err.rfind("rc-calibrate laser-placement: ", 0), 0u) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir + "/o.conf"));
  fs::remove_all(dir);
}

TEST(LaserPlacementCli, HelpListsTheSubcommand) {
  const std::string dir = tempDir("help");
  CliRun r = runCalibrate("--help", dir);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("rc-calibrate laser-placement --recording FILE.rcrec --rig RIG.conf --out NEW_RIG.conf"),
            std::string::npos)
      << r.out;
  r = runCalibrate("laser-placement --help", dir);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("Exit status"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

// --- The library pieces -----------------------------------------------------------------------

TEST(PlacementRig, MotionsPairTheRegistrationWithTheOdometryOverItsInterval) {
  cal::PlacementMotions m;
  const Isometry3d T0 = rc::geometry::fromXyzRpy(1, 2, 0, 0, 0, 0.3), T1 = rc::geometry::fromXyzRpy(1.5, 2.2, 0, 0, 0, 0.7);
  const Isometry3d B = rc::geometry::fromXyzRpy(0.4, 0.1, 0, 0, 0, 0.41);
  m.addSweep(3, T0);
  m.addSweep(4, T1);
  EXPECT_FALSE(m.addRegistration(4, 9, B));  // the target was never added
  EXPECT_TRUE(m.addRegistration(4, 3, B));
  ASSERT_EQ(m.pairs().size(), 1u);
  EXPECT_LT((m.pairs()[0].odometry.matrix() - (T0.inverse() * T1).matrix()).norm(), 1e-12);
  EXPECT_LT((m.pairs()[0].registration.matrix() - B.matrix()).norm(), 1e-12);
  EXPECT_NEAR(m.turnedRad(), 0.4, 1e-12);
  EXPECT_NEAR(m.drivenM(), (T0.inverse() * T1).translation().norm(), 1e-12);
  // The mapper's results: a loop and a rejected registration are counted, not paired.
  struct Report {
    int target_sweep_id;
    bool loop, accepted;
    struct {
      Isometry3d T_target_source;
    } outcome;
  };
  struct Pose {
    int sweep_id;
    Isometry3d T_world_robot_odometry;
  };
  struct Result {
    Pose pose;
    std::optional<Report> report;
  };
  m.addMapperResult(Result{{5, T1}, Report{3, true, true, {B}}});
  m.addMapperResult(Result{{6, T1}, Report{3, false, false, {B}}});
  m.addMapperResult(Result{{7, T1}, std::nullopt});
  m.addMapperResult(Result{{8, T1}, Report{4, false, true, {B}}});
  EXPECT_EQ(m.pairs().size(), 2u);
  EXPECT_EQ(m.loops(), 1);
  EXPECT_EQ(m.rejected(), 1);
  EXPECT_EQ(m.sweeps(), 6);
}

TEST(PlacementRig, MotionsTakeThePairsBetweenTheSweepsMeanStampFrames) {
  // The odometry turns about z at 0.5 rad/s and drives along x at 1 m/s (straight lines between
  // readings 0.1 s apart, so the interpolation is exact): T(t) = (t m, yaw 0.5 t).
  auto T = [](double t_s) { return rc::geometry::fromXyzRpy(t_s, 0, 0, 0, 0, 0.5 * t_s); };
  cal::PlacementMotions m;
  EXPECT_LT((m.odometryAt(5).matrix() - Isometry3d::Identity().matrix()).norm(), 1e-15);  // none yet
  for (int k = 20; k >= 0; --k) m.addOdometry(int64_t(k) * 100'000, T(0.1 * k));  // out of order: sorted
  EXPECT_THROW(m.addOdometry(5, Isometry3d(Eigen::Matrix4d::Constant(NAN))), cal::CalibrationError);
  // At a reading, between two (the rotation's slerp, the translation's line), before the first.
  EXPECT_LT((m.odometryAt(300'000).matrix() - T(0.3).matrix()).norm(), 1e-12);
  const Isometry3d half = m.odometryAt(350'000);
  EXPECT_NEAR(half.translation().x(), 0.35, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(half.rotation()).angle(), 0.175, 1e-12);
  EXPECT_LT((m.odometryAt(-7).matrix() - T(0).matrix()).norm(), 1e-12);
  // Sweep 1 from 0 s, beams at 0.2 and 0.6 s (mean 0.4 s); sweep 2 from 1.0 s, beams 1.1-1.5 s
  // (mean 1.3 s); sweep 3 has no beams: taken at its start.
  m.addSweep(1, T(0));
  m.addSweepStamps(1, 0, {200'000, 600'000});
  m.addSweep(2, T(1.0));
  m.addSweepStamps(2, 1'000'000, {1'100'000, 1'200'000, 1'300'000, 1'400'000, 1'500'000});
  m.addSweep(3, T(1.6));
  m.addSweepStamps(3, 1'600'000, {});
  const Isometry3d B = rc::geometry::fromXyzRpy(1, 0, 0, 0, 0, 0.5);
  ASSERT_TRUE(m.addRegistration(2, 1, B));
  ASSERT_TRUE(m.addRegistration(3, 2, B));
  const auto& p = m.pairs();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_LT((p[0].odometry.matrix() - (T(0).inverse() * T(1.0)).matrix()).norm(), 1e-12);
  EXPECT_LT((p[0].target_start_mid.matrix() - (T(0).inverse() * T(0.4)).matrix()).norm(), 1e-12);
  EXPECT_LT((p[0].source_start_mid.matrix() - (T(1.0).inverse() * T(1.3)).matrix()).norm(), 1e-12);
  for (const Isometry3d& M : {p[1].target_start_mid, p[1].source_start_mid})  // sweep 3 has none
    EXPECT_LT((M.matrix() - Isometry3d::Identity().matrix()).norm(), 1e-15);
  m.clear();
  EXPECT_LT((m.odometryAt(300'000).matrix() - Isometry3d::Identity().matrix()).norm(), 1e-15);
}

TEST(PlacementRig, CorrectRigFileMovesTheHeadAndTheCamerasByTheInverse) {
  const std::string dir = tempDir("rigfile");
  // Rig.Thermal.RobotFromPan absent: its default is moved and appended.
  writeText(dir + "/in.conf", "# a rig\nRig.Kind=rotating\n  Rig.RobotFromHead = 0.1 0 0.6 0 0 0\nRig.Camera.RobotFromCamera=0.15 0 0.55 0 0 0\nRig.Beta=1.0\n");
  const Isometry3d X = makeX(Vector3d(0.01, -0.02, 0.03), Vector3d(0.004, 0.005, -0.006));
  const auto c = cal::correctRigFile(dir + "/in.conf", dir + "/out.conf", X, {"a comment"});
  auto keys = rc::geometry::PropertiesFile::load(dir + "/out.conf");
  const Isometry3d head0 = rc::geometry::fromXyzRpy(0.1, 0, 0.6, 0, 0, 0);
  const Isometry3d rgb0 = rc::geometry::fromXyzRpy(0.15, 0, 0.55, 0, 0, 0);
  const Isometry3d pan0 = rc::geometry::fromXyzRpy(0, 0, 0.85, 0, 0, 0);  // readThermalMount's default
  EXPECT_LT((rc::geometry::readRig(keys).T_robot_head.matrix() - (X.inverse() * head0).matrix()).norm(), 1e-5);
  EXPECT_LT((rc::geometry::readCameraMount(keys).T_robot_body.matrix() - (X.inverse() * rgb0).matrix()).norm(), 1e-5);
  EXPECT_LT((rc::geometry::readThermalMount(keys).T_robot_pan.matrix() - (X.inverse() * pan0).matrix()).norm(), 1e-5);
  EXPECT_LT((c.after.T_robot_head.matrix() - (X.inverse() * head0).matrix()).norm(), 1e-12);
  EXPECT_LT((c.before.T_robot_pan.matrix() - pan0.matrix()).norm(), 1e-12);
  const std::string text = readText(dir + "/out.conf");
  EXPECT_EQ(text.rfind("# a comment\n# a rig\nRig.Kind=rotating\nRig.RobotFromHead=", 0), 0u) << text;
  EXPECT_NE(text.find("\nRig.Beta=1.0\nRig.Thermal.RobotFromPan="), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 7) << text;
  // The same file in place; a missing one is a RigError naming it.
  EXPECT_NO_THROW(cal::correctRigFile(dir + "/out.conf", dir + "/out.conf", X));
  EXPECT_THROW(cal::correctRigFile(dir + "/none.conf", dir + "/x.conf", X), rc::geometry::RigError);
  EXPECT_FALSE(fs::exists(dir + "/x.conf"));
  fs::remove_all(dir);
}

}  // namespace
