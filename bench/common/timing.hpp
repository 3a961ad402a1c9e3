// The clocks of the benches: CPU seconds of the whole process (all threads), the
// load-independent cost they print beside wall time, since the machine they run on is usually
// shared; and wall seconds since a steady-clock time point.
#pragma once

#include <chrono>
#include <ctime>

namespace gcturb::bench {

inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace gcturb::bench
