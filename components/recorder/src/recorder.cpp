#include "recorder.hpp"

#include "conversions.hpp"

#include <RcSimulator.h>

#include <rc/recording/recording.hpp>
#include <rc/runtime/topics.hpp>

#include <atomic>
#include <cinttypes>
#include <cstdio>
#include <thread>

namespace rc::recorder {

namespace rt = rc::runtime;
namespace rec = rc::recording;

namespace {

int64_t unixNowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Writes records, counting failures instead of throwing into Ice's dispatch.
class Sink {
 public:
  explicit Sink(rec::Writer& w) : w_(w) {}
  template <class Msg>
  void put(const Msg& m) {
    try {
      w_.write(m);
    } catch (const std::exception& e) {
      if (failures_++ == 0) rt::error("cannot write the recording: ", e.what());
    }
  }
  uint64_t failures() const { return failures_; }

 private:
  rec::Writer& w_;
  std::atomic<uint64_t> failures_{0};
};

class LineI : public rc::LaserLineTopic {
 public:
  explicit LineI(Sink& s) : s_(s) {}
  void pushLine(rc::LaserLine line, const Ice::Current&) override { s_.put(toRecord(line)); }

 private:
  Sink& s_;
};
class SweepI : public rc::LaserSweepTopic {
 public:
  explicit SweepI(Sink& s) : s_(s) {}
  void sweepReady(int id, int lines, long long start, long long end, const Ice::Current&) override {
    s_.put(rec::SweepReadyMsg{id, lines, start, end});
  }

 private:
  Sink& s_;
};
class RgbI : public rc::RgbFrameTopic {
 public:
  explicit RgbI(Sink& s) : s_(s) {}
  void pushFrame(rc::RgbFrame f, const Ice::Current&) override { s_.put(toRecord(f)); }

 private:
  Sink& s_;
};
class ThermalI : public rc::ThermalFrameTopic {
 public:
  explicit ThermalI(Sink& s) : s_(s) {}
  void pushFrame(rc::ThermalFrame f, const Ice::Current&) override { s_.put(toRecord(f)); }

 private:
  Sink& s_;
};
class OdometryI : public rc::OdometryTopic {
 public:
  explicit OdometryI(Sink& s) : s_(s) {}
  void pushOdometry(rc::Odometry o, const Ice::Current&) override { s_.put(toRecord(o)); }

 private:
  Sink& s_;
};

void printSummary(const rec::StreamTable& t, uint64_t bytes, double seconds, const std::string& path) {
  std::printf("recorded %s: %.1f s, %" PRIu64 " bytes\n", path.c_str(), seconds, bytes);
  for (int s = 1; s < rec::kStreamCount; ++s) {
    if (!t[s].records) continue;
    const double span = (t[s].last_us - t[s].first_us) * 1e-6;
    std::printf("  %-12s %8" PRIu64 " records %12" PRIu64 " bytes  %.3f .. %.3f s (%.1f Hz)\n",
                rec::streamName(rec::Stream(s)), t[s].records, t[s].bytes, t[s].first_us * 1e-6, t[s].last_us * 1e-6,
                span > 0 ? (t[s].records - 1) / span : 0.0);
  }
  std::fflush(stdout);
}

}  // namespace

int runRecorder(rt::Component& c) {
  auto& cfg = c.config();
  const std::string file = cfg.required("Recorder.File", "the recording to write, e.g. out/run.rcrec");
  const double duration_s = cfg.number("Recorder.DurationS", 0.0);
  if (duration_s < 0) throw rt::ConfigError("Recorder.DurationS must be >= 0 (0: until stopped)");
  rec::WriterOptions wo;
  wo.chunk_period_s = cfg.number("Recorder.ChunkPeriodS", 0.5);
  wo.sync = cfg.flag("Recorder.Sync", true);
  try {
    wo.validate();
  } catch (const std::invalid_argument& e) {
    throw rt::ConfigError(std::string("Recorder.ChunkPeriodS: ") + e.what());
  }
  const double truth_hz = cfg.number("Recorder.TruthRateHz", 20.0);
  if (!(truth_hz > 0 && truth_hz <= 1000)) throw rt::ConfigError("Recorder.TruthRateHz must be in (0, 1000]");

  rec::Writer writer(file, wo);
  Sink sink(writer);
  rt::info("recording to ", file, duration_s > 0 ? rt::cat(" for ", duration_s, " s") : std::string(" until stopped"));
  writer.write(rec::MetaMsg{unixNowUs(), "recorder", "rc recorder, format version " + std::to_string(rec::kVersion)});
  writer.write(rec::MetaMsg{unixNowUs(), "config", cfg.source()});

  auto adapter = c.adapter("Recorder");
  std::vector<std::unique_ptr<rt::TopicSubscriber>> subs;
  auto subscribe = [&](const std::string& key, const std::string& dflt, Ice::ObjectPtr servant) {
    const std::string topic = cfg.str(key, dflt);
    if (topic.empty() || topic == "-") return;
    subs.push_back(std::make_unique<rt::TopicSubscriber>(c, topic, adapter, servant));
  };
  subscribe("Recorder.LineTopic", "LaserLines", std::make_shared<LineI>(sink));
  subscribe("Recorder.SweepTopic", "LaserSweeps", std::make_shared<SweepI>(sink));
  subscribe("Recorder.RgbTopic", "RgbFrames", std::make_shared<RgbI>(sink));
  subscribe("Recorder.ThermalTopic", "ThermalFrames", std::make_shared<ThermalI>(sink));
  subscribe("Recorder.OdometryTopic", "Odometry", std::make_shared<OdometryI>(sink));

  // The laser's description, once, when laser3d answers.
  if (!cfg.str("Recorder.Laser3DExtProxy", "").empty()) {
    auto l3d = c.proxy<rc::Laser3DExtPrx>("Recorder.Laser3DExtProxy", "laser3d's Laser3DExt")->ice_timeout(1000);
    auto done = std::make_shared<std::atomic<bool>>(false);
    auto backoff = std::make_shared<rt::Backoff>(5.0);
    c.addMaintenance([l3d, done, backoff, &sink] {
      if (*done || !backoff->due()) return;
      try {
        sink.put(toRecord(l3d->getInfo(), unixNowUs()));
        *done = true;
        rt::info("laser description recorded");
      } catch (const Ice::Exception&) {
        backoff->fail();
      }
    });
  }

  // Truth from the simulator, at a rate, on the compute thread.
  std::shared_ptr<rc::simhw::SimControlPrx> sim;
  if (!cfg.str("Recorder.SimControlProxy", "").empty())
    sim =
        c.proxy<rc::simhw::SimControlPrx>("Recorder.SimControlProxy", "the simulator's SimControl")->ice_timeout(1000);
  rt::Backoff sim_backoff(5.0);
  bool sim_warned = false;
  int64_t last_truth = INT64_MIN;
  const auto t0 = std::chrono::steady_clock::now();
  c.setCompute(
      [&] {
        if (duration_s > 0 && std::chrono::steady_clock::now() - t0 >= std::chrono::duration<double>(duration_s)) {
          rt::info("duration reached: stopping");
          c.shutdown();
          return;
        }
        if (!sim || !sim_backoff.due()) return;
        try {
          const int64_t now = sim->getStatus().nowUs;
          if (now == last_truth) return;  // the simulator's clock has not moved
          rec::TruthPoseMsg m;
          m.stamp_us = now;
          m.frame = "robot";
          m.T_world_frame = rc::runtime::toRowMajor34(sim->getRobotPose(now));
          sink.put(m);
          last_truth = now;
          if (sim_warned) rt::info("simulator truth flowing again");
          sim_warned = false;
          sim_backoff.succeed();
        } catch (const Ice::Exception& e) {
          sim_backoff.fail();
          if (!sim_warned) rt::warn("no truth from the simulator (", rt::describe(e), "); retrying");
          sim_warned = true;
        }
      },
      int(1000.0 / truth_hz));
  c.addParameter("Recorder.File", {file, "string", false, {}});

  const int code = c.run();
  subs.clear();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  try {
    writer.close();
  } catch (const std::exception& e) {
    rt::error("closing the recording failed: ", e.what());
    return 1;
  }
  printSummary(writer.streams(), writer.bytesWritten(), secs, file);
  if (sink.failures()) {
    rt::error(sink.failures(), " records could not be written");
    return 1;
  }
  return code;
}

// ---------------- replay ----------------

int runReplay(rt::Component& c, const ReplayOptions& o) {
  auto& cfg = c.config();
  rec::Reader reader(o.file);
  const rec::Recovery& rv = reader.recovery();
  if (!rv.clean()) {
    rt::warn(o.file, ": ", rv.summary());
    for (size_t i = 0; i < rv.problems.size() && i < 5; ++i) rt::warn("  ", rv.problems[i]);
  }
  struct Out {
    std::unique_ptr<rt::TopicPublisher> pub;
    uint64_t sent = 0;
  };
  std::map<rec::Stream, Out> outs;
  auto topic = [&](rec::Stream s, const std::string& key, const std::string& dflt) {
    const std::string t = cfg.str(key, dflt);
    if (!t.empty() && t != "-" && reader.streams()[size_t(s)].records)
      outs[s].pub = std::make_unique<rt::TopicPublisher>(c, t);
  };
  topic(rec::Stream::LaserLine, "Recorder.LineTopic", "LaserLines");
  topic(rec::Stream::SweepReady, "Recorder.SweepTopic", "LaserSweeps");
  topic(rec::Stream::RgbFrame, "Recorder.RgbTopic", "RgbFrames");
  topic(rec::Stream::ThermalFrame, "Recorder.ThermalTopic", "ThermalFrames");
  topic(rec::Stream::Odometry, "Recorder.OdometryTopic", "Odometry");

  int code = rv.clean() ? 0 : 3;
  rt::ComponentThread worker(c, [&] {
    while (!c.running() && !c.stopping()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    // Every publisher attached before the first record, or nothing is sent.
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
    for (auto& [s, out] : outs)
      while (!out.pub->get<Ice::ObjectPrx>() && !c.stopping()) {
        if (std::chrono::steady_clock::now() > deadline) {
          rt::error("rcnode unreachable (TopicManager.Proxy '", cfg.str("TopicManager.Proxy", ""),
                    "'): start tools/rcnode");
          code = 1;
          c.shutdown();
          return;
        }
        c.sleepFor(0.1);
      }
    rt::info("replaying ", o.file, o.fast ? " as fast as possible" : rt::cat(" at ", o.speed, "x"));
    const auto wall0 = std::chrono::steady_clock::now();
    int64_t stamp0 = INT64_MIN, pace = INT64_MIN;
    uint64_t total = 0;
    rec::Record r;
    try {
      while (!c.stopping() && reader.next(r)) {
        auto it = outs.find(r.stream);
        if (it == outs.end()) continue;
        if (!o.fast) {
          if (stamp0 == INT64_MIN) stamp0 = pace = r.stamp_us;
          pace = std::max(pace, r.stamp_us);  // streams interleave: never go back in time
          const auto due = wall0 + std::chrono::microseconds(int64_t(double(pace - stamp0) / o.speed));
          const auto now = std::chrono::steady_clock::now();
          if (due > now && c.sleepFor(std::chrono::duration<double>(due - now).count())) break;
        }
        auto& pub = *it->second.pub;
        auto send = [&](auto fn) {
          pub.publish<Ice::ObjectPrx>([&](Ice::ObjectPrx& p) { fn(o.fast ? p.ice_twoway() : p.ice_oneway()); });
        };
        switch (r.stream) {
          case rec::Stream::LaserLine: {
            const auto m = toSlice(r.as<rec::LaserLineMsg>());
            send([&](auto p) { Ice::uncheckedCast<rc::LaserLineTopicPrx>(p)->pushLine(m); });
            break;
          }
          case rec::Stream::SweepReady: {
            const auto m = r.as<rec::SweepReadyMsg>();
            send([&](auto p) {
              Ice::uncheckedCast<rc::LaserSweepTopicPrx>(p)->sweepReady(m.sweep_id, m.lines, m.start_us, m.end_us);
            });
            break;
          }
          case rec::Stream::RgbFrame: {
            const auto m = toSlice(r.as<rec::RgbFrameMsg>());
            send([&](auto p) { Ice::uncheckedCast<rc::RgbFrameTopicPrx>(p)->pushFrame(m); });
            break;
          }
          case rec::Stream::ThermalFrame: {
            const auto m = toSlice(r.as<rec::ThermalFrameMsg>());
            send([&](auto p) { Ice::uncheckedCast<rc::ThermalFrameTopicPrx>(p)->pushFrame(m); });
            break;
          }
          case rec::Stream::Odometry: {
            const auto m = toSlice(r.as<rec::OdometryMsg>());
            send([&](auto p) { Ice::uncheckedCast<rc::OdometryTopicPrx>(p)->pushOdometry(m); });
            break;
          }
          default:
            continue;
        }
        ++it->second.sent;
        ++total;
      }
    } catch (const rec::RecordingError& e) {
      rt::error(o.file, ": ", e.what());
      code = 1;
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    std::printf("replayed %" PRIu64 " records in %.2f s\n", total, secs);
    for (auto& [s, out] : outs) std::printf("  %-12s %8" PRIu64 " records\n", rec::streamName(s), out.sent);
    if (!rv.clean()) std::printf("  file: %s\n", rv.summary().c_str());
    std::fflush(stdout);
    // Oneway sends are queued in the client: let them leave before the communicator goes.
    c.sleepFor(o.fast ? 0.2 : 0.5);
    c.shutdown();
  });
  c.run();
  worker.join();
  return code;
}

}  // namespace rc::recorder
