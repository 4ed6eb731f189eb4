#pragma once
// The recorder and the replay as functions over a runtime Component, so that the `recorder`
// component, `rc-record` and `rc-replay` share them (docs/recording.md lists the keys).
#include <rc/runtime/component.hpp>

#include <string>

namespace rc::recorder {

// Subscribes to the configured topics (Recorder.*Topic), polls the simulator's truth when
// Recorder.SimControlProxy is set, writes Recorder.File until shutdown or Recorder.DurationS.
// Returns the exit code; prints a per-stream summary on stdout at the end.
int runRecorder(rc::runtime::Component& c);

struct ReplayOptions {
  std::string file;
  double speed = 1.0;  // stamp time / wall time; ignored when fast
  bool fast = false;   // as fast as IceStorm takes them (two-way publishes)
  double wait_s = 10;  // for rcnode before giving up
};

// Publishes the recording onto the configured topics. Exit code: 0 clean file, 3 replayed what
// was intact from a damaged or unclosed file, 1 rcnode unreachable. Throws RecordingError when
// the file is not a recording.
int runReplay(rc::runtime::Component& c, const ReplayOptions& o);

}  // namespace rc::recorder
