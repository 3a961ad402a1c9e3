// Threads per rank from OMP_NUM_THREADS (threads.hpp).
#include "core/threads.hpp"

#include <omp.h>
#include <sched.h>

#include <cstdlib>
#include <string>

#include "core/error.hpp"

namespace gcturb {

void set_threads_per_rank() {
  int threads = 1;
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    char* end = nullptr;
    const long n = std::strtol(env, &end, 10);
    if (end == env || *end != '\0' || n < 1 || n > 1024)
      throw Error("OMP_NUM_THREADS='" + std::string(env) + "': not a thread count from 1 to 1024");
    threads = static_cast<int>(n);
  }
  omp_set_num_threads(threads);
}

int cores_available() {
  cpu_set_t mask;
  CPU_ZERO(&mask);
  return sched_getaffinity(0, sizeof mask, &mask) == 0 ? CPU_COUNT(&mask) : 0;
}

}  // namespace gcturb
