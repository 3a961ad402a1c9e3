// The memory a run will need, compared before the work starts with what the machine has, so
// that an impossible request (a corrupt particle count, a huge cube library, DesNumNgb x the
// gas) is refused with the key or file that asked for it instead of ending in
// std::bad_alloc or an MPI allocation error half way into the run.
#pragma once

#include <cstdint>
#include <string>

namespace gcturb {

// Bytes the kernel says can be allocated without swapping: MemAvailable of /proc/meminfo,
// else the free physical pages (sysconf); the environment variable GCTURB_MEMORY_AVAILABLE
// (bytes) overrides both, for tests of the refusal.
double available_memory_bytes();

// Throws gcturb::Error "<what> needs about X GiB (<how>), more than the Y GiB this machine has
// available" when `bytes` exceeds the available memory.
void require_memory(double bytes, const std::string& what, const std::string& how);

}  // namespace gcturb
