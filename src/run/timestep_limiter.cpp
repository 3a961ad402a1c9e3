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
// on until no bin changes (a few: each round moves the bound 2 bins further out), or until
// no pair with a raised end is left that could change one (a check of the raised particles'
// pairs, which spares the round that would confirm it). The pairs, the bins and the rounds
// do not depend on the rank count, so neither do the bins.
// A woken particle computes no forces now: it enters the bounds as a neighbour of the
// active particles and bounds its own neighbours at its next step end.
#include <omp.h>

#include <algorithm>
#include <vector>

#include "core/threads.hpp"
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
  const auto with_list = [&](std::size_t i) { return i < n_gas && lists.has_list[i] && begins[i]; };
  const auto for_each_neighbour = [&](std::size_t i, auto&& f) {
    for (std::size_t q = 0; q < lists.count[i]; ++q) f(sph::neighbour_index(lists.entries[lists.begin[i] + q]));
    for (std::size_t q = lists.partner_begin[i]; q < lists.partner_begin[i + 1]; ++q)
      f(sph::neighbour_index(lists.partner_entries[q]));
  };
  // The bins of the round (imported: from their owners), and per particle j the bound and
  // `low`: the smallest bin among the particles with lists that hold j in theirs, for the
  // check below (side by side: one pair's two updates touch one cache line).
  struct Limits {
    std::uint8_t bound, low;
  };
  std::vector<std::uint8_t> all(n_all), next(n_all), bound(n_all);
  std::vector<std::uint32_t> raised;  // this rank's bins that the round changed
  // The pairs go to the threads in ranges of i, each raising the bounds (and lowering `low`)
  // in its own copy; the results are the copies' maximum and minimum, whatever the split.
  const int threads = std::max(1, hydro.threads);
  std::vector<std::vector<Limits>> limits_of(static_cast<std::size_t>(threads), std::vector<Limits>(n_all));
  std::vector<Limits>& limits = limits_of[0];
  std::copy(bin.begin(), bin.begin() + static_cast<std::ptrdiff_t>(n_gas), all.begin());
  hydro.ghosts.share(all, n_gas);
  for (;;) {
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      std::vector<Limits>& own = limits_of[static_cast<std::size_t>(t)];
      std::fill(own.begin(), own.end(), Limits{0, 0xff});
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < n_gas; ++i) {
        // The lists lie in the order the density pass solved them: fetch one a few ahead.
        if (with_list(i + 4)) lists.prefetch(i + 4);
        if (!with_list(i)) continue;
        const int bin_i = all[i];
        int bound_i = own[i].bound;
        for_each_neighbour(i, [&](std::uint32_t j) {
          bound_i = std::max(bound_i, all[j] - 2);
          Limits& o = own[j];
          o.bound = static_cast<std::uint8_t>(std::max(static_cast<int>(o.bound), bin_i - 2));
          o.low = std::min(o.low, all[i]);
        });
        own[i].bound = static_cast<std::uint8_t>(bound_i);
      }
    }
#pragma omp parallel for schedule(static) num_threads(threads) if (n_all >= kThreadedLoopFrom)
    for (std::size_t j = 0; j < n_all; ++j) {
      for (std::size_t t = 1; t < limits_of.size(); ++t) {
        limits[j].bound = std::max(limits[j].bound, limits_of[t][j].bound);
        limits[j].low = std::min(limits[j].low, limits_of[t][j].low);
      }
      bound[j] = limits[j].bound;
    }
    hydro.ghosts.return_max(bound, n_gas);

    raised.clear();
    for (std::size_t i = 0; i < n_gas; ++i) {
      if (bound[i] <= bin[i]) continue;
      raised.push_back(static_cast<std::uint32_t>(i));
      if (begins[i]) {  // a smaller step than its own criteria ask: ti is a boundary of it
        bin[i] = bound[i];
        continue;
      }
      // Wake-up: close the step at the present time.
      const int wanted = std::max(static_cast<int>(bound[i]), timeline_.bin_for(particle_timestep(i)));
      bin[i] = static_cast<std::uint8_t>(wake_up(i, wanted, next_sync, heating, work));
      begins[i] = 1;
    }
    long long changed = static_cast<long long>(raised.size());
    MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    if (changed == 0) break;
    std::copy(bin.begin(), bin.begin() + static_cast<std::ptrdiff_t>(n_gas), next.begin());
    hydro.ghosts.share(next, n_gas);
    // The next round can change a bin only through a pair with an end y whose bin changed
    // now, to b_y, and a neighbour x more than 2 bins below it (every other pair gives the
    // bounds it gave now, which the bins meet). For y with a list, its lists hold all its
    // pairs (a pair of two particles with lists is in the lists of both: r_ij < max(h_i, h_j)
    // either way, the partners being the density lists transposed), so their bins are
    // checked; for y without one (woken, or imported), its neighbours are particles with
    // lists whose bins were at least low[y] and have not fallen. When no such pair is left
    // on any rank, the next round would change nothing: it is not run.
    int quiet = 1;
    for (const std::uint32_t y : raised) {
      const int b = next[y];
      if (with_list(y))
        for_each_neighbour(y, [&](std::uint32_t x) { quiet &= next[x] + 2 >= b; });
      else
        quiet &= limits[y].low + 2 >= b;
    }
    for (std::size_t y = n_gas; y < n_all; ++y)
      if (next[y] != all[y]) quiet &= limits[y].low + 2 >= next[y];
    MPI_Allreduce(MPI_IN_PLACE, &quiet, 1, MPI_INT, MPI_LAND, comm_);
    if (quiet) break;
    all.swap(next);
  }
}

}  // namespace gcturb::run
