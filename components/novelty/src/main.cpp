// novelty: what changed between a reference map and the current one (libs/novelty: voxel
// pyramid, EM mixtures, exact EMD, segmentation, superquadrics). Serves rc.NoveltyDetector
// (identity "novelty"), publishes every report on the IceStorm topic "Novelties". The reference
// comes as flat xyz, from a PLY/PCD file in Novelty.DataDir, or from the mapper's map; the
// current map as flat xyz or from the mapper.
#include "conversions.hpp"

#include <RcMapper.h>
#include <RcNovelty.h>
#include <rc/io/cloud.hpp>
#if __has_include(<rc/io/pcd.hpp>)
#include <rc/io/pcd.hpp>
#define RC_NOVELTY_HAVE_PCD 1
#endif
#include <rc/runtime/component.hpp>
#include <rc/runtime/topics.hpp>

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>

namespace rt = rc::runtime;
namespace nv = rc::novelty;
using namespace rc::novelty_component;

namespace {

int64_t nowUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct State {
  std::mutex mutex;            // reference, last report
  std::mutex detect_mutex;     // one detection at a time
  nv::DetectorConfig cfg;
  std::string data_dir;
  nv::Points reference;
  std::optional<rc::NoveltyReport> last;
  rc::MapperPrxPtr mapper;     // may be null (no MapperProxy configured)
  rt::TopicPublisher* topic = nullptr;
};

nv::Points pointsFromMap(const rc::MapCloud& m) {
  if (m.xyz.size() < 150 || m.xyz.size() % 3) throw rc::NotAvailable("the mapper's map has fewer than 50 points");
  nv::Points p(m.xyz.size() / 3);
  for (size_t i = 0; i < p.size(); ++i) p[i] = Eigen::Vector3f(m.xyz[3 * i], m.xyz[3 * i + 1], m.xyz[3 * i + 2]);
  return p;
}

class NoveltyDetectorI : public rc::NoveltyDetector {
 public:
  explicit NoveltyDetectorI(State& s) : s_(s) {}

  void setReference(rc::FloatSeq xyz, const Ice::Current&) override {
    auto p = pointsFromXyz(xyz, "xyz");
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.reference = std::move(p);
    rt::info("reference set: ", s_.reference.size(), " points");
  }

  void setReferenceFromFile(std::string name, const Ice::Current&) override {
    const std::string path = dataFile(s_.data_dir, name);
    rc::io::Cloud c;
    try {
#ifdef RC_NOVELTY_HAVE_PCD
      c = rc::io::readCloud(path);
#else
      c = rc::io::readPly(path);
#endif
    } catch (const std::exception& e) {
      throw rc::InvalidArgument("fileName", e.what());
    }
    if (c.size() < 50) throw rc::InvalidArgument("fileName", path + ": fewer than 50 points");
    nv::Points p(c.size());
    for (size_t i = 0; i < c.size(); ++i) p[i] = Eigen::Vector3f(c.x[i], c.y[i], c.z[i]);
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.reference = std::move(p);
    rt::info("reference from ", path, ": ", s_.reference.size(), " points");
  }

  void captureReferenceFromMapper(const Ice::Current&) override {
    auto p = fromMapper();
    std::lock_guard<std::mutex> lock(s_.mutex);
    s_.reference = std::move(p);
    rt::info("reference from the mapper: ", s_.reference.size(), " points");
  }

  rc::NoveltyReport detect(rc::FloatSeq xyz, const Ice::Current&) override {
    return run(pointsFromXyz(xyz, "xyz"));
  }

  rc::NoveltyReport detectFromMapper(const Ice::Current&) override { return run(fromMapper()); }

  rc::NoveltyReport getLastReport(const Ice::Current&) override {
    std::lock_guard<std::mutex> lock(s_.mutex);
    if (!s_.last) throw rc::NotAvailable("no detection yet");
    return *s_.last;
  }

 private:
  nv::Points fromMapper() {
    if (!s_.mapper) throw rc::NotAvailable("no MapperProxy configured: set it in etc/novelty.conf to use the mapper's map");
    try {
      return pointsFromMap(s_.mapper->getMap());
    } catch (const rc::NotAvailable&) {
      throw;
    } catch (const Ice::Exception& e) {
      throw rc::NotAvailable("the mapper does not answer (" + rt::describe(e) +
                             "): start it (tools/rc run mapper) or check MapperProxy");
    }
  }

  rc::NoveltyReport run(const nv::Points& current) {
    std::lock_guard<std::mutex> one(s_.detect_mutex);
    nv::Points ref;
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      if (s_.reference.empty()) throw rc::NotAvailable("no reference set");
      ref = s_.reference;
    }
    nv::DetectionResult r;
    try {
      r = nv::detectNovelty(ref, current, s_.cfg);
    } catch (const nv::NoveltyError& e) {
      throw rc::InvalidArgument("xyz", e.what());
    }
    rc::NoveltyReport report = reportToSlice(r, nowUs(), ref.size(), current.size());
    rt::info("detection: ", report.novelties.size(), " novelties, EMD ", report.emd, " m, ", report.seconds, " s");
    {
      std::lock_guard<std::mutex> lock(s_.mutex);
      s_.last = report;
    }
    s_.topic->publish<rc::NoveltyTopicPrx>([&](rc::NoveltyTopicPrx& pub) { pub.noveltiesDetected(report); });
    return report;
  }

  State& s_;
};

}  // namespace

int main(int argc, char* argv[]) {
  return rt::runMain("novelty", argc, argv, [](rt::Component& c) {
    auto& cfg = c.config();
    State s;
    s.cfg.voxel_m = cfg.number("Novelty.VoxelM", s.cfg.voxel_m);
    s.cfg.mahalanobis_k = cfg.number("Novelty.K", s.cfg.mahalanobis_k);
    s.cfg.detect_disappeared = cfg.flag("Novelty.Disappeared", true);
    s.cfg.fit_superquadrics = cfg.flag("Novelty.Superquadrics", true);
    // Objects standing on a plane of their own map are fitted down to it (docs/novelty.md, step 8).
    s.cfg.fit_on_support = cfg.flag("Novelty.FitOnSupport", true);
    s.cfg.refine_alignment = cfg.flag("Novelty.RefineAlignment", true);
    try {
      s.cfg.validate();
    } catch (const std::exception& e) {
      throw rt::ConfigError(std::string(e.what()) + " (" + cfg.source() + ")");
    }
    s.data_dir = cfg.path("Novelty.DataDir", ".");
    if (cfg.has("MapperProxy") && !cfg.str("MapperProxy", "").empty())
      s.mapper = c.proxy<rc::MapperPrx>("MapperProxy", "the mapper");
    rt::TopicPublisher topic(c, cfg.str("Novelty.Topic", "Novelties"));
    s.topic = &topic;
    const std::string initial = cfg.str("Novelty.Reference", "");
    auto servant = std::make_shared<NoveltyDetectorI>(s);
    if (!initial.empty()) servant->setReferenceFromFile(initial, Ice::Current{});
    c.adapter("Novelty")->add(servant, Ice::stringToIdentity("novelty"));
    c.addParameter("Novelty.K", {std::to_string(s.cfg.mahalanobis_k), "double", false, {}});
    c.addParameter("Novelty.VoxelM", {std::to_string(s.cfg.voxel_m), "double", false, {}});
    return c.run();
  });
}
