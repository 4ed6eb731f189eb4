// rc-replay FILE [--speed X | --fast] [--config CONF] [--Key=Value ...]
//   publishes a recording onto the topics the embedded components publish on (LaserLines,
//   LaserSweeps, RgbFrames, ThermalFrames, Odometry) with its original stamps, at X times the
//   recorded pace (default 1) or as fast as IceStorm takes them. Exit 0 clean file, 3 replayed
//   the intact part of a damaged or unclosed file, 1 rcnode unreachable, 2 bad arguments or not
//   a recording.
#include "cli.hpp"

#include <recorder.hpp>

#include <rc/recording/recording.hpp>

#include <cstdio>

namespace {
int usage(const char* why) {
  if (why) std::fprintf(stderr, "rc-replay: %s\n", why);
  std::fprintf(stderr, "usage: rc-replay FILE [--speed X | --fast] [--config CONF] [--Key=Value ...]\n");
  return 2;
}
}  // namespace

int main(int argc, char* argv[]) {
  if (argc < 2) return usage(nullptr);
  rc::recorder::ReplayOptions o;
  o.file = argv[1];
  if (o.file == "-h" || o.file == "--help") {
    usage(nullptr);
    return 0;
  }
  if (o.file.rfind("--", 0) == 0) return usage("the first argument is the FILE to replay");
  std::string config = rc::record_cli::defaultConfig();
  rc::record_cli::Argv a;
  a.args = {"rc-replay"};
  std::vector<std::string> rest;
  bool speed_set = false;
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    if (s == "--fast") {
      o.fast = true;
    } else if (s == "--speed" || s == "--config") {
      if (i + 1 >= argc) return usage((s + " needs a value").c_str());
      const std::string v = argv[++i];
      if (s == "--config") {
        config = v;
      } else if (!rc::record_cli::parseNumber(v, o.speed) || !(o.speed > 0) || o.speed > 1e6) {
        return usage("--speed takes a factor in (0, 1e6]");
      } else {
        speed_set = true;
      }
    } else if (s.rfind("--", 0) == 0 && s.find('=') != std::string::npos) {
      rest.push_back(s);
    } else {
      return usage(("unknown argument '" + s + "'").c_str());
    }
  }
  if (o.fast && speed_set) return usage("--speed and --fast exclude each other");
  // A file that is not a recording is one line and exit 2, before anything starts.
  try {
    rc::recording::Reader probe(o.file);
  } catch (const rc::recording::RecordingError& e) {
    std::fprintf(stderr, "rc-replay: %s\n", e.what());
    return 2;
  }
  a.args.push_back("--Ice.Config=" + config);
  a.args.insert(a.args.end(), rest.begin(), rest.end());
  return rc::runtime::runMain("replay", a.count(), a.get(),
                              [&](rc::runtime::Component& c) { return rc::recorder::runReplay(c, o); });
}
