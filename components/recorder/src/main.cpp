// recorder: subscribes to the robot's streams (laser lines and sweep notices, RGB and thermal
// frames, odometry) and, when a simulator is present, polls its true robot pose; writes them all
// to one .rcrec file (libs/recording) that survives a crash up to its last chunk.
#include "recorder.hpp"

int main(int argc, char* argv[]) {
  return rc::runtime::runMain("recorder", argc, argv,
                              [](rc::runtime::Component& c) { return rc::recorder::runRecorder(c); });
}
