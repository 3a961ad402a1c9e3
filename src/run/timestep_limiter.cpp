// The time-step limiter of individual steps (TimestepLimiter 1; docs/physics.md, "Time
// steps"): Saitoh & Makino (2009), no gas particle's step more than 4 times (2 bins above)
// the smallest step among its SPH neighbours, with the wake-up of Durier & Dalla Vecchia
// (2012): an inactive neighbour whose step is too long for a particle beginning a step now
// has its step cut short at the present time and begins a new one.
//
// The neighbours are the pairs of this step's force computation: the density list
// (r_ij < h_i) and the force partners (h_i <= r_ij < h_j) of every particle that computed
// its forces now. Each such pair bounds both bins; the owner of an imported neighbour learns
// its bound through sph::GhostExchange::return_max, and the bins of the imported neighbours
// come from their owners through share(). (A pair of two particles that begin a step is on
// the ranks of both, so its bounds arrive by either route; the wake-up of an inactive
// imported neighbour only by return_max.) Raising a bin can call for more, so the rounds go
// on until no bin changes (a few: each round moves the bound 2 bins further out). The
// pairs, the bins and the rounds do not depend on the rank count, so neither do the bins.
// A woken particle computes no forces now: it enters the bounds as a neighbour of the
// active particles and bounds its own neighbours at its next step end.
#include <omp.h>

#include <algorithm>
#include <vector>

#include "run/integrator.hpp"
#include "sph/neighbours.hpp"

namespace gcturb::run {

bool Integrator::limiter_has_pairs() const {
  const std::size_t n_gas = particles_.count_gas();
  const Hydro& hydro = forces_.hydro();
  const sph::NeighbourLists& lists = hydro.lists;
  // The lists of this step's force computation (none when continuing from restart files:
  // those are written after begin_steps, so no step begins at the first call).
  return hydro.total_gas > 0 && hydro.gas.n_local == n_gas && lists.has_list.size() == hydro.gas.size() &&
         lists.partner_begin.size() == n_gas + 1;
}

void Integrator::limit_bins(std::vector<std::uint8_t>& bin, std::vector<std::uint8_t>& begins, Ticks next_sync,
                            double& heating, double& work) {
  if (!limiter_has_pairs()) return;
  Hydro& hydro = forces_.hydro();
  const std::size_t n_gas = particles_.count_gas(), n_all = hydro.gas.size();
  const sph::NeighbourLists& lists = hydro.lists;
  std::vector<std::uint8_t> all(n_all), bound(n_all);
  // The pairs go to the threads in ranges of i, each raising the bounds in its own copy
  // (thread 0 in `bound`); the bounds are the copies' maximum, whatever the split.
  const int threads = std::max(1, hydro.threads);
  std::vector<std::vector<std::uint8_t>> bound_of(static_cast<std::size_t>(threads - 1),
                                                  std::vector<std::uint8_t>(n_all));
  for (;;) {
    std::copy(bin.begin(), bin.begin() + static_cast<std::ptrdiff_t>(n_gas), all.begin());
    hydro.ghosts.share(all, n_gas);
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      std::vector<std::uint8_t>& own = t == 0 ? bound : bound_of[static_cast<std::size_t>(t - 1)];
      std::fill(own.begin(), own.end(), std::uint8_t{0});
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n_gas; ++i) {
        // The lists lie in the order the density pass solved them: fetch one a few ahead.
        if (const std::size_t ahead = i + 4; ahead < n_gas && lists.has_list[ahead] && begins[ahead])
          lists.prefetch(ahead);
        if (!lists.has_list[i] || !begins[i]) continue;
        const int bin_i = all[i];
        int bound_i = own[i];
        const auto pair = [&](std::uint32_t entry) {
          const std::uint32_t j = sph::neighbour_index(entry);
          bound_i = std::max(bound_i, all[j] - 2);
          own[j] = static_cast<std::uint8_t>(std::max(static_cast<int>(own[j]), bin_i - 2));
        };
        for (std::size_t q = 0; q < lists.count[i]; ++q) pair(lists.entries[lists.begin[i] + q]);
        for (std::size_t q = lists.partner_begin[i]; q < lists.partner_begin[i + 1]; ++q)
          pair(lists.partner_entries[q]);
        own[i] = static_cast<std::uint8_t>(bound_i);
      }
    }
    for (const std::vector<std::uint8_t>& other : bound_of)
      for (std::size_t j = 0; j < n_all; ++j) bound[j] = std::max(bound[j], other[j]);
    hydro.ghosts.return_max(bound, n_gas);

    long long changed = 0;
    for (std::size_t i = 0; i < n_gas; ++i) {
      if (bound[i] <= bin[i]) continue;
      ++changed;
      if (begins[i]) {  // a smaller step than its own criteria ask: ti is a boundary of it
        bin[i] = bound[i];
        continue;
      }
      // Wake-up: close the step at the present time.
      const int wanted = std::max(static_cast<int>(bound[i]), timeline_.bin_for(particle_timestep(i)));
      bin[i] = static_cast<std::uint8_t>(wake_up(i, wanted, next_sync, heating, work));
      begins[i] = 1;
    }
    MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    if (changed == 0) break;
  }
}

}  // namespace gcturb::run
