// Fetches whole sweeps from laser3d (rc.Laser3DExt.getLastSweep) N times and prints the latency
// percentiles as JSON. Usage: bench_sweep_fetch PROXY N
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
  std::printf("{\"calls\": %zu, \"sweep_points\": %zu, \"sweep_lines\": %d, \"p50_ms\": %.3f, \"p99_ms\": %.3f, "
              "\"max_ms\": %.3f, \"bytes\": %zu}\n",
              ms.size(), points, lines, pct(0.5), pct(0.99), ms.back(), points * 12 + size_t(lines) * 16);
  return 0;
}
