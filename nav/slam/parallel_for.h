// ParallelFor(n, threads, f): f(k) for every k in [0, n), each once, on up to
// `threads` threads (0: as many as the hardware has). f must write only what
// belongs to its k; which thread runs which k varies, so callers that need
// the same bytes from every run collect per-k results and merge them in k
// order afterwards (the pose graph's loop and place searches do).
#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace omnimerge::nav {

// The threads a `threads` option means: itself, or the hardware's when 0.
inline int ThreadCount(int threads) {
  return threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

template <typename F>
void ParallelFor(int n, int threads, F&& f) {
  threads = std::min(ThreadCount(threads), n);
  if (threads <= 1) {
    for (int k = 0; k < n; ++k) f(k);
    return;
  }
  std::atomic<int> next{0};
  const auto work = [&] {
    for (int k = next.fetch_add(1); k < n; k = next.fetch_add(1)) f(k);
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

}  // namespace omnimerge::nav
