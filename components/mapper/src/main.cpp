// mapper: registers the fused sweeps published on "FusedSweeps" into a consistent trajectory and
// global map (rc_mapping) and serves them over rc::Mapper (identity "mapper"); every change is
// announced on "MapUpdates" (rc::MapUpdateTopic). Keys: docs/mapping.md, etc/mapper.conf.
#include "config.hpp"
#include "conversions.hpp"

#include <rc/io/output_path.hpp>
#include <rc/mapping/map_io.hpp>
#include <rc/mapping/mapper.hpp>
#include <rc/runtime/component.hpp>
#include <rc/runtime/topics.hpp>

#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>

namespace rt = rc::runtime;
namespace mp = rc::mapping;
namespace fs = std::filesystem;

namespace {

struct Snapshot {
  int revision = 0;
  std::shared_ptr<const mp::MapPoints> map;
  std::vector<mp::SweepPose> keyframes;
  std::vector<mp::SweepPose> sweeps;  // every mapped sweep
  std::optional<mp::RegistrationReport> report;
  int keyframe_count = 0, loops = 0;
};

struct State {
  mp::MapperConfig config;
  std::string output_dir;
  size_t queue_max = 256;
  std::mutex mapper_mutex;  // guards mapper (held while a sweep is processed)
  std::unique_ptr<mp::Mapper> mapper;
  std::mutex mutex;  // guards the rest
  std::deque<mp::Sweep> queue;
  Snapshot snap;
  int sweeps_received = 0, sweeps_mapped = 0, sweeps_dropped = 0;
  std::string last_error;
  int revision_base = 0;  // keeps revisions increasing across reset()

  void error(const std::string& e) {
    rt::warn(e);
    std::lock_guard<std::mutex> lock(mutex);
    last_error = e;
  }
};

class SweepsI : public rc::FusedSweepTopic {
 public:
  explicit SweepsI(State& s) : s_(s) {}
  void pushSweep(rc::FusedSweep sweep, const Ice::Current&) override {
    try {
      mp::Sweep sw = rc::mapper::fromSlice(sweep);
      std::lock_guard<std::mutex> lock(s_.mutex);
      ++s_.sweeps_received;
      if (s_.queue.size() >= s_.queue_max) {
        s_.last_error = "mapping falls behind: dropped sweep " + std::to_string(s_.queue.front().sweep_id) +
                        " (Mapper.QueueMax " + std::to_string(s_.queue_max) + ")";
        rt::warn(s_.last_error);
        s_.queue.pop_front();
        ++s_.sweeps_dropped;
      }
      s_.queue.push_back(std::move(sw));
    } catch (const std::exception& e) {
      s_.error(std::string("rejected fused sweep ") + std::to_string(sweep.sweepId) + ": " + e.what());
    }
  }

 private:
  State& s_;
};

class MapperI : public rc::Mapper {
 public:
  explicit MapperI(State& s) : s_(s) {}

  rc::MapperStatus getStatus(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    rc::MapperStatus st;
    st.sweepsReceived = s_.sweeps_received;
    st.sweepsMapped = s_.sweeps_mapped;
    st.sweepsDropped = s_.sweeps_dropped;
    st.sweepsQueued = int(s_.queue.size());
    st.keyframes = s_.snap.keyframe_count;
    st.loopClosures = s_.snap.loops;
    st.mapPoints = s_.snap.map ? int(s_.snap.map->size()) : 0;
    st.revision = s_.snap.revision;
    st.mode = mp::modeName(s_.config.mode);
    st.lastError = s_.last_error;
    return st;
  }

  GetMapMarshaledResult getMap(const Ice::Current& current) override {
    std::shared_ptr<const mp::MapPoints> map;
    int rev;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      map = s_.snap.map;
      rev = s_.snap.revision;
    }
    if (!map || map->size() == 0) throw rc::NotAvailable("the map is empty: no fused sweep has been mapped yet");
    return GetMapMarshaledResult(rc::mapper::toSlice(*map, rev), current);
  }

  rc::KeyframePoseSeq getPoses(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    rc::KeyframePoseSeq out;
    for (const auto& p : s_.snap.keyframes) out.push_back(rc::mapper::toSlice(p));
    return out;
  }

  rc::SweepPoseSeq getSweepPoses(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    rc::SweepPoseSeq out;
    out.reserve(s_.snap.sweeps.size());
    for (const auto& p : s_.snap.sweeps) out.push_back(rc::mapper::sweepPoseSlice(p));
    return out;
  }

  rc::RegistrationReport getLastReport(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    if (!s_.snap.report) throw rc::NotAvailable("no registration yet (it takes two sweeps, and mode odometry registers none)");
    return rc::mapper::toSlice(*s_.snap.report);
  }

  void save(std::string fileName, const Ice::Current&) override {
    fs::path full;
    try {
      full = rc::io::safeOutputPath(s_.output_dir, fileName);
    } catch (const rc::io::OutputPathError& e) {
      throw rc::InvalidArgument("fileName", e.what());
    }
    std::shared_ptr<const mp::MapPoints> map;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      map = s_.snap.map;
    }
    if (!map || map->size() == 0) throw rc::NotAvailable("the map is empty: nothing to save");
    try {
      fs::create_directories(full.parent_path());
      mp::saveMap(full.string(), *map);
    } catch (const std::exception& e) {
      throw rc::InvalidArgument("fileName", std::string("cannot write: ") + e.what());
    }
    rt::info("saved the map (" + std::to_string(map->size()) + " points) to " + full.string());
  }

  void reset(const Ice::Current&) override {
    std::lock_guard<std::mutex> mlock(s_.mapper_mutex);
    s_.mapper->reset();
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.queue.clear();
    s_.revision_base = s_.snap.revision + 1;
    s_.snap = Snapshot{};
    s_.snap.revision = s_.revision_base;
    s_.sweeps_received = s_.sweeps_mapped = s_.sweeps_dropped = 0;
    s_.last_error.clear();
    rt::info("reset: map and poses cleared");
  }

 private:
  State& s_;
};

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("mapper", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    State s;
    s.config = rc::mappercomp::readMapperConfig(cfg);
    s.output_dir = cfg.path("Mapper.OutputDir", "../out/mapper");
    s.queue_max = size_t(std::max(1, cfg.integer("Mapper.QueueMax", int(s.queue_max))));
    auto registrar = s.config.mode == mp::MapperMode::Odometry ? nullptr : mp::makeRegistrar(s.config.registration);
    s.mapper = std::make_unique<mp::Mapper>(s.config, registrar);

    c.adapter("Mapper")->add(std::make_shared<MapperI>(s), Ice::stringToIdentity("mapper"));
    auto subs = c.adapter("Subscriptions");
    rt::TopicSubscriber sweeps(c, cfg.str("Mapper.SweepTopic", "FusedSweeps"), subs, std::make_shared<SweepsI>(s));
    rt::TopicPublisher updates(c, cfg.str("Mapper.UpdateTopic", "MapUpdates"));
    c.addParameter("Mapper.Mode", {mp::modeName(s.config.mode), "string", false, {}});
    c.addParameter("Mapper.OutputDir", {s.output_dir, "string", false, {}});

    c.setCompute(
        [&] {
          for (;;) {
            std::lock_guard<std::mutex> mlock(s.mapper_mutex);
            mp::Sweep sw;
            {
              std::lock_guard<std::mutex> lock(s.mutex);
              if (s.queue.empty()) return;
              sw = std::move(s.queue.front());
              s.queue.pop_front();
            }
            try {
              const mp::AddResult r = s.mapper->addSweep(sw);
              if (!r.warning.empty()) s.error(r.warning);
              auto map = std::make_shared<const mp::MapPoints>(s.mapper->map());
              Snapshot snap;
              snap.map = map;
              snap.sweeps = s.mapper->poses();
              for (const auto& p : snap.sweeps)
                if (p.keyframe) snap.keyframes.push_back(p);
              snap.report = s.mapper->lastReport();
              snap.keyframe_count = s.mapper->keyframes();
              snap.loops = s.mapper->loopClosures();
              int rev;
              {
                std::lock_guard<std::mutex> lock(s.mutex);
                snap.revision = s.revision_base + s.mapper->revision();
                rev = snap.revision;
                s.snap = std::move(snap);
              }
              const int kfs = s.mapper->keyframes();
              const int pts = int(map->size());
              updates.publish<rc::MapUpdateTopicPrx>([&](rc::MapUpdateTopicPrx& p) { p.mapUpdated(rev, kfs, pts); });
              rt::info("sweep " + std::to_string(sw.sweep_id) + ": " + (r.pose.keyframe ? "keyframe" : "tracked") + ", " +
                       std::to_string(kfs) + " keyframes, " + std::to_string(pts) + " map points" +
                       (r.loop_closures_added ? ", " + std::to_string(r.loop_closures_added) + " loop closures" : ""));
            } catch (const std::exception& e) {
              s.error("sweep " + std::to_string(sw.sweep_id) + " not mapped: " + e.what());
            }
            std::lock_guard<std::mutex> lock(s.mutex);
            ++s.sweeps_mapped;
          }
        },
        20);
    return c.run();
  });
}
