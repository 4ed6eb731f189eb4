// laser3d: a 2D laser range finder and the actuator that moves it, served as a 3D laser.
// RoboCompLaser3D.Laser3D (RoboComp's units) and rc.Laser3DExt (SI, stamps, typed errors), the
// line stream on the IceStorm topic "LaserLines" and sweep notices on "LaserSweeps".
#include "conversions.hpp"
#include "core.hpp"
#include "drivers_factory.hpp"

#include <cmath>
#include <optional>
#include <sstream>
#include <rc/runtime/component.hpp>
#include <rc/runtime/rig.hpp>
#include <rc/runtime/topics.hpp>

#include <atomic>
#include <chrono>
#include <map>
#include <thread>

using namespace rc::laser3d;
namespace rt = rc::runtime;

namespace {

[[noreturn]] void throwUnknown(const std::string& what) {
  // RoboComp's Laser3D declares no exceptions: the reason travels as an UnknownUserException.
  throw Ice::UnknownUserException(__FILE__, __LINE__, what);
}

struct State {
  explicit State(rt::Peer& p) : hw(p), core(p) {}
  rt::Rig rig;
  rt::Peer& hw;  // the laser and its actuator
  std::unique_ptr<LaserDriver> laser;
  std::unique_ptr<ActuatorDriver> actuator;
  // The sweep state machine, made when the laser first answers (it needs the laser's own spec).
  rt::Attached<Core> core;
  // The spec from config, until the laser has told its own (core's spec()); never written after start.
  rc::sensors::LaserSpec configured_spec;
  std::mutex mutex;  // guards the caches below
  std::map<int, std::shared_ptr<const rc::Sweep>> slice_sweeps;
  std::shared_ptr<const rc::Sweep> last_slice;
  std::shared_ptr<const RoboCompLaser3D::TLaserData> last_robocomp;
  int history = 4;
  rc::sensors::JointFitConfig joint_fit;  // Laser3D.JointFit*
  // Laser3D.StartSweep: a continuous sweep started as soon as the hardware first answers, so a
  // supervised restart goes back to scanning by itself.
  std::optional<SweepCommand> start_sweep;
  bool start_sweep_done = false;

  rc::sensors::LaserSpec spec() const {
    auto c = core.peek();
    return c ? c->spec() : configured_spec;
  }
};

// A command needs the laser attached: NotReady (state, last error, what to start) otherwise.
Core& coreFor(State& s, const char* op, std::shared_ptr<Core>& keep) {
  keep = s.core.require(op);
  return *keep;
}

class Laser3DI : public RoboCompLaser3D::Laser3D {
 public:
  explicit Laser3DI(State& s) : s_(s) {}
  void moveToAndSweepAtSpeed(float minAng, float maxAng, float speed, bool once, int numScans, int& nScans,
                             float& period, const Ice::Current&) override {
    robocomp([&] {
      std::shared_ptr<Core> keep;
      auto plan = coreFor(s_, "moveToAndSweepAtSpeed", keep).sweep(*s_.actuator, {minAng, maxAng, speed, once, numScans});
      nScans = plan.n_scans;
      period = float(plan.period_s);
    });
  }
  void stop(const Ice::Current&) override {
    robocomp([&] {
      std::shared_ptr<Core> keep;
      coreFor(s_, "stop", keep).stop(*s_.actuator);
    });
  }
  RoboCompLaser3D::TLaserData getLaserData(const Ice::Current&) override {
    // Data already acquired stays readable whatever the laser's state; RoboComp clients expect an
    // empty sweep before the first one.
    auto core = s_.core.peek();
    std::shared_ptr<const rc::sensors::Sweep> sweep = core ? core->lastSweep() : nullptr;
    if (!sweep) return {};
    std::lock_guard<std::mutex> lock(s_.mutex);
    if (!s_.last_robocomp || s_.last_robocomp->seqNumber != sweep->sweep_id)
      s_.last_robocomp = std::make_shared<const RoboCompLaser3D::TLaserData>(toRoboComp(*sweep, core->spec()));
    return *s_.last_robocomp;
  }
  RoboCompLaser3D::Laser3DConfData getLaserConfData(const Ice::Current&) override {
    return toRoboCompConf(s_.spec(), s_.laser->name(), s_.laser->device());
  }

 private:
  // RoboComp's Laser3D declares no exceptions: the typed reason travels in UnknownUserException's text.
  template <class F>
  void robocomp(F&& body) {
    try {
      body();
    } catch (const ArgumentError& e) {
      throwUnknown("::RoboCompLaser3D::InvalidArgument: " + std::string(e.what()));
    } catch (const HardwareError& e) {
      throwUnknown("::RoboCompGenericBase::HardwareFailedException: " + std::string(e.what()));
    } catch (const rt::NotReady& e) {
      throwUnknown("::RoboCompGenericBase::HardwareFailedException: " + std::string(e.what()));
    }
  }
  State& s_;
};

class Laser3DExtI : public rc::Laser3DExt {
 public:
  explicit Laser3DExtI(State& s) : s_(s) {}
  rc::LaserInfo getInfo(const Ice::Current&) override { return toSlice(s_.spec(), s_.rig, s_.laser->name()); }
  int sweep(float minAng, float maxAng, float speed, bool once, int numScans, float& periodS,
            const Ice::Current&) override {
    try {
      std::shared_ptr<Core> keep;
      auto plan = coreFor(s_, "sweep", keep).sweep(*s_.actuator, {minAng, maxAng, speed, once, numScans});
      periodS = float(plan.period_s);
      return plan.n_scans;
    } catch (const ArgumentError& e) {
      throw rc::InvalidArgument(e.argument, e.reason);
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    } catch (const rt::NotReady& e) {
      throw rc::HardwareFailed(e.what());
    }
  }
  void stop(const Ice::Current&) override {
    try {
      std::shared_ptr<Core> keep;
      coreFor(s_, "stop", keep).stop(*s_.actuator);
    } catch (const HardwareError& e) {
      throw rc::HardwareFailed(e.what());
    } catch (const rt::NotReady& e) {
      throw rc::HardwareFailed(e.what());
    }
  }
  rc::Laser3DStatus getStatus(const Ice::Current&) override {
    auto core = s_.core.peek();
    rc::Laser3DStatus out{};
    if (core) {
      const Status st = core->status();
      out = {st.sweeping, st.continuous, st.sweeps_done, st.sweeps_requested, float(st.command.min_rad),
             float(st.command.max_rad), float(st.command.speed_rad_s), float(st.joint_rad), st.lines_received,
             st.hardware_ok, st.last_error};
    }
    // The status says why commands are refused: the peer's state and what to start.
    if (!s_.hw.ready()) {
      out.hardwareOk = false;
      out.lastError = s_.hw.refusal("sweep");
    }
    return out;
  }
  GetLastSweepMarshaledResult getLastSweep(const Ice::Current& c) override {
    std::shared_ptr<const rc::Sweep> s;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      s = s_.last_slice;
    }
    if (!s) {
      if (!s_.hw.ready()) throw rc::NotAvailable("no complete sweep yet; " + s_.hw.refusal("sweep"));
      throw rc::NotAvailable("no complete sweep yet: call sweep() and wait one period");
    }
    return GetLastSweepMarshaledResult(*s, c);
  }
  GetSweepMarshaledResult getSweep(int id, const Ice::Current& c) override {
    std::shared_ptr<const rc::Sweep> s;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      auto it = s_.slice_sweeps.find(id);
      if (it != s_.slice_sweeps.end()) s = it->second;
    }
    if (!s) throw rc::NotAvailable("sweep " + std::to_string(id) + " is not in the recent history");
    return GetSweepMarshaledResult(*s, c);
  }

 private:
  State& s_;
};

void acquire(rt::Component& c, State& s, rt::TopicPublisher& lines_topic, rt::TopicPublisher& sweeps_topic) {
  std::shared_ptr<Core> core;  // this thread's handle on what s.core publishes
  auto on_line = [&](const rc::sensors::Line& line) {
    lines_topic.publish<rc::LaserLineTopicPrx>([&](rc::LaserLineTopicPrx& pub) {
      pub.pushLine(toSlice(line, core->spec()));
    });
  };
  auto on_sweep = [&](std::shared_ptr<const rc::sensors::Sweep> sw) {
    auto slice = std::make_shared<const rc::Sweep>(toSlice(*sw, core->spec()));
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.last_slice = slice;
      s.slice_sweeps[sw->sweep_id] = slice;
      while (int(s.slice_sweeps.size()) > s.history) s.slice_sweeps.erase(s.slice_sweeps.begin());
    }
    sweeps_topic.publish<rc::LaserSweepTopicPrx>([&](rc::LaserSweepTopicPrx& pub) {
      pub.sweepReady(sw->sweep_id, sw->lines, sw->line_stamps_us.front(), sw->line_stamps_us.back());
    });
  };
  rt::runDevice(
      c, s.hw,
      [&] {
        s.laser->open();
        s.actuator->open();
        // Every connection is a new session: the hardware (a restarted simulator, a power-cycled
        // laser) may start its clock again, and the core's line assembly and joint tracking must
        // not wait for stamps to pass those of the previous one.
        // A continuous sweep that was running when the connection went (a dropped SCIP link, a
        // restarted simulator) goes on over the new one: its client commanded it once.
        std::optional<SweepCommand> resume;
        if (core) {
          const Status was = core->status();
          if (was.sweeping && was.continuous) resume = was.command;
        }
        core = std::make_shared<Core>(s.rig, s.laser->spec(), s.history, s.joint_fit);
        s.core.set(core);
        core->setHardware(true, "");
        if (resume) {
          try {
            core->sweep(*s.actuator, *resume);
            rt::info("resuming the continuous sweep ", resume->min_rad, "..", resume->max_rad, " rad at ",
                     resume->speed_rad_s, " rad/s after the reconnection");
          } catch (const std::exception& e) {
            rt::warn("the continuous sweep could not be resumed: ", e.what());
          }
        } else if (s.start_sweep && !s.start_sweep_done) {
          s.start_sweep_done = true;
          try {
            const auto plan = core->sweep(*s.actuator, *s.start_sweep);
            rt::info("Laser3D.StartSweep: sweeping ", s.start_sweep->min_rad, "..", s.start_sweep->max_rad, " rad at ",
                     s.start_sweep->speed_rad_s, " rad/s, ", plan.period_s, " s per sweep");
          } catch (const std::exception& e) {
            rt::warn("Laser3D.StartSweep refused: ", e.what());
          }
        }
        rt::info("laser '", s.laser->name(), "' (", core->spec().model, ", ", core->spec().beams, " beams) and actuator '",
                 s.actuator->name(), "' ready");
      },
      [&] {
        auto scans = s.laser->read(200);
        auto readings = s.actuator->readings();
        core->process(*s.actuator, std::move(scans), readings, on_line, on_sweep);
      },
      [&](const std::string& error) {
        if (core) core->setHardware(false, error);
      });
}

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("laser3d", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    rt::Peer& hw = rt::devicePeer(c, "the laser", "Laser3D.Driver", [&] {
      return "connect the laser at Laser3D.Device (" + cfg.str("Laser3D.Device", "/dev/ttyACM0") + ")";
    });
    State s(hw);
    s.rig = rt::readRig(cfg);
    s.history = std::max(1, cfg.integer("Laser3D.SweepHistory", 4));
    if (const std::string v = cfg.str("Laser3D.StartSweep", ""); !v.empty()) {
      std::istringstream in(v);
      double lo = 0, hi = 0, speed = 0;
      std::string rest;
      if (!(in >> lo >> hi >> speed) || (in >> rest) || !std::isfinite(lo) || !std::isfinite(hi) || !std::isfinite(speed))
        throw rt::ConfigError("config key 'Laser3D.StartSweep' in " + cfg.source() +
                              " must be 'MIN MAX SPEED' (rad, rad, rad/s), got '" + v + "'");
      s.start_sweep = SweepCommand{lo, hi, speed, false, 0};
    }
    // The joint angle per beam: a local fit over the encoder readings (de-quantised), or the
    // plain interpolation between the two readings around each beam (docs/components.md).
    s.joint_fit.enabled = cfg.flag("Laser3D.JointFit", true);
    s.joint_fit.half_window_s = cfg.number("Laser3D.JointFitWindow", 0.15);
    s.joint_fit.resolution_rad = cfg.number("Laser3D.JointFitResolution", s.rig.actuator.encoder_resolution_rad);
    if (s.joint_fit.enabled) {
      try {
        s.joint_fit.validate();
      } catch (const std::invalid_argument& e) {
        throw rt::ConfigError("Laser3D.JointFitWindow / Laser3D.JointFitResolution in " + cfg.source() + ": " + e.what());
      }
    }
    c.setPeriod(cfg.integer("Laser3D.Period", 100));
    s.laser = makeLaserDriver(c);
    s.actuator = makeActuatorDriver(c, s.rig);
    s.configured_spec = s.laser->spec();

    rt::TopicPublisher lines_topic(c, cfg.str("Laser3D.LineTopic", "LaserLines"));
    rt::TopicPublisher sweeps_topic(c, cfg.str("Laser3D.SweepTopic", "LaserSweeps"));

    c.adapter("Laser3D")->add(std::make_shared<Laser3DI>(s), Ice::stringToIdentity("laser3d"));
    c.adapter("Laser3DExt")->add(std::make_shared<Laser3DExtI>(s), Ice::stringToIdentity("laser3dext"));
    c.addParameter("Laser3D.Driver", {s.laser->name(), "string", false, {}});
    c.addParameter("Laser3D.Actuator", {s.actuator->name(), "string", false, {}});
    c.addParameter("Rig.Kind", {s.rig.actuator.kind, "string", false, {}});

    // The compute loop watches the stream: a laser that is connected but silent is worth a line.
    int64_t last_lines = -1;
    auto last_change = std::chrono::steady_clock::now();
    bool silent = false;
    c.setCompute(
        [&] {
          auto core = s.core.peek();
          if (!core) return;
          const auto st = core->status();
          const auto now = std::chrono::steady_clock::now();
          if (st.lines_received != last_lines || !st.hardware_ok) {
            if (silent && st.hardware_ok) rt::info("laser lines flowing again");
            silent = false;
            last_lines = st.lines_received;
            last_change = now;
          } else if (!silent && now - last_change > std::chrono::seconds(2)) {
            rt::warn("no laser line for 2 s although the laser is connected");
            silent = true;
          }
        },
        0);
    rt::ComponentThread acq(c, [&] { acquire(c, s, lines_topic, sweeps_topic); });
    const int rc = c.run();
    acq.join();
    return rc;
  });
}
