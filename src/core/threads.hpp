// Threads per rank (docs/architecture.md, "Threads within a rank").
#pragma once

#include <cstddef>

namespace gcturb {

// Loops over particles shorter than this run on one thread: the threads' start (a few
// microseconds) costs more there than their share of the work saves.
inline constexpr std::size_t kThreadedLoopFrom = 16384;

// The run's threads per rank: OMP_NUM_THREADS, or 1 when it is not set (one rank per core, as
// Gadget-2 is run), made OpenMP's count for every parallel region of the process (the cube
// library, gravity, the SPH passes, the injections, the limiter), so that no part of a step
// takes all the cores unasked while the other ranks want them too (omp_get_max_threads()
// then gives it). Throws gcturb::Error naming the value when it is not a count from 1 to 1024.
void set_threads_per_rank();

// The cores this process may run on (its CPU affinity mask; 0 when the system does not say).
// mpirun binds a rank to one core by default when it starts two or fewer: threads beyond the
// mask's cores share them (docs/architecture.md, "Threads within a rank").
int cores_available();

}  // namespace gcturb
