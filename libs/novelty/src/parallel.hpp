#pragma once
// The novelty library's parallel loops, on one of two executors chosen at compile time:
//  - oneTBB (the default): tbb::parallel_for / parallel_invoke / parallel_sort.
//  - std::thread (under ThreadSanitizer, or with RC_NOVELTY_STD_THREADS=1): each loop split into
//    contiguous blocks, one std::thread per block, joined before the loop returns. libtbb is not
//    instrumented, so TSan does not see the happens-before of TBB's task handoff and reports every
//    task's closure as a race; thread creation and join it does see, so under TSan the tasks still
//    run concurrently and a real race between them (or with the caller) is still reported.
// Both run every index exactly once, with the same body; every body in this library writes only
// its own indices' outputs (the detector's and the GMM's results do not depend on the thread
// count: test_detector, test_gmm), so both executors give the same results.
// Exceptions: the first one thrown by a task is rethrown by the loop (as TBB does).
#include <algorithm>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__SANITIZE_THREAD__) && !defined(RC_NOVELTY_STD_THREADS)
#define RC_NOVELTY_STD_THREADS 1
#endif
#if !defined(RC_NOVELTY_STD_THREADS)
#define RC_NOVELTY_STD_THREADS 0
#endif

#if !RC_NOVELTY_STD_THREADS
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>
#include <tbb/parallel_sort.h>
#endif

namespace rc::novelty::par {

// The std::thread executor (also compiled in the TBB build, where test_parallel checks it).
namespace std_threads {

// A block of indices, as the range body sees it (begin() / end(), like tbb::blocked_range).
struct Range {
  size_t b = 0, e = 0;
  size_t begin() const { return b; }
  size_t end() const { return e; }
};

// Threads per loop: the machine's, at least 2 (so that concurrency is exercised), at most 8.
inline size_t threads() { return std::clamp<size_t>(std::thread::hardware_concurrency(), 2, 8); }

// Runs body(Range) over [first, last) in blocks of at least `grain` indices, the first block on
// the calling thread; rethrows the first exception.
template <class Body>
void forRange(size_t first, size_t last, size_t grain, const Body& body) {
  if (last <= first) return;
  const size_t n = last - first;
  const size_t blocks = std::max<size_t>(1, std::min(threads(), (n + std::max<size_t>(grain, 1) - 1) / std::max<size_t>(grain, 1)));
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&](size_t k) {
    try {
      body(Range{first + n * k / blocks, first + n * (k + 1) / blocks});
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(blocks - 1);
  for (size_t k = 1; k < blocks; ++k) pool.emplace_back(run, k);
  run(0);
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

template <class Body>
void forEach(size_t first, size_t last, const Body& body) {
  forRange(first, last, 1, [&](const Range& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) body(i);
  });
}

template <class F, class G>
void invoke(const F& f, const G& g) {
  std::exception_ptr error_g;
  std::thread t([&] {
    try {
      g();
    } catch (...) {
      error_g = std::current_exception();
    }
  });
  std::exception_ptr error_f;
  try {
    f();
  } catch (...) {
    error_f = std::current_exception();
  }
  t.join();
  if (error_f) std::rethrow_exception(error_f);
  if (error_g) std::rethrow_exception(error_g);
}

// Serial: sorting happens inside the library call, no closure of ours crosses threads. The
// result equals tbb::parallel_sort's where the order is total (every use here sorts unique keys).
template <class It>
void sort(It first, It last) {
  std::sort(first, last);
}

}  // namespace std_threads

#if RC_NOVELTY_STD_THREADS
using std_threads::forEach;
using std_threads::forRange;
using std_threads::invoke;
using std_threads::sort;
#else
// body(size_t) for every index of [first, last).
template <class Body>
void forEach(size_t first, size_t last, const Body& body) {
  tbb::parallel_for(first, last, body);
}
// body(range) over blocks of [first, last) of about `grain` indices (range.begin(), range.end()).
template <class Body>
void forRange(size_t first, size_t last, size_t grain, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<size_t>(first, last, grain), body);
}
template <class F, class G>
void invoke(const F& f, const G& g) {
  tbb::parallel_invoke(f, g);
}
template <class It>
void sort(It first, It last) {
  tbb::parallel_sort(first, last);
}
#endif

}  // namespace rc::novelty::par
