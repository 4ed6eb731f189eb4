// rc-record FILE [--duration S] [--config CONF] [--Key=Value ...]
//   records every stream (laser lines, sweep notices, RGB and thermal frames, odometry, the
//   simulator's truth) into FILE until SIGINT/SIGTERM or S seconds; keys: docs/recording.md.
// rc-record info FILE
//   prints the file's streams, chunks and what a crash or damage cost. Exit 0 clean, 1 data
//   lost (the intact part is still readable), 2 not a recording.
#include "cli.hpp"

#include <recorder.hpp>

#include <rc/recording/recording.hpp>

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace rec = rc::recording;

namespace {

int usage(const char* why) {
  if (why) std::fprintf(stderr, "rc-record: %s\n", why);
  std::fprintf(stderr,
               "usage: rc-record FILE [--duration S] [--config CONF] [--Key=Value ...]\n"
               "       rc-record info FILE\n");
  return 2;
}

int info(const std::string& path) {
  try {
    rec::Reader r(path);
    const auto& rv = r.recovery();
    const std::time_t created = std::time_t(r.createdUnixUs() / 1000000);
    char when[64];
    std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S UTC", std::gmtime(&created));
    std::printf("file      %s\nformat    rcrec version %u, created %s\n", path.c_str(), r.version(), when);
    std::printf("size      %" PRIu64 " bytes, %zu data chunks\n", rv.file_bytes, r.chunks().size());
    if (rv.last_us > rv.first_us)
      std::printf("stamps    %.6f .. %.6f s (%.3f s)\n", rv.first_us * 1e-6, rv.last_us * 1e-6,
                  (rv.last_us - rv.first_us) * 1e-6);
    std::printf("streams\n");
    for (int s = 1; s < rec::kStreamCount; ++s) {
      const auto& t = r.streams()[s];
      if (!t.records) continue;
      const double span = (t.last_us - t.first_us) * 1e-6;
      std::printf("  %-12s %8" PRIu64 " records %12" PRIu64 " bytes  %.3f .. %.3f s  %.2f Hz\n",
                  rec::streamName(rec::Stream(s)), t.records, t.bytes, t.first_us * 1e-6, t.last_us * 1e-6,
                  span > 0 ? (t.records - 1) / span : 0.0);
    }
    std::printf("index\n");
    const size_t n = r.chunks().size();
    for (size_t i = 0; i < n; ++i) {
      if (n > 12 && i == 5) {
        std::printf("  ... %zu more chunks ...\n", n - 10);
        i = n - 5;
      }
      const auto& c = r.chunks()[i];
      std::printf("  chunk %5zu at %12" PRIu64 ": %6u records %10u bytes  %.3f .. %.3f s\n", i, c.offset, c.records,
                  c.payload_bytes, c.first_us * 1e-6, c.last_us * 1e-6);
    }
    std::printf("recovery  %s\n", rv.summary().c_str());
    for (const auto& p : rv.problems) std::printf("  %s\n", p.c_str());
    return rv.clean() ? 0 : 1;
  } catch (const rec::RecordingError& e) {
    std::fprintf(stderr, "rc-record: %s\n", e.what());
    return 2;
  }
}

}  // namespace

int main(int argc, char* argv[]) {
  if (argc < 2) return usage(nullptr);
  const std::string first = argv[1];
  if (first == "-h" || first == "--help") {
    usage(nullptr);
    return 0;
  }
  if (first == "info") {
    if (argc != 3) return usage("info takes one FILE");
    return info(argv[2]);
  }
  if (first.rfind("--", 0) == 0) return usage("the first argument is the FILE to write");
  std::string config = rc::record_cli::defaultConfig();
  rc::record_cli::Argv a;
  a.args = {"rc-record"};
  std::vector<std::string> rest = {"--Recorder.File=" + first};
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--duration" || s == "--config") {
      if (i + 1 >= argc) return usage((s + " needs a value").c_str());
      const std::string v = argv[++i];
      if (s == "--config") {
        config = v;
      } else {
        double d = 0;
        if (!rc::record_cli::parseNumber(v, d) || d <= 0) return usage("--duration takes seconds > 0");
        rest.push_back("--Recorder.DurationS=" + v);
      }
    } else if (s.rfind("--", 0) == 0 && s.find('=') != std::string::npos) {
      rest.push_back(s);
    } else {
      return usage(("unknown argument '" + s + "'").c_str());
    }
  }
  a.args.push_back("--Ice.Config=" + config);
  a.args.insert(a.args.end(), rest.begin(), rest.end());
  return rc::runtime::runMain("recorder", a.count(), a.get(),
                              [](rc::runtime::Component& c) { return rc::recorder::runRecorder(c); });
}
