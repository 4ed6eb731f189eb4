#pragma once
// Fixed-chunk parallel loops: the range is cut into `threads` contiguous chunks, chunk c goes to
// thread c, and per-chunk results are reduced in chunk order, so a given thread count always
// gives the same bits.
#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace rc::reg::detail {

template <class F>
void parallelChunks(size_t n, int threads, F&& f) {
  const int t = std::max(1, std::min<int>(threads, int(std::max<size_t>(1, n / 256))));
  if (t == 1) {
    f(size_t(0), n, 0);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(size_t(t - 1));
  auto bounds = [&](int c) { return std::pair<size_t, size_t>(n * size_t(c) / size_t(t), n * size_t(c + 1) / size_t(t)); };
  for (int c = 1; c < t; ++c) {
    auto [b, e] = bounds(c);
    pool.emplace_back([&f, b = b, e = e, c] { f(b, e, c); });
  }
  auto [b0, e0] = bounds(0);
  f(b0, e0, 0);
  for (auto& th : pool) th.join();
}

inline int chunkCount(size_t n, int threads) {
  return std::max(1, std::min<int>(threads, int(std::max<size_t>(1, n / 256))));
}

}  // namespace rc::reg::detail
