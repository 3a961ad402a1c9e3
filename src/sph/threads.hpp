// Threads within a rank for the SPH passes. Every pass is
// gather-only (each particle writes only its own results), so work is cut into chunks that
// threads take in turn; results do not depend on the thread count or on which thread took a
// chunk. std::thread needs no compiler flag; with threads <= 1 everything runs inline.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace gcturb::sph {

// Calls work(thread, chunk) for chunk in [0, chunks), spread over `threads` threads (thread
// in [0, threads)). The first exception (lowest chunk) is rethrown here after all stopped.
template <class Work>
void parallel_chunks(int threads, std::size_t chunks, Work&& work) {
  threads = static_cast<int>(std::min<std::size_t>(std::max(threads, 1), std::max<std::size_t>(chunks, 1)));
  if (threads <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) work(0, c);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::exception_ptr error;
  std::size_t error_chunk = chunks;
  auto run = [&](int t) {
    for (;;) {
      const std::size_t c = next.fetch_add(1);
      if (c >= chunks || failed.load()) return;
      try {
        work(t, c);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (c < error_chunk) { error_chunk = c; error = std::current_exception(); }
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace gcturb::sph
