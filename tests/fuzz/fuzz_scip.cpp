// libFuzzer target: the SCIP 2.0 decoder (reply blocks, scan payloads, info lines) on any bytes.
// Only scip::Error may come out; anything else (a crash, another exception) is a finding.
#include <rc/sensors/scip.hpp>

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  const std::string_view block(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    const auto r = rc::scip::parseResponse(block);
    if (mode & 1) rc::scip::parseInfo(r);
    const int chars = (mode & 2) ? 3 : 2;
    const bool intensity = mode & 4;
    const bool multi_echo = (mode & 16) && chars == 3;  // HD/HE/ND/NE: '&'-separated echoes
    const auto scan = rc::scip::parseScanData(r, chars, intensity, (mode & 8) ? 1081 : 0, multi_echo);
    for (uint32_t v : scan.ranges_mm) (void)rc::scip::rangeToM(v);
    (void)rc::scip::unwrapStamp(scan.stamp_ms, int64_t(mode) << 20);
  } catch (const rc::scip::Error&) {
  }
  return 0;
}
