// rc-calibrate laser-placement: a recording of a drive (docs/recording.md) is fused sweep by
// sweep as the fusion component fuses it (rc::fusion::StreamFusion with the shipped defaults,
// etc/fusion.conf; the laser lines and the odometry only: the registration uses the geometry) with
// the rig file's placement, each sweep goes to the mapper as the mapper component takes it
// (rc::mapping::Mapper, etc/mapper.conf's defaults), the mapper's accepted sequential
// registrations are paired with the odometry over the same interval, each pair between the two
// sweeps' mean-stamp frames (rc::calibration::PlacementMotions, fed the recording's odometry and
// each sweep's beam stamps, as the wide-area experiment) and rc::calibration::estimatePlacementHandEye gives the
// placement error X; the rig file is written with the head and the cameras moved by X^-1
// (rc::calibration::correctRigFile).
#include "laser_placement.hpp"
#include "cli_status.hpp"

#include <rc/calibration/placement_rig.hpp>
#include <rc/fusion/stream_fusion.hpp>
#include <rc/geometry/pose.hpp>
#include <rc/geometry/rig.hpp>
#include <rc/geometry/row_major34.hpp>
#include <rc/mapping/from_fused.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/recording/recording.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace rc::calibrate_tool {

const char* kLaserPlacementUsage =
    "       rc-calibrate laser-placement --recording FILE.rcrec --rig RIG.conf --out NEW_RIG.conf\n"
    "                               [--mapper-mode icp_odometry_loop|icp_odometry] [--method p2plane|p2p|gicp]\n"
    "                               [--voxel M] [--rotation-sigma RAD] [--translation-sigma M]\n"
    "                               [--prior-translation-sigma M] [--no-scale] [--min-pairs N]\n";

namespace {

namespace cal = rc::calibration;
namespace fu = rc::fusion;
namespace mp = rc::mapping;
namespace rec = rc::recording;
using Eigen::Isometry3d;

const char* kHelp =
    "usage: rc-calibrate laser-placement --recording FILE.rcrec --rig RIG.conf --out NEW_RIG.conf [options]\n"
    "The laser head's rigid placement on the robot (Rig.RobotFromHead) by hand-eye calibration: the\n"
    "recorded sweeps are fused (laser lines and odometry, the fusion's shipped defaults) with RIG.conf's\n"
    "placement and registered by the mapper (its shipped defaults); each accepted sequential\n"
    "registration against the odometry's motion over the same interval is one pair (B X = X A),\n"
    "taken between the two sweeps' mean-stamp frames (the odometry from each sweep's start to its\n"
    "beams' mean stamp).\n"
    "NEW_RIG.conf is RIG.conf with Rig.RobotFromHead, Rig.Camera.RobotFromCamera and\n"
    "Rig.Thermal.RobotFromPan moved by X^-1 (the cameras keep their calibration against the laser).\n"
    "The drive must both turn (roll, pitch) and drive straight (yaw); docs/calibration.md.\n"
    "  --recording FILE    a recording of the drive (rc-record; LaserLine, SweepReady, Odometry, LaserInfo)\n"
    "  --rig FILE          the rig file the recording's pipeline used (etc/rigs/*.conf)\n"
    "  --out FILE          the corrected rig file to write (may be --rig itself)\n"
    "  --mapper-mode M     icp_odometry_loop (default, as etc/mapper.conf) or icp_odometry\n"
    "  --method M          the registration: p2plane (default), p2p, gicp\n"
    "  --voxel M           the registration's down-sampling (default 0.05 m)\n"
    "  --rotation-sigma R  1 sigma of a pair's rotation mismatch (default 0.004 rad)\n"
    "  --translation-sigma M  1 sigma of a pair's translation mismatch (default 0.02 m)\n"
    "  --prior-translation-sigma M  prior on the placement's translation (default 0.005 m)\n"
    "  --no-scale          the odometry's translation scale fixed at 1 (default: estimated)\n"
    "  --min-pairs N       fewest pairs to accept (default 6)\n"
    "Exit status: 0 written; 2 bad input (a file missing or unreadable, too few motions);\n"
    "3 refused: the drive does not constrain the rotation (nothing written); 1 other errors.\n";

double number(const std::string& key, const std::string& v) {
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  if (v.empty() || !end || *end || !std::isfinite(d)) throw InputError(key + " needs a number, got '" + v + "'");
  return d;
}

Isometry3d fromPose34(const rec::Pose34& p) {
  rc::geometry::RowMajor34 m;
  for (size_t i = 0; i < 12; ++i) m[i] = p[i];
  return rc::geometry::fromRowMajor34Orthonormalised(m);
}

std::string fmtPose(const Isometry3d& T) {
  const auto v = rc::geometry::toXyzRpy(T);
  char buf[200];
  std::snprintf(buf, sizeof buf, "%.4f %.4f %.4f m, roll %.3f pitch %.3f yaw %.3f deg", v[0], v[1], v[2],
                v[3] * 180 / M_PI, v[4] * 180 / M_PI, v[5] * 180 / M_PI);
  return buf;
}

int run(int argc, char** argv) {
  std::string rec_path, rig_path, out_path;
  mp::MapperConfig mcfg;
  cal::PlacementHandEyeOptions he;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw InputError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (a == "--recording") rec_path = value();
    else if (a == "--rig") rig_path = value();
    else if (a == "--out") out_path = value();
    else if (a == "--mapper-mode") {
      const std::string m = value();
      try {
        mcfg.mode = mp::parseMode(m);
      } catch (const std::invalid_argument& e) {
        throw InputError(std::string("--mapper-mode: ") + e.what());
      }
      if (mcfg.mode != mp::MapperMode::IcpOdometry && mcfg.mode != mp::MapperMode::IcpOdometryLoop)
        throw InputError("--mapper-mode must be icp_odometry_loop or icp_odometry (the pairs need the odometry's guess and a registration), not '" + m + "'");
    } else if (a == "--method") mcfg.registration.method = value();
    else if (a == "--voxel") mcfg.registration.voxel_m = number(a, value());
    else if (a == "--rotation-sigma") he.rotation_sigma_rad = number(a, value());
    else if (a == "--translation-sigma") he.translation_sigma_m = number(a, value());
    else if (a == "--prior-translation-sigma") he.prior_translation_sigma_m = number(a, value());
    else if (a == "--no-scale") he.estimate_scale = false;
    else if (a == "--min-pairs") {
      const double n = number(a, value());
      if (n != std::floor(n) || n < 0 || n > 1e6) throw InputError("--min-pairs needs a whole number");
      he.min_pairs = int(n);
    }
    else if (!a.empty() && a[0] != '-') throw InputError("unexpected argument '" + a + "'");
    else throw InputError("unknown option '" + a + "' (rc-calibrate laser-placement --help)");
  }
  if (rec_path.empty()) throw InputError("--recording FILE.rcrec is required");
  if (rig_path.empty()) throw InputError("--rig RIG.conf is required");
  if (out_path.empty()) throw InputError("--out NEW_RIG.conf is required");
  if (mcfg.registration.method == "thermo")
    throw InputError("--method thermo needs temperatures; laser-placement fuses the geometry only (p2plane, p2p, gicp)");
  try {
    he.validate();
    mcfg.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  if (!std::filesystem::is_regular_file(rec_path)) throw InputError("no recording '" + rec_path + "'");

  // The rig as the pipeline had it.
  rc::geometry::Rig rig;
  try {
    auto keys = rc::geometry::PropertiesFile::load(rig_path);
    rig = rc::geometry::readRig(keys);
    rc::geometry::readCameraMount(keys);
    rc::geometry::readThermalMount(keys);
  } catch (const rc::geometry::RigError& e) {
    throw InputError(e.what());
  }

  std::optional<rec::Reader> reader;
  try {
    reader.emplace(rec_path);
  } catch (const std::exception& e) {
    throw InputError("'" + rec_path + "' is not a recording: " + e.what());
  }
  // The laser's chain as laser3d reported it (LaserInfo), as the fusion component takes it;
  // else the rig file's.
  fu::LaserRig lrig;
  lrig.chain = rig.chain;
  lrig.T_robot_head = rig.T_robot_head;
  bool have_info = false;
  {
    rec::Record r;
    while (reader->next(r))
      if (r.stream == rec::Stream::LaserInfo) {
        const auto info = r.as<rec::LaserInfoMsg>();
        lrig.chain.kind = info.kind;
        lrig.chain.T_head_joint = fromPose34(info.T_head_joint);
        lrig.chain.axis = Eigen::Vector3d(info.axis_x, info.axis_y, info.axis_z);
        lrig.chain.T_joint_laser = fromPose34(info.T_joint_laser);
        if (info.range_max_m > 0) {
          lrig.range_min_m = info.range_min_m;
          lrig.range_max_m = info.range_max_m;
        }
        have_info = true;
        break;
      }
    reader->rewind();
  }
  const auto& st = reader->streams();
  const auto count = [&](rec::Stream s) { return (unsigned long long)st[size_t(s)].records; };
  std::printf("recording %s: %llu laser lines, %llu sweeps announced, %llu odometry readings%s\n", rec_path.c_str(),
              count(rec::Stream::LaserLine), count(rec::Stream::SweepReady), count(rec::Stream::Odometry),
              reader->recovery().clean() ? "" : " (damaged: the intact part is used)");
  std::printf("laser chain from %s; head placed (Rig.RobotFromHead) at %s\n",
              have_info ? "the recording's LaserInfo" : rig_path.c_str(), fmtPose(lrig.T_robot_head).c_str());
  if (count(rec::Stream::LaserLine) == 0 || count(rec::Stream::Odometry) == 0)
    throw InputError("'" + rec_path + "' has no laser lines or no odometry: record the drive with laser3d and differentialrobot running");

  fu::StreamFusionConfig fcfg;  // the component's defaults (etc/fusion.conf)
  fcfg.assembly.wait_timeout_s = 3600;  // offline: nothing is late, every sweep waits for its data
  fu::StreamFusion core(lrig, fcfg);
  mp::Mapper mapper(mcfg, mp::makeRegistrar(mcfg.registration));
  cal::PlacementMotions motions;
  int fused = 0;
  auto on_fused = [&](const fu::FusedCloud& c) {
    ++fused;
    if (c.size() == 0) return;
    const auto r = mapper.addSweep(mp::mappingSweep(c));
    motions.addMapperResult(r, c);  // the pair between the sweeps' mean-stamp frames
    std::printf("sweep %d: %zu points", c.sweep_id, c.size());
    if (r.report)
      std::printf(", %s against sweep %d (fitness %.2f, rmse %.1f mm)%s",
                  r.report->accepted ? "registered" : "REJECTED", r.report->target_sweep_id, r.report->outcome.fitness,
                  r.report->outcome.inlier_rmse_m * 1e3, r.report->loop ? ", loop" : "");
    std::printf("\n");
    std::fflush(stdout);
  };
  // The recording's own stamps are the clock: a sweep is ready when its data is in.
  using Clock = fu::StreamFusion::Clock;
  int64_t last_us = 0;
  auto now = [&]() { return Clock::time_point(std::chrono::microseconds(last_us)); };
  rec::Record r;
  long long bad = 0;
  std::string first_bad;
  while (reader->next(r)) {
    try {
      switch (r.stream) {
        case rec::Stream::LaserLine: {
          auto m = r.as<rec::LaserLineMsg>();
          last_us = std::max(last_us, m.stamp_us);
          fu::LaserLineData d;
          d.stamp_us = m.stamp_us;
          d.seq = m.seq;
          d.sweep_id = m.sweep_id;
          d.beam_time_s = m.beam_time_s;
          d.angle_min_rad = m.angle_min_rad;
          d.angle_step_rad = m.angle_step_rad;
          d.ranges_m = std::move(m.ranges_m);
          d.intensities = std::move(m.intensities);
          d.joint_rad = std::move(m.joint_rad);
          d.echo_counts = std::move(m.echo_counts);
          core.addLine(std::move(d), now());
          break;
        }
        case rec::Stream::SweepReady: {
          const auto m = r.as<rec::SweepReadyMsg>();
          last_us = std::max(last_us, m.end_us);
          core.sweepReady(m.sweep_id, m.lines, now());
          core.process(now(), on_fused);
          break;
        }
        case rec::Stream::Odometry: {
          const auto m = r.as<rec::OdometryMsg>();
          last_us = std::max(last_us, m.stamp_us);
          Isometry3d T = Isometry3d::Identity();
          T.linear() = Eigen::Quaterniond(m.qw, m.qx, m.qy, m.qz).normalized().toRotationMatrix();
          T.translation() = Eigen::Vector3d(m.x, m.y, m.z);
          core.addOdometry(m.stamp_us, T, m.source, m.seq);
          motions.addOdometry(m.stamp_us, T);  // before the sweep it completes is fused
          core.process(now(), on_fused);
          break;
        }
        default:
          break;  // images, truth, meta: not used
      }
    } catch (const rec::RecordingError& e) {
      if (!bad++) first_bad = e.what();
    } catch (const fu::InvalidInput& e) {
      if (!bad++) first_bad = e.what();
    }
  }
  core.process(now() + std::chrono::hours(2), on_fused);
  if (bad) std::printf("%lld records ignored as malformed (first: %s)\n", bad, first_bad.c_str());
  const auto status = core.status();
  if (status.drops.total() || status.sweeps_failed)
    std::printf("fusion: %lld inputs dropped or gone without, %d sweeps failed%s%s\n", status.drops.total(),
                status.sweeps_failed, status.last_error.empty() ? "" : ": ", status.last_error.c_str());
  std::printf("%d sweeps fused, %d mapped (%d keyframes), %zu motion pairs, %d registrations rejected, %d loop closures;\n"
              "the pairs turned %.2f rad and drove %.2f m in all\n",
              fused, mapper.sweepsAdded(), mapper.keyframes(), motions.pairs().size(), motions.rejected(),
              mapper.loopClosures(), motions.turnedRad(), motions.drivenM());

  cal::PlacementHandEyeResult est;
  try {
    est = cal::estimatePlacementHandEye(motions.pairs(), he);
  } catch (const cal::CalibrationError& e) {
    if (e.kind() == cal::CalibrationError::Kind::Degenerate) {
      std::fprintf(stderr,
                   "rc-calibrate laser-placement: status Degenerate, refused, nothing written: %s (the turns' axes "
                   "give roll and pitch, the straight legs' directions yaw and pitch; these pairs turned %.2f rad and "
                   "drove %.2f m)\n",
                   e.what(), motions.turnedRad(), motions.drivenM());
      return 3;
    }
    if (e.kind() == cal::CalibrationError::Kind::TooFewPoints)
      throw InputError(std::string(e.what()) + " (" + std::to_string(fused) + " sweeps fused, " +
                       std::to_string(motions.rejected()) + " registrations rejected): record a longer drive");
    throw InputError(e.what());
  }
  const Eigen::AngleAxisd aa(est.X.rotation());
  const Eigen::Vector3d w = aa.axis() * aa.angle();
  const Eigen::Vector3d t = est.X.translation();
  std::printf("status ok: %d pairs (%d down-weighted), %d iterations\n", est.pairs, est.downweighted, est.iterations);
  std::printf("placement error X (sweeps as placed <- true robot frame):\n");
  std::printf("  rotation    %+.2f %+.2f %+.2f mrad (rotation vector, robot axes), 1 sigma %.2f %.2f %.2f mrad\n",
              w.x() * 1e3, w.y() * 1e3, w.z() * 1e3, est.rotation_sigma_rad.x() * 1e3, est.rotation_sigma_rad.y() * 1e3,
              est.rotation_sigma_rad.z() * 1e3);
  std::printf("  translation %+.1f %+.1f %+.1f mm, 1 sigma %.1f %.1f %.1f mm (prior %.1f mm)\n", t.x() * 1e3,
              t.y() * 1e3, t.z() * 1e3, est.translation_sigma_m.x() * 1e3, est.translation_sigma_m.y() * 1e3,
              est.translation_sigma_m.z() * 1e3, he.prior_translation_sigma_m * 1e3);
  if (he.estimate_scale)
    std::printf("odometry scale %.4f +- %.4f (true translation / odometry's)\n", est.odometry_scale, est.scale_sigma);
  else
    std::printf("odometry scale 1 (fixed, --no-scale)\n");
  std::printf("pair residuals RMS: rotation %.2f -> %.2f mrad, translation %.1f -> %.1f mm\n",
              est.rms_rotation_before_rad * 1e3, est.rms_rotation_after_rad * 1e3, est.rms_translation_before_m * 1e3,
              est.rms_translation_after_m * 1e3);
  char line[300];
  std::snprintf(line, sizeof line,
                "X rotation %+.2f %+.2f %+.2f mrad (sigma %.2f %.2f %.2f), translation %+.1f %+.1f %+.1f mm, "
                "odometry scale %.4f, %d pairs",
                w.x() * 1e3, w.y() * 1e3, w.z() * 1e3, est.rotation_sigma_rad.x() * 1e3,
                est.rotation_sigma_rad.y() * 1e3, est.rotation_sigma_rad.z() * 1e3, t.x() * 1e3, t.y() * 1e3,
                t.z() * 1e3, est.odometry_scale, est.pairs);
  cal::RigCorrection c;
  try {
    c = cal::correctRigFile(rig_path, out_path, est.X,
                            {"Rig.RobotFromHead, Rig.Camera.RobotFromCamera, Rig.Thermal.RobotFromPan: moved by X^-1,",
                             "rc-calibrate laser-placement --recording " + rec_path + " --rig " + rig_path + ":",
                             line});
  } catch (const rc::geometry::RigError& e) {
    throw InputError(e.what());
  }
  std::printf("Rig.RobotFromHead          %s\n", fmtPose(c.after.T_robot_head).c_str());
  std::printf("Rig.Camera.RobotFromCamera %s\n", fmtPose(c.after.T_robot_rgb).c_str());
  std::printf("Rig.Thermal.RobotFromPan   %s\n", fmtPose(c.after.T_robot_pan).c_str());
  std::printf("wrote %s\n", out_path.c_str());
  return 0;
}

}  // namespace

int laserPlacement(int argc, char** argv) {
  return runWithExitStatus("laser-placement", [&] { return run(argc, argv); });
}

}  // namespace rc::calibrate_tool
