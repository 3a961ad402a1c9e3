// Threads within a rank for the SPH passes: OpenMP's (the same threads as the gravity solvers
// and the sources use). Every pass is gather-only (each particle writes only its own results),
// so work is cut into chunks that threads take in turn; results do not depend on the thread
// count or on which thread took a chunk. With threads <= 1 everything runs inline.
#pragma once

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>

namespace gcturb::sph {

// Items per chunk for n items on `threads` threads: chunks of at most `largest` items (a
// long run of one thread's memory), but at least 16 per thread, so that the thread which
// takes the last chunk keeps the others waiting for at most a sixteenth of a share (on
// 2e4 particles and 2 threads, chunks of 256 groups left 3 chunks for the density pass); at
// least `smallest` items (a chunk's own cost). Results never depend on the chunks.
inline std::size_t chunk_size(std::size_t n, int threads, std::size_t smallest, std::size_t largest) {
  const std::size_t chunks = 16 * static_cast<std::size_t>(std::max(threads, 1));
  return std::clamp((n + chunks - 1) / chunks, smallest, largest);
}

// Calls work(thread, chunk) for chunk in [0, chunks), spread over `threads` threads (thread
// in [0, threads)). The first exception (lowest chunk) is rethrown here after all stopped.
template <class Work>
void parallel_chunks(int threads, std::size_t chunks, Work&& work) {
  threads = static_cast<int>(std::min<std::size_t>(std::max(threads, 1), std::max<std::size_t>(chunks, 1)));
  if (threads <= 1) {
    for (std::size_t c = 0; c < chunks; ++c) work(0, c);
    return;
  }
  std::atomic<bool> failed{false};
  std::mutex mutex;
  std::exception_ptr error;
  std::size_t error_chunk = chunks;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
#pragma omp for schedule(dynamic, 1)
    for (std::size_t c = 0; c < chunks; ++c) {
      if (failed.load()) continue;
      try {
        work(t, c);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (c < error_chunk) { error_chunk = c; error = std::current_exception(); }
        failed = true;
      }
    }
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace gcturb::sph
