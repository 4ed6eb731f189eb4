// The novelty library's std::thread executor (libs/novelty/src/parallel.hpp), the one the
// ThreadSanitizer build runs instead of oneTBB: every index exactly once, blocks that tile the
// range, concurrency, exceptions rethrown, both halves of invoke run.
#include "parallel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace par = rc::novelty::par::std_threads;

TEST(NoveltyParallel, ForEachVisitsEveryIndexOnce) {
  for (size_t n : {0u, 1u, 2u, 3u, 7u, 1000u}) {
    std::vector<int> hits(n + 5, 0);
    par::forEach(5, n + 5, [&](size_t i) { ++hits[i]; });
    for (size_t i = 0; i < hits.size(); ++i) EXPECT_EQ(hits[i], i < 5 ? 0 : 1) << "n " << n << " index " << i;
  }
}

TEST(NoveltyParallel, ForRangeTilesTheRange) {
  std::mutex m;
  std::vector<std::pair<size_t, size_t>> blocks;
  par::forRange(10, 1010, 64, [&](const par::Range& r) {
    std::lock_guard<std::mutex> lock(m);
    blocks.emplace_back(r.begin(), r.end());
  });
  std::sort(blocks.begin(), blocks.end());
  ASSERT_FALSE(blocks.empty());
  EXPECT_EQ(blocks.front().first, 10u);
  EXPECT_EQ(blocks.back().second, 1010u);
  for (size_t k = 1; k < blocks.size(); ++k) EXPECT_EQ(blocks[k].first, blocks[k - 1].second);
  EXPECT_LE(blocks.size(), par::threads());
  // A range smaller than the grain is one block.
  int calls = 0;
  par::forRange(0, 30, 64, [&](const par::Range& r) {
    ++calls;
    EXPECT_EQ(r.end() - r.begin(), 30u);
  });
  EXPECT_EQ(calls, 1);
}

TEST(NoveltyParallel, RunsConcurrently) {
  // Two blocks that each wait for the other: finishes only if they run at the same time.
  std::atomic<int> arrived{0};
  par::forEach(0, 2, [&](size_t) {
    ++arrived;
    while (arrived.load() < 2) std::this_thread::yield();
  });
  EXPECT_EQ(arrived.load(), 2);
  std::atomic<bool> f_in{false}, g_in{false};
  par::invoke(
      [&] {
        f_in = true;
        while (!g_in) std::this_thread::yield();
      },
      [&] {
        g_in = true;
        while (!f_in) std::this_thread::yield();
      });
  EXPECT_TRUE(f_in && g_in);
}

TEST(NoveltyParallel, ExceptionsAreRethrown) {
  std::atomic<int> ran{0};
  EXPECT_THROW(par::forEach(0, 100,
                            [&](size_t i) {
                              ++ran;
                              if (i == 57) throw std::runtime_error("57");
                            }),
               std::runtime_error);
  EXPECT_GT(ran.load(), 0);
  EXPECT_THROW(par::invoke([] {}, [] { throw std::invalid_argument("g"); }), std::invalid_argument);
  EXPECT_THROW(par::invoke([] { throw std::invalid_argument("f"); }, [] {}), std::invalid_argument);
}

TEST(NoveltyParallel, SortEqualsStdSort) {
  std::vector<std::pair<uint64_t, uint32_t>> v, w;
  for (uint32_t i = 0; i < 5000; ++i) v.emplace_back((i * 2654435761u) % 97, i);
  w = v;
  par::sort(v.begin(), v.end());
  std::sort(w.begin(), w.end());
  EXPECT_EQ(v, w);
}
