// CPU seconds of the whole process (all threads): the load-independent cost the gravity
// benches print beside wall time, since the machine they run on is usually shared.
#pragma once

#include <ctime>

namespace gcturb::bench {

inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace gcturb::bench
