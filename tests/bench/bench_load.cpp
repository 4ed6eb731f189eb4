// bench_load PROXY CLIENTS RATE_HZ SECONDS: CLIENTS threads, each on its own connection (as
// separate client processes would be), call rc.Laser3DExt.getLastSweep at RATE_HZ on a fixed
// schedule for SECONDS; prints calls, errors, latency percentiles and the achieved rate as JSON.
// A call that starts after its slot is not skipped: it is counted late and the schedule goes on.
#include <rc/io/json.hpp>
#include <RcLaser.h>

#include <Ice/Ice.h>
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using Clock = std::chrono::steady_clock;

int main(int argc, char* argv[]) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: bench_load PROXY CLIENTS RATE_HZ SECONDS\n");
    return 2;
  }
  const int clients = std::max(1, std::atoi(argv[2]));
  const double rate = std::max(0.1, std::atof(argv[3]));
  const double seconds = std::max(1.0, std::atof(argv[4]));
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
  Ice::InitializationData init;
  init.properties = Ice::createProperties();
  init.properties->setProperty("Ice.MessageSizeMax", "65536");
  init.properties->setProperty("Ice.ThreadPool.Client.Size", std::to_string(clients));
  init.properties->setProperty("Ice.ThreadPool.Client.SizeMax", std::to_string(clients));
  Ice::CommunicatorHolder ich(init);
  auto base = Ice::checkedCast<rc::Laser3DExtPrx>(ich->stringToProxy(argv[1]));
  if (!base) {
    std::fprintf(stderr, "bench_load: %s is not a Laser3DExt\n", argv[1]);
    return 1;
  }
  std::mutex mutex;
  std::vector<double> ms;
  std::map<std::string, long> errors;
  std::atomic<long> late{0}, bytes{0};
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
  const auto start = Clock::now() + std::chrono::milliseconds(200);
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      auto prx = base->ice_connectionId("client" + std::to_string(c));
      prx->ice_ping();
      std::vector<double> mine;
      std::map<std::string, long> errs;
      // Clients start spread over one period, as independent ones would.
      auto next = start + period * c / clients;
      while (next < end) {
        std::this_thread::sleep_until(next);
        const auto t0 = Clock::now();
        if (t0 - next > period) ++late;
        try {
          rc::Sweep s = prx->getLastSweep();
          bytes += long(s.rangesM.size() * 12 + s.lineStampsUs.size() * 16);
          mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        } catch (const Ice::Exception& e) {
          ++errs[e.ice_id()];
        }
        next += period;
        // Behind by more than a period: the next call goes now, the schedule does not pile up.
        if (next < Clock::now() - period) next = Clock::now();
      }
      std::lock_guard<std::mutex> lock(mutex);
      ms.insert(ms.end(), mine.begin(), mine.end());
      for (auto& [k, v] : errs) errors[k] += v;
    });
  }
  for (auto& t : threads) t.join();
  std::sort(ms.begin(), ms.end());
  auto pct = [&](double p) {
    return ms.empty() ? 0.0 : ms[std::min(ms.size() - 1, size_t(p * (ms.size() - 1) + 0.5))];
  };
  long nerr = 0;
  rc::io::Json kinds = rc::io::Json::object();
  for (auto& [k, v] : errors) {
    nerr += v;
    kinds.set(k, v);
  }
  const long calls = long(ms.size()) + nerr;
  using rc::io::Json;
  Json j = Json::object();
  j.set("clients", clients).set("rate_hz_per_client", Json::fixed(rate, 1)).set("seconds", Json::fixed(seconds, 1))
      .set("calls", calls).set("target_calls", long(clients * rate * seconds)).set("errors", nerr)
      .set("error_kinds", kinds).set("late_calls", late.load())
      .set("p50_ms", Json::fixed(pct(0.5), 3)).set("p90_ms", Json::fixed(pct(0.9), 3))
      .set("p99_ms", Json::fixed(pct(0.99), 3)).set("max_ms", Json::fixed(ms.empty() ? 0.0 : ms.back(), 3))
      .set("achieved_rate_hz", Json::fixed(calls / seconds, 1)).set("mb_per_s", Json::fixed(bytes.load() / seconds / 1e6, 1));
  std::printf("%s\n", j.dump(-1).c_str());
  return 0;
}
