// Fetches whole sweeps from laser3d (rc.Laser3DExt.getLastSweep) N times and prints the latency
// percentiles as JSON. Usage: bench_sweep_fetch PROXY N
#include <rc/io/json.hpp>
#include <RcLaser.h>

#include <Ice/Ice.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

int main(int argc, char* argv[]) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: bench_sweep_fetch PROXY N\n");
    return 2;
  }
  // As the components do: keep big buffers between calls (see docs/architecture.md, "Memory").
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  Ice::InitializationData init;
  init.properties = Ice::createProperties();
  init.properties->setProperty("Ice.MessageSizeMax", "65536");
  Ice::CommunicatorHolder ich(init);
  auto ext = Ice::checkedCast<rc::Laser3DExtPrx>(ich->stringToProxy(argv[1]));
  const int n = std::max(1, std::atoi(argv[2]));
  std::vector<double> ms;
  size_t points = 0;
  int lines = 0;
  for (int i = 0; i < n + 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    rc::Sweep s = ext->getLastSweep();
    const auto t1 = std::chrono::steady_clock::now();
    if (i >= 5) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());  // 5 warm-up calls
    points = s.rangesM.size();
    lines = s.lines;
  }
  std::sort(ms.begin(), ms.end());
  auto pct = [&](double p) { return ms[std::min(ms.size() - 1, size_t(p * (ms.size() - 1) + 0.5))]; };
  using rc::io::Json;
  Json j = Json::object();
  j.set("calls", ms.size()).set("sweep_points", points).set("sweep_lines", lines)
      .set("p50_ms", Json::fixed(pct(0.5), 3)).set("p99_ms", Json::fixed(pct(0.99), 3))
      .set("max_ms", Json::fixed(ms.back(), 3)).set("bytes", points * 12 + size_t(lines) * 16);
  std::printf("%s\n", j.dump(-1).c_str());
  return 0;
}
