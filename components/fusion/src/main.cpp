// fusion: every laser point of a sweep with its colour and temperature (desktop side). Subscribes
// to LaserLines and LaserSweeps (laser3d), RgbFrames (camera), ThermalFrames (thermalcamera) and
// Odometry (differentialrobot); fuses each complete sweep with rc::fusion (libs/fusion) once the
// frames and odometry covering it have arrived (or a timeout passed); serves rc::Fusion, publishes
// each FusedSweep on "FusedSweeps" and optionally writes each sweep's PLY into Fusion.SaveDir.
#include "config.hpp"

#include <RcCamera.h>
#include <RcFusion.h>
#include <RcLaser.h>
#include <RcOdometry.h>

#include <rc/io/output_path.hpp>
#include <rc/runtime/pose.hpp>
#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>
#include <rc/runtime/topics.hpp>


#include <atomic>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <mutex>

namespace rt = rc::runtime;
namespace fu = rc::fusion;
using rc::fusion::StreamFusion;

namespace {

// Slice -> library values. Malformed data throws fu::InvalidInput (logged by the caller).
using rc::runtime::fromSlice;
using rc::runtime::toSlice;

fu::CameraModel modelOf(const rc::CameraIntrinsics& k) {
  fu::CameraModel m;
  m.width = k.width;
  m.height = k.height;
  m.fx = k.fx;
  m.fy = k.fy;
  m.cx = k.cx;
  m.cy = k.cy;
  m.k1 = k.k1;
  m.k2 = k.k2;
  m.p1 = k.p1;
  m.p2 = k.p2;
  m.k3 = k.k3;
  try {
    m.validate();
  } catch (const std::exception& e) {
    throw fu::InvalidInput(std::string("intrinsics: ") + e.what());
  }
  return m;
}

rc::FusedSweep toSlice(const fu::FusedCloud& c) {
  rc::FusedSweep s;
  s.sweepId = c.sweep_id;
  s.startUs = c.start_us;
  s.endUs = c.end_us;
  s.worldFromRobotStart = toSlice(c.T_world_robot_start);
  s.worldFromRobotEnd = toSlice(c.T_world_robot_end);
  s.points = int(c.size());
  s.xyzWorld = c.xyz_world;
  s.xyzSensor = c.xyz_sensor;
  s.rgb.assign(c.rgb.begin(), c.rgb.end());
  s.temperatureC = c.temperature_c;
  s.intensity = c.intensity;
  s.glancingRad = c.glancing_rad;
  s.stampsUs.assign(c.stamps_us.begin(), c.stamps_us.end());
  s.flags.assign(c.flags.begin(), c.flags.end());
  s.thermalFrameIds.assign(c.thermal_frame_ids.begin(), c.thermal_frame_ids.end());
  s.hotThresholdC = c.hot_threshold_c;
  return s;
}

fu::LaserRig rigFrom(const rt::Rig& rig, const rc::LaserInfo* info) {
  fu::LaserRig r;
  r.chain = rig.chain;
  r.T_robot_head = rig.T_robot_head;
  if (info) {
    const auto& k = info->kinematics;
    r.chain.kind = k.kind;
    r.chain.T_head_joint = fromSlice(k.headFromJoint);
    r.chain.axis = Eigen::Vector3d(k.axisX, k.axisY, k.axisZ);
    r.chain.T_joint_laser = fromSlice(k.jointFromLaser);
    r.range_min_m = info->rangeMinM;
    r.range_max_m = info->rangeMaxM;
  }
  return r;
}

// The drops by cause, named as in the status (RcFusion.ice).
rc::DropCounts dropCounts(const fu::StreamFusionStatus& st, long long bad_inputs) {
  const fu::AssemblyDrops& d = st.drops;
  return {{"linesMissed", d.lines_missed},
          {"linesLate", d.lines_late},
          {"linesOutOfOrder", d.lines_out_of_order},
          {"linesOverflow", d.lines_overflow},
          {"rgbMissed", d.rgb_missed},
          {"rgbLate", d.rgb_late},
          {"rgbOutOfOrder", d.rgb_out_of_order},
          {"thermalMissed", d.thermal_missed},
          {"thermalLate", d.thermal_late},
          {"thermalOutOfOrder", d.thermal_out_of_order},
          {"odometryMissed", d.odometry_missed},
          {"odometryLate", d.odometry_late},
          {"sweepsOverflow", d.sweeps_overflow},
          {"sweepsNoOdometry", d.sweeps_no_odometry},
          {"sweepsTimedOut", d.sweeps_timed_out},
          {"sweepsFailed", st.sweeps_failed},
          {"badInputs", bad_inputs}};
}

// "name n, ..." of the non-zero counts ("none" when all are zero).
std::string describeDrops(const rc::DropCounts& d) {
  std::string out;
  for (const auto& [k, n] : d)
    if (n) out += (out.empty() ? "" : ", ") + k + " " + std::to_string(n);
  return out.empty() ? "none" : out;
}

struct Shared {
  std::unique_ptr<StreamFusion> core;
  size_t kept_sweeps = 0;  // Fusion.Victims.KeptSweeps
  std::string output_dir;
  std::atomic<long long> bad_inputs{0};
  std::mutex log_mutex;
  std::string last_bad;
  void bad(const std::string& what) {
    ++bad_inputs;
    std::lock_guard<std::mutex> lock(log_mutex);
    if (what != last_bad) {
      rt::warn("ignored input: ", what);
      last_bad = what;
    }
  }
};

class LinesI : public rc::LaserLineTopic {
 public:
  explicit LinesI(Shared& s) : s_(s) {}
  void pushLine(rc::LaserLine l, const Ice::Current&) override {
    try {
      fu::LaserLineData d;
      d.stamp_us = l.stampUs;
      d.seq = l.seq;
      d.sweep_id = l.sweepId;
      d.beam_time_s = l.beamTimeS;
      d.angle_min_rad = l.angleMinRad;
      d.angle_step_rad = l.angleStepRad;
      d.ranges_m = std::move(l.rangesM);
      d.intensities = std::move(l.intensities);
      d.joint_rad = std::move(l.jointRad);
      d.echo_counts.assign(l.echoCounts.begin(), l.echoCounts.end());
      s_.core->addLine(std::move(d));
    } catch (const std::exception& e) {
      s_.bad(e.what());
    }
  }

 private:
  Shared& s_;
};

class SweepsI : public rc::LaserSweepTopic {
 public:
  explicit SweepsI(Shared& s) : s_(s) {}
  void sweepReady(int id, int lines, long long start, long long end, const Ice::Current&) override {
    s_.core->sweepReady(id, lines);
  }

 private:
  Shared& s_;
};

class RgbI : public rc::RgbFrameTopic {
 public:
  explicit RgbI(Shared& s) : s_(s) {}
  void pushFrame(rc::RgbFrame f, const Ice::Current&) override {
    try {
      fu::RgbImage im;
      im.stamp_us = f.stampUs;
      im.frame_id = f.frameId;
      im.model = modelOf(f.intrinsics);
      im.bgr.resize(f.bgr.size());
      std::memcpy(im.bgr.data(), f.bgr.data(), f.bgr.size());
      s_.core->addRgb(std::move(im));
    } catch (const std::exception& e) {
      s_.bad(e.what());
    }
  }

 private:
  Shared& s_;
};

class ThermalI : public rc::ThermalFrameTopic {
 public:
  explicit ThermalI(Shared& s) : s_(s) {}
  void pushFrame(rc::ThermalFrame f, const Ice::Current&) override {
    try {
      fu::ThermalImage im;
      im.stamp_us = f.stampUs;
      im.frame_id = f.frameId;
      im.model = modelOf(f.intrinsics);
      im.temperature_c = std::move(f.temperatureC);
      s_.core->addThermal(std::move(im), f.panRad);
    } catch (const std::exception& e) {
      s_.bad(e.what());
    }
  }

 private:
  Shared& s_;
};

class OdometryI : public rc::OdometryTopic {
 public:
  explicit OdometryI(Shared& s) : s_(s) {}
  void pushOdometry(rc::Odometry o, const Ice::Current&) override {
    try {
      Eigen::Quaterniond q(o.qw, o.qx, o.qy, o.qz);
      if (!(q.norm() > 0.5 && q.norm() < 2)) throw fu::InvalidInput("odometry quaternion is not unit length");
      fu::Isometry3d T = fu::Isometry3d::Identity();
      T.linear() = q.normalized().toRotationMatrix();
      T.translation() = Eigen::Vector3d(o.x, o.y, o.z);
      s_.core->addOdometry(o.stampUs, T, o.source, o.seq);
    } catch (const std::exception& e) {
      s_.bad(e.what());
    }
  }

 private:
  Shared& s_;
};

class FusionI : public rc::Fusion {
 public:
  explicit FusionI(Shared& s) : s_(s) {}
  rc::FusionStatus getStatus(const Ice::Current&) override {
    const auto st = s_.core->status();
    return {st.lines, st.rgb, st.thermal, st.odometry, st.sweeps_fused, st.last_sweep_id, st.last_seconds,
            st.hot_threshold_c, st.last_error, dropCounts(st, s_.bad_inputs)};
  }
  GetLastSweepMarshaledResult getLastSweep(const Ice::Current& c) override {
    auto l = s_.core->last();
    if (!l) throw rc::NotAvailable("no sweep fused yet: waiting for a complete sweep with its frames and odometry");
    return GetLastSweepMarshaledResult(toSlice(*l), c);
  }
  GetSweepMarshaledResult getSweep(int id, const Ice::Current& c) override {
    auto l = s_.core->sweep(id);
    if (!l) throw rc::NotAvailable("sweep " + std::to_string(id) + " is not among the recently fused sweeps");
    return GetSweepMarshaledResult(toSlice(*l), c);
  }
  rc::VictimSeq getVictims(const Ice::Current&) override { return victimSlices(s_.core->victims()); }
  rc::VictimSeq getVictimsPlaced(rc::SweepPoseSeq poses, const Ice::Current&) override {
    std::vector<fu::SweepPlacement> placements;
    placements.reserve(poses.size());
    for (const auto& p : poses)
      placements.push_back({p.stampUs, rt::fromSlice(p.worldFromRobotOdometry), rt::fromSlice(p.worldFromRobot)});
    const auto st = s_.core->status();
    if (st.sweeps_fused > 0 && placements.empty())
      throw rc::NotAvailable("no sweep poses given: the mapper has mapped no sweep yet (Mapper.getSweepPoses)");
    if (s_.kept_sweeps == 0) throw rc::NotAvailable("no victim evidence is kept (Fusion.Victims.KeptSweeps=0)");
    size_t unmatched = 0;
    std::vector<fu::TrackedVictim> placed;
    try {
      placed = s_.core->victimsPlaced(placements, &unmatched);
    } catch (const fu::InvalidInput& e) {
      throw rc::InvalidArgument("poses", e.what());
    }
    if (unmatched) rt::warn("getVictimsPlaced: ", unmatched, " of ", st.victim_evidence_kept, " kept sweeps had no mapper pose: placed by the nearest in time");
    if (st.victim_evidence_dropped)
      rt::warn("getVictimsPlaced: the oldest ", st.victim_evidence_dropped, " sweeps' evidence was dropped (Fusion.Victims.KeptSweeps ",
               st.victim_evidence_kept, "): victims seen only then are missing");
    return victimSlices(placed);
  }

 private:
  static rc::VictimSeq victimSlices(const std::vector<fu::TrackedVictim>& victims) {
    rc::VictimSeq out;
    for (const auto& v : victims) {
      rc::Victim o;
      o.id = v.id;
      o.x = v.centroid.x();
      o.y = v.centroid.y();
      o.z = v.centroid.z();
      const Eigen::Vector3d e = v.max - v.min;
      o.sizeX = e.x();
      o.sizeY = e.y();
      o.sizeZ = e.z();
      o.peakC = v.peak_c;
      o.meanC = v.mean_c;
      o.points = v.points;
      o.seenStampsUs.assign(v.seen_stamps_us.begin(), v.seen_stamps_us.end());
      o.lengthM = v.length_m;
      o.widthM = v.width_m;
      o.heightM = v.height_m;
      o.posture = fu::postureName(v.posture);
      o.confidence = float(v.confidence.value);
      o.confidenceTemperature = float(v.confidence.temperature);
      o.confidenceShape = float(v.confidence.shape);
      o.confidenceEvidence = float(v.confidence.evidence);
      o.bodyPoints = v.body_points;
      o.thermalFrameIds.assign(v.thermal_frame_ids.begin(), v.thermal_frame_ids.end());
      out.push_back(std::move(o));
    }
    return out;
  }

 public:
  void save(int sweep_id, std::string name, const Ice::Current&) override {
    std::string path;
    try {
      path = rc::io::safeOutputPath(s_.output_dir, name);
    } catch (const rc::io::OutputPathError& e) {
      throw rc::InvalidArgument("fileName", e.what());
    }
    fu::FusedCloud cloud;
    if (sweep_id >= 0) {
      auto c = s_.core->sweep(sweep_id);
      if (!c) throw rc::NotAvailable("sweep " + std::to_string(sweep_id) + " is not among the recently fused sweeps");
      cloud = *c;
    } else {
      const auto h = s_.core->history();
      if (h.empty()) throw rc::NotAvailable("no sweep fused yet");
      cloud = fu::concatenate(h);
    }
    try {
      std::filesystem::create_directories(std::filesystem::path(path).parent_path());
      fu::writeFusedCloud(path, cloud);
    } catch (const std::exception& e) {
      throw rc::InvalidArgument("fileName", std::string("cannot write '") + path + "': " + e.what());
    }
  }
  void setHotThreshold(float c, const Ice::Current&) override {
    try {
      s_.core->setHotThreshold(c);
    } catch (const fu::InvalidInput& e) {
      throw rc::InvalidArgument("celsius", e.what());
    }
  }

 private:
  Shared& s_;
};

}  // namespace


int main(int argc, char* argv[]) {
  return rt::runMain("fusion", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    Shared s;
    const rt::Rig rig = rt::readRig(cfg);
    fu::StreamFusionConfig cc;
    try {
      cc = rc::fusioncomp::readFusionConfig(cfg);
    } catch (const fu::FusionError& e) {
      throw rt::ConfigError(e.what());
    }
    s.core = std::make_unique<StreamFusion>(rigFrom(rig, nullptr), cc);
    s.kept_sweeps = cc.victim_evidence_max;
    s.output_dir = cfg.path("Fusion.OutputDir", "../out/fusion");
    const std::string save_dir = cfg.str("Fusion.SaveDir", "").empty() ? "" : cfg.path("Fusion.SaveDir", "");
    c.setPeriod(cfg.integer("Fusion.Period", 50));

    auto adapter = c.adapter("Fusion");
    adapter->add(std::make_shared<FusionI>(s), Ice::stringToIdentity("fusion"));
    auto subs = c.adapter("Subscriptions");
    rt::TopicSubscriber lines(c, cfg.str("Fusion.LineTopic", "LaserLines"), subs, std::make_shared<LinesI>(s));
    rt::TopicSubscriber sweeps(c, cfg.str("Fusion.SweepTopic", "LaserSweeps"), subs, std::make_shared<SweepsI>(s));
    rt::TopicSubscriber rgb(c, cfg.str("Fusion.RgbTopic", "RgbFrames"), subs, std::make_shared<RgbI>(s));
    rt::TopicSubscriber thermal(c, cfg.str("Fusion.ThermalTopic", "ThermalFrames"), subs, std::make_shared<ThermalI>(s));
    rt::TopicSubscriber odom(c, cfg.str("Fusion.OdometryTopic", "Odometry"), subs, std::make_shared<OdometryI>(s));
    rt::TopicPublisher fused(c, cfg.str("Fusion.FusedTopic", "FusedSweeps"));
    c.addParameter("Fusion.OdometrySource", {cc.assembly.odometry_source, "string", false, {}});
    c.addParameter("Fusion.SaveDir", {save_dir, "string", false, {}});

    // The laser's kinematics from laser3d (authoritative; the rig file's until it answers).
    std::atomic<bool> have_info{false};
    rc::Laser3DExtPrxPtr laser;
    if (cfg.has("Laser3DExtProxy") && !cfg.str("Laser3DExtProxy", "").empty())
      laser = c.proxy<rc::Laser3DExtPrx>("Laser3DExtProxy", "laser3d (tools/rc run laser3d)");
    else
      rt::warn("Laser3DExtProxy is not set: using the rig file's kinematics");
    rt::Backoff info_backoff(5.0);
    c.addMaintenance([&] {
      if (have_info || !laser || !info_backoff.due()) return;
      try {
        const rc::LaserInfo info = laser->ice_timeout(2000)->getInfo();
        s.core->setLaserRig(rigFrom(rig, &info));
        have_info = true;
        info_backoff.succeed();
        rt::info("laser kinematics from laser3d: ", info.kinematics.kind, ", ", info.beams, " beams");
      } catch (const std::exception& e) {
        const double d = info_backoff.fail();
        rt::warn("laser3d does not answer getInfo (", rt::describe(e), "); retry in ", d, " s");
      }
    });

    long long drops_logged = 0;
    c.setCompute(
        [&] {
          s.core->process(StreamFusion::Clock::now(), [&](const fu::FusedCloud& cloud) {
            const rc::FusedSweep msg = toSlice(cloud);
            fused.publish<rc::FusedSweepTopicPrx>([&](rc::FusedSweepTopicPrx& pub) { pub.pushSweep(msg); });
            if (!save_dir.empty()) {
              char name[64];
              std::snprintf(name, sizeof name, "sweep_%06d.ply", cloud.sweep_id);
              try {
                std::filesystem::create_directories(save_dir);
                fu::writeFusedPly((std::filesystem::path(save_dir) / name).string(), cloud);
              } catch (const std::exception& e) {
                rt::warn("cannot save ", name, " in ", save_dir, ": ", e.what());
              }
            }
            rt::info("sweep ", cloud.sweep_id, ": ", cloud.size(), " points fused");
            const auto st = s.core->status();
            if (st.victim_evidence_dropped == 1)
              rt::warn("victim evidence: Fusion.Victims.KeptSweeps (", st.victim_evidence_kept,
                       ") reached, the oldest sweeps' evidence is dropped from now on (getVictimsPlaced loses their victims)");
            const long long total = st.drops.total() + st.sweeps_failed + s.bad_inputs;
            if (total != drops_logged) {
              rt::warn("drops so far: ", describeDrops(dropCounts(st, s.bad_inputs)));
              drops_logged = total;
            }
          });
        },
        c.period());
    const int code = c.run();
    rt::info("drops over the run: ", describeDrops(dropCounts(s.core->status(), s.bad_inputs)));
    return code;
  });
}
