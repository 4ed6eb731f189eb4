// rc-calibrate pan-bundle end to end on a small simulated capture with known truth: the
// calibration in the loop (tools/experiments/common/sim_calibration.cpp, step 4) on
// etc/rigs/nodding.conf assembled with a seed's errors writes its capture
// (SimCalibrationConfig::pan_capture_dir: the frames it rendered, the sweeps it scanned, its
// thermal intrinsics) and fits in process; the command on that capture must give the in-process
// estimate (the same fits on the same data) and the true camera mount within the tolerances below;
// bad input exits 2 with one line and writes nothing, too few placements exit 3.
#include "sim_calibration.hpp"

#include <gtest/gtest.h>
#include <pan_capture.hpp>
#include <rc/calibration/extrinsics.hpp>
#include <rc/geometry/rig.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ex = rc::experiments;
namespace fs = std::filesystem;
using rc::calibration::rotationError;
using rc::calibration::translationError;
using rc::geometry::Isometry3d;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr std::uint64_t kSeed = 101;  // a tuning seed (issue 14: the reported seeds are 1..10)

std::string source(const std::string& rel) { return std::string(RC_SOURCE_DIR) + "/" + rel; }

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct CliRun {
  int status = -1;
  std::string out, err;
};

CliRun runCalibrate(const std::string& args, const std::string& dir) {
  const std::string o = dir + "/stdout.txt", e = dir + "/stderr.txt";
  const std::string cmd = std::string("'") + RC_CALIBRATE_BIN + "' pan-bundle " + args + " > '" + o + "' 2> '" + e + "'";
  const int st = std::system(cmd.c_str());
  CliRun r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = readText(o);
  r.err = readText(e);
  return r;
}

int lineCount(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

// The thermal camera's optical frame in the laser head's frame at pan q, as a rig file gives it.
Isometry3d cameraInHead(const std::string& rig_file, double q) {
  auto keys = rc::geometry::PropertiesFile::load(rig_file);
  const auto rig = rc::geometry::readRig(keys);
  const auto th = rc::geometry::readThermalMount(keys);
  Isometry3d R = Isometry3d::Identity();
  R.linear() = rc::geometry::Rz(q);
  return rig.T_robot_head.inverse() * th.T_robot_pan * R * th.camera.T_robot_body * th.camera.T_body_optical();
}
Isometry3d cameraInHead(const ex::SimRig& r, double q) { return r.T_robot_head.inverse() * r.T_robot_thermal(q); }

// One small capture for every test: the documented plan (8 directions x 2 leans) with 360-line
// sweeps (the experiment's 1080) and 12 hand-held views for the thermal intrinsics (its 50).
struct Fixture {
  std::string dir, capture, rig;
  ex::SimRig nominal;
  ex::RigTruth truth;
  ex::SimCalibration calib;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = (fs::temp_directory_path() / ("rc_pan_bundle_cli_" + std::to_string(::getpid()))).string();
    fs::remove_all(x.dir);
    fs::create_directories(x.dir);
    x.capture = x.dir + "/capture";
    x.rig = source("etc/rigs/nodding.conf");
    x.nominal = ex::nominalRig(x.rig);
    x.truth = ex::assembleRig(x.nominal, kSeed);
    // The laser's chain exact (as the rig file draws it): pan-bundle calibrates the camera against
    // the frame the laser measures in, and a nodding rig's chain error (its joint in the head, the
    // laser on the joint: 2 mm, 0.17 deg each) moves or bends that frame, which no camera
    // calibration sees. Every other error of the seed stays: the head on the robot, the pan base's
    // tilt and shift, the camera on the pan head, the lens (focal length, principal point, distortion).
    x.truth.rig.chain = x.nominal.chain;
    ex::SimCalibrationConfig c;
    c.scene_file = source("etc/scenes/calib-board.scene");
    c.rgb = false;
    c.thermal_views = 12;
    c.pan_sweep_lines = 360;
    c.pan_directions_deg = {-70, -50, -30, -10, 10, 30, 50, 70};  // 16 placements, half the procedure's (time)
    c.pan_capture_dir = x.capture;
    x.calib = ex::calibrateSimulatedRig(x.nominal, x.truth, kSeed, c);
    return x;
  }();
  return f;
}

}  // namespace

// The three parts share one capture (ctest runs each TEST in a process of its own, so one TEST).
namespace {

void theCaptureHoldsWhatTheCalibrationInTheLoopTook(const Fixture& f) {
  ASSERT_EQ(f.calib.pan_status, "fitted");
  ASSERT_EQ(f.calib.pan_axis_status, "fitted");
  const auto cap = rc::pan_capture::readCapture(f.capture);
  // Every placement the laser swept is in the capture; the in-process fit used those whose sweep
  // and at least two frames showed the board.
  EXPECT_GE(int(cap.placements.size()), f.calib.pan_placements);
  EXPECT_GE(int(cap.views.size()), f.calib.pan_views);
  EXPECT_EQ(cap.board.inner, cv::Size(5, 7));
  EXPECT_EQ(cap.intrinsics, "thermal.yml");
  for (const auto& v : cap.views) EXPECT_TRUE(fs::is_regular_file(cap.path(v.image))) << v.image;
  const auto grid = rc::pan_capture::readSweep(cap.path(cap.placements.front().sweep));
  EXPECT_EQ(grid.lines, 360);
  // The index's pan readings are the encoder's (quantised to the servo's 2 pi / 4096).
  for (const auto& v : cap.views) {
    const double steps = v.pan_rad / (2 * M_PI / 4096);
    EXPECT_NEAR(steps, std::round(steps), 1e-6);
  }
}

void reproducesTheInProcessEstimateAndRecoversTheTrueMount(const Fixture& f) {
  const std::string out = f.dir + "/estimated.conf";
  const auto r = runCalibrate("--capture '" + f.capture + "' --rig '" + f.rig + "' --out '" + out + "'", f.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("pan axis bundle: fitted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("residuals: corners"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[1/"), std::string::npos) << r.out;  // one progress line per placement
  // The same fits on the same data (PNG frames, float PLY points, the readings and the intrinsics
  // written to 17 digits): the in-process estimate to the rig file's written precision (1e-7 m,
  // 1e-9 rad).
  for (double q : {-60.0, 0.0, 60.0}) {
    const Isometry3d cli = cameraInHead(out, q * kDeg), in_process = cameraInHead(f.calib.rig, q * kDeg);
    EXPECT_LT(translationError(cli, in_process), 2e-6) << q;
    EXPECT_LT(rotationError(cli, in_process), 2e-6) << q;
  }
  // Against the truth, the camera in the head frame over the fusion's pan range. The drawing is off
  // by the seed's assembly error (the pan base's tilt and shift, the camera's mount: here about
  // 7.5 mm and 0.25 deg over the pan range); the estimate must be within 3 mm and 0.15 deg at every pan angle
  // (the bound of refinePanAxisJoint's unit test with outlines: 3 mm, 0.2 deg) and at most half the
  // drawing's error in position and a third in rotation (measured, seed 101: 2.59 mm, 0.075 deg
  // against the drawing's 7.54 mm, 0.247 deg), and within 3 sigma of its own reported 1 sigma
  // (0.71 mm, 0.75 mrad) plus the thermal lens's part (1 mm, 1 mrad: 12 views calibrate it, which
  // the bundle takes as exact).
  double worst_mm = 0, worst_deg = 0, drawn_mm = 0, drawn_deg = 0;
  for (double q = -60; q <= 60; q += 10) {
    const Isometry3d est = cameraInHead(out, q * kDeg), tru = cameraInHead(f.truth.rig, q * kDeg);
    const Isometry3d drawn = cameraInHead(f.nominal, q * kDeg);
    worst_mm = std::max(worst_mm, translationError(est, tru) * 1e3);
    worst_deg = std::max(worst_deg, rotationError(est, tru) / kDeg);
    drawn_mm = std::max(drawn_mm, translationError(drawn, tru) * 1e3);
    drawn_deg = std::max(drawn_deg, rotationError(drawn, tru) / kDeg);
  }
  std::printf("camera in the head frame, worst over -60..60 deg: estimate %.2f mm, %.3f deg; drawing %.2f mm, %.3f deg;"
              " 1 sigma %.2f mm, %.2f mrad\n", worst_mm, worst_deg, drawn_mm, drawn_deg,
              f.calib.pan_axis_camera_sigma_m * 1e3, f.calib.pan_axis_camera_sigma_rad * 1e3);
  EXPECT_LT(worst_mm, 3.0);
  EXPECT_LT(worst_deg, 0.15);
  EXPECT_LT(worst_mm, drawn_mm / 2);
  EXPECT_LT(worst_deg, drawn_deg / 3);
  EXPECT_LT(worst_mm, 3 * f.calib.pan_axis_camera_sigma_m * 1e3 + 1.0);
  EXPECT_LT(worst_deg * kDeg, 3 * f.calib.pan_axis_camera_sigma_rad + 1e-3);
  // The pan axis itself (the base's z in the head frame): the bundle's tilt correction must bring it
  // within 1.5 mrad of the truth (twice the camera's rotation 1 sigma, the same data fix both) and
  // to at most a quarter of the drawing's tilt (measured 0.27 mrad; the drawing 4.31 mrad).
  auto axisInHead = [](const Isometry3d& T_robot_head, const Isometry3d& T_robot_pan) {
    return Eigen::Vector3d((T_robot_head.inverse() * T_robot_pan).linear().col(2));
  };
  Isometry3d est_head, est_pan;
  {
    auto k = rc::geometry::PropertiesFile::load(out);
    est_head = rc::geometry::readRig(k).T_robot_head;
    est_pan = rc::geometry::readThermalMount(k).T_robot_pan;
  }
  const Eigen::Vector3d true_axis = axisInHead(f.truth.rig.T_robot_head, f.truth.rig.T_robot_pan);
  const double axis_mrad = std::acos(std::min(1.0, axisInHead(est_head, est_pan).dot(true_axis))) * 1e3;
  const double drawn_axis_mrad =
      std::acos(std::min(1.0, axisInHead(f.nominal.T_robot_head, f.nominal.T_robot_pan).dot(true_axis))) * 1e3;
  std::printf("pan axis in the head frame: estimate %.2f mrad off, drawing %.2f mrad\n", axis_mrad, drawn_axis_mrad);
  EXPECT_LT(axis_mrad, 1.5);
  EXPECT_LT(axis_mrad, drawn_axis_mrad / 4);
  // Every other line of the rig file is kept.
  auto keys = rc::geometry::PropertiesFile::load(out), orig = rc::geometry::PropertiesFile::load(f.rig);
  for (const char* k : {"Rig.Kind", "Rig.RobotFromHead", "Rig.Camera.RobotFromCamera", "Rig.Thermal.Portrait",
                        "Rig.Thermal.HFov", "Rig.Actuator.EncoderResolution"})
    EXPECT_EQ(keys.str(k, "?"), orig.str(k, "?")) << k;
}

// --no-axis: the joint fit alone, the drawn pan base kept, the camera on the pan head written.
void theJointFitAloneKeepsTheDrawnBase(const Fixture& f) {
  const std::string out = f.dir + "/joint_only.conf";
  const auto r = runCalibrate("--capture '" + f.capture + "' --rig '" + f.rig + "' --out '" + out + "' --no-axis", f.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("joint fit: fitted"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("pan axis bundle"), std::string::npos) << r.out;
  auto keys = rc::geometry::PropertiesFile::load(out), orig = rc::geometry::PropertiesFile::load(f.rig);
  EXPECT_EQ(keys.str("Rig.Thermal.RobotFromPan", "?"), orig.str("Rig.Thermal.RobotFromPan", "?"));
  EXPECT_NE(keys.str("Rig.Thermal.PanFromCamera", "?"), orig.str("Rig.Thermal.PanFromCamera", "?"));
}

void badInputExitsTwoWithOneLineAndWritesNothing(const Fixture& f) {
  const std::string d = f.dir + "/bad";
  fs::create_directories(d);
  const std::string out = d + "/never.conf";
  const std::string rig = " --rig '" + f.rig + "' --out '" + out + "'";
  // A capture folder whose index is `text` (the frames and sweeps of the good one).
  auto capture = [&](const std::string& name, const std::string& text) {
    const std::string c = d + "/" + name;
    fs::create_directories(c);
    for (const char* sub : {"thermal", "sweeps"})
      if (!fs::exists(c + "/" + sub)) fs::create_directory_symlink(fs::absolute(f.capture + "/" + sub), c + "/" + sub);
    fs::copy_file(f.capture + "/thermal.yml", c + "/thermal.yml", fs::copy_options::overwrite_existing);
    std::ofstream(c + "/capture.txt") << text;
    return c;
  };
  const std::string good = readText(f.capture + "/capture.txt");
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return at == std::string::npos ? s : s.replace(at, from.size(), to);
  };
  const struct {
    const char* what;
    std::string args;
    const char* message;
  } cases[] = {
      {"no --capture", rig, "--capture DIR is required"},
      {"no --rig", "--capture '" + f.capture + "' --out '" + out + "'", "--rig RIG.conf is required"},
      {"no --out", "--capture '" + f.capture + "' --rig '" + f.rig + "'", "--out NEW_RIG.conf is required"},
      {"unknown option", "--capture '" + f.capture + "'" + rig + " --frobnicate", "unknown option '--frobnicate'"},
      {"bad number", "--capture '" + f.capture + "'" + rig + " --corner-sigma fast", "--corner-sigma needs a number"},
      {"negative sigma", "--capture '" + f.capture + "'" + rig + " --max-sigma -1 0.003", "max_sigma"},
      {"missing folder", "--capture '" + d + "/nowhere'" + rig, "no capture folder"},
      {"not a capture", "--capture '" + d + "'" + rig, "not a pan-bundle capture"},
      {"missing rig", "--capture '" + f.capture + "' --rig '" + d + "/none.conf' --out '" + out + "'", "none.conf"},
      {"no format line", "--capture '" + capture("noformat", replaced("format rc-pan-capture 1\n", "")) + "'" + rig,
       "no 'format rc-pan-capture 1' line"},
      {"future version", "--capture '" + capture("v2", replaced("rc-pan-capture 1", "rc-pan-capture 2")) + "'" + rig,
       "version 2"},
      {"bad pan reading", "--capture '" + capture("badpan", replaced(" thermal/placement00_view0.png ", " thermal/placement00_view0.png x")) + "'" + rig,
       "capture.txt:"},
      {"unknown record", "--capture '" + capture("record", good + "lens 1\n") + "'" + rig, "unknown record 'lens'"},
      {"view of no placement", "--capture '" + capture("orphan", good + "view 99 a.png 0.1 1\n") + "'" + rig,
       "placement 99"},
      {"missing frame", "--capture '" + capture("frame", replaced("thermal/placement00_view0.png", "thermal/gone.png")) + "'" + rig,
       "cannot read image"},
      {"missing sweep", "--capture '" + capture("sweep", replaced("sweeps/placement00.ply", "sweeps/gone.ply")) + "'" + rig,
       "gone.ply"},
      {"no intrinsics", "--capture '" + capture("nolens", replaced("intrinsics thermal.yml\n", "")) + "'" + rig,
       "no thermal intrinsics"},
  };
  for (const auto& c : cases) {
    const auto r = runCalibrate(c.args, d);
    EXPECT_EQ(r.status, 2) << c.what << ": " << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << c.what << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.what << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.what;
  }
  // Two placements leave the camera free along the boards' planes: refused, exit 3.
  std::string two;
  {
    std::istringstream in(good);
    int placements = 0;
    for (std::string l; std::getline(in, l);) {
      if (l.rfind("placement ", 0) == 0) ++placements;
      if (placements <= 2 || (l.rfind("view ", 0) != 0 && l.rfind("placement ", 0) != 0)) two += l + "\n";
    }
  }
  const auto r = runCalibrate("--capture '" + capture("two", two) + "'" + rig, d);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("refused"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace

TEST(PanBundleCli, OnASimulatedCaptureWithKnownTruth) {
  const Fixture& f = fixture();
  {
    SCOPED_TRACE("the capture");
    theCaptureHoldsWhatTheCalibrationInTheLoopTook(f);
  }
  {
    SCOPED_TRACE("the estimate");
    reproducesTheInProcessEstimateAndRecoversTheTrueMount(f);
  }
  {
    SCOPED_TRACE("--no-axis");
    theJointFitAloneKeepsTheDrawnBase(f);
  }
  {
    SCOPED_TRACE("bad input");
    badInputExitsTwoWithOneLineAndWritesNothing(f);
  }
  fs::remove_all(f.dir);
}
