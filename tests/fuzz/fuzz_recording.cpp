// libFuzzer target: the .rcrec reader on any bytes: opening (chunk walk, CRCs, resync, index and
// footer) and decoding every record it returns. Only RecordingError may come out, and every byte
// must be accounted for as intact or lost.
#include <rc/recording/recording.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace rec = rc::recording;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rec::Reader r = rec::Reader::fromBytes(std::string(reinterpret_cast<const char*>(data), size));
    if (r.recovery().intact_bytes + r.recovery().lost_bytes != size) std::abort();
    for (rec::Record x; r.next(x);) {
      try {
        switch (x.stream) {
          case rec::Stream::LaserLine:
            x.as<rec::LaserLineMsg>();
            break;
          case rec::Stream::SweepReady:
            x.as<rec::SweepReadyMsg>();
            break;
          case rec::Stream::RgbFrame:
            x.as<rec::RgbFrameMsg>();
            break;
          case rec::Stream::ThermalFrame:
            x.as<rec::ThermalFrameMsg>();
            break;
          case rec::Stream::Odometry:
            x.as<rec::OdometryMsg>();
            break;
          case rec::Stream::TruthPose:
            x.as<rec::TruthPoseMsg>();
            break;
          case rec::Stream::LaserInfo:
            x.as<rec::LaserInfoMsg>();
            break;
          case rec::Stream::Meta:
            x.as<rec::MetaMsg>();
            break;
        }
      } catch (const rec::RecordingError&) {
      }
    }
  } catch (const rec::RecordingError&) {
  }
  return 0;
}
