// SPH under MPI (src/sph/ghosts.hpp on the decomposition of src/domain/decomposition.hpp):
// one particle set is spread over the ranks by domain::decompose and solved as the time loop
// does (src/run/hydro_stage.cpp: halo import, density pass, widened halo where an h
// outgrew it, refresh, force pass). Per particle, the density, h, grad-h factor,
// acceleration and entropy rate must equal
//  (a) the O(N^2) brute force of test_sph_support.hpp on the full set (every periodic
//      image of every particle, independent of the finder and of the halo), and
//  (b) the same pass on one rank (MPI_COMM_SELF, no halo),
// to round-off: ghosts.hpp promises every pair on the rank of i exactly once per image,
// whatever the rank count, only the summation order changing. Two sets: random gas in a
// periodic box, where the halo must carry the periodic images across rank boundaries, and
// clumpy open gas, where h spans a factor of tens and the halo is widened. Run on 1, 2 and
// 3 ranks (tests/unit/ranks.txt).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "domain/decomposition.hpp"
#include "mpi_test_support.hpp"
#include "sph/eos.hpp"
#include "sph/ghosts.hpp"
#include "sph/kernel.hpp"
#include "test_sph_support.hpp"

using namespace gcturb;
using namespace gcturb::sph;
using namespace sph_test;
using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;

namespace {

using Kernel = CubicSpline;
using Eos = Adiabatic;
constexpr double kAlpha = 0.75;  // ForceConfig's default ArtBulkViscConst

// What one particle's passes give, gathered from its owner.
struct Result {
  std::uint64_t id;
  double h, density, grad_h_factor, div_v, curl_v, acceleration[3], entropy_rate;
};

struct Pass {
  std::vector<Result> results;  // every particle of the communicator, by ID
  std::size_t imported = 0;     // halo particles, summed over the ranks
  std::vector<Vec3> halo;       // this rank's halo particles' positions
  std::size_t fewest_local = 0;  // gas on the rank holding the least
  int widenings = 0;
  DensityConfig density;
};

// Particle i of `gas` as gas of a ParticleStore, on rank i mod size (a start unlike the
// decomposition's, which must move them).
ParticleStore initial_share(const GasSet& gas, MPI_Comm comm) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  ParticleStore p;
  for (std::size_t i = 0; i < gas.size(); ++i) {
    if (static_cast<int>(i % static_cast<std::size_t>(size)) != rank) continue;
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = gas.id[i];
    p.type[k] = 0;
    p.position[k] = gas.position[i];
    p.velocity[k] = gas.velocity[i];
    p.mass[k] = gas.mass[i];
    p.entropy[k] = gas.entropy[i];
  }
  return p;
}

// The SPH stage of run::ForcePipeline (compute_hydro), on `gas` spread over `comm`. With a
// `solved` predicate (of ID and position), then a second stage as with individual time
// steps, on the state the first left in the store (its h, rho, f, div v, curl v): only the
// particles it picks are solved (and ask for a halo); the results are those of the second
// stage for them and of the first for the others, `imported` that of the second stage.
Pass solve_on(const GasSet& all, const Box& box, MPI_Comm comm,
              const std::function<bool(std::uint64_t, const Vec3&)>& solved = {}) {
  Pass out;
  ParticleStore store = initial_share(all, comm);
  domain::decompose(store, {}, comm);
  const std::size_t n_gas = store.count_gas();

  // Global m_mean (thesis eq. 2.4) and first h, as compute_hydro derives them, so that
  // nothing depends on the rank count.
  double mass = 0;
  for (std::size_t i = 0; i < n_gas; ++i) mass += store.mass[i];
  MPI_Allreduce(MPI_IN_PLACE, &mass, 1, MPI_DOUBLE, MPI_SUM, comm);
  const double n_total = static_cast<double>(all.size());
  DensityConfig& cfg = out.density;
  cfg.mean_mass = mass / n_total;
  if (box.periodic) {
    cfg.initial_smoothing_length = std::cbrt(3.0 * cfg.des_num_ngb * box.length[0] * box.length[1] * box.length[2] /
                                             (4.0 * std::numbers::pi * n_total));
  } else {
    // The cap and first h from the gas's bounding box, as compute_hydro has them.
    std::array<double, 6> bounds;  // -lo x y z, hi x y z
    bounds.fill(std::numeric_limits<double>::lowest());
    for (const Vec3& x : all.position)
      for (int k = 0; k < 3; ++k) {
        bounds[static_cast<std::size_t>(k)] = std::max(bounds[static_cast<std::size_t>(k)], -x[k]);
        bounds[static_cast<std::size_t>(3 + k)] = std::max(bounds[static_cast<std::size_t>(3 + k)], x[k]);
      }
    double volume = 1, diagonal2 = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      volume *= bounds[3 + k] + bounds[k];
      diagonal2 += (bounds[3 + k] + bounds[k]) * (bounds[3 + k] + bounds[k]);
    }
    cfg.max_smoothing_length = 2.0 * std::sqrt(diagonal2);
    cfg.initial_smoothing_length = std::cbrt(3.0 * cfg.des_num_ngb * volume / (4.0 * std::numbers::pi * n_total));
  }

  GasSet gas;
  GhostExchange ghosts(box, comm);
  NeighbourLists lists;
  std::optional<NeighbourTree> tree;
  std::vector<std::uint8_t> active;
  auto stage = [&] {
    load_local_gas(store, gas);
    cfg.active = active;
    ghosts.import(gas, cfg.initial_smoothing_length, active);
    for (;; ++out.widenings) {
      tree.emplace(gas.position, box);
      compute_density<Kernel>(gas, *tree, cfg, lists);
      if (ghosts.margin_sufficient(gas)) break;
      if (out.widenings >= 20) throw Error("the halo did not cover the smoothing lengths after 20 widenings");
      ghosts.widen(gas);
      load_local_gas(store, gas);
      ghosts.reimport(gas);
    }
    ghosts.refresh(gas, lists);
    ForceConfig fcfg;
    fcfg.art_bulk_visc_const = kAlpha;
    fcfg.active = active;
    compute_forces<Kernel, Eos>(gas, lists, *tree, fcfg, NoExternalPressure{});
  };
  stage();
  if (solved) {
    // The store as the time loop leaves it: the density block of the last solve.
    store_density(gas, store);
    std::vector<Vec3> first_acceleration(gas.acceleration.begin(), gas.acceleration.begin() + gas.n_local);
    std::vector<double> first_rate(gas.entropy_rate.begin(), gas.entropy_rate.begin() + gas.n_local);
    active.assign(n_gas, 0);
    for (std::size_t i = 0; i < n_gas; ++i) active[i] = solved(store.id[i], store.position[i]) ? 1 : 0;
    gas = GasSet{};
    stage();
    for (std::size_t i = 0; i < gas.n_local; ++i)
      if (!active[i]) {
        gas.acceleration[i] = first_acceleration[i];
        gas.entropy_rate[i] = first_rate[i];
      }
  }

  std::vector<Result> mine(gas.n_local);
  for (std::size_t i = 0; i < gas.n_local; ++i) {
    const Vec3& a = gas.acceleration[i];
    mine[i] = {gas.id[i], gas.smoothing_length[i], gas.density[i], gas.grad_h_factor[i], gas.div_v[i], gas.curl_v[i], {a.x, a.y, a.z},
               gas.entropy_rate[i]};
  }
  int size = 1;
  MPI_Comm_size(comm, &size);
  const int bytes = static_cast<int>(mine.size() * sizeof(Result));
  std::vector<int> counts(static_cast<std::size_t>(size)), offsets(counts.size());
  MPI_Allgather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (std::size_t r = 1; r < counts.size(); ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  out.results.resize(static_cast<std::size_t>(offsets.back() + counts.back()) / sizeof(Result));
  MPI_Allgatherv(mine.data(), bytes, MPI_BYTE, out.results.data(), counts.data(), offsets.data(), MPI_BYTE, comm);
  std::sort(out.results.begin(), out.results.end(), [](const Result& a, const Result& b) { return a.id < b.id; });
  out.halo.assign(gas.position.begin() + static_cast<std::ptrdiff_t>(gas.n_local), gas.position.end());
  unsigned long long counts_ll[2] = {ghosts.imported(), gas.n_local};
  MPI_Allreduce(MPI_IN_PLACE, &counts_ll[0], 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, &counts_ll[1], 1, MPI_UNSIGNED_LONG_LONG, MPI_MIN, comm);
  out.imported = counts_ll[0];
  out.fewest_local = counts_ll[1];
  return out;
}

// Random gas in a periodic 4 x 0.6 x 0.6 slab: h ~ 0.22 varies by factors of a few (many
// pairs with h_i < r < h_j) and stays below the short sides; the decomposition cuts the long
// side, so the halo is a part of the set and the ranks at x ~ 0 and x ~ L_x meet only
// through the periodic images.
const Box kSlab = periodic_box(4, 0.6, 0.6);
GasSet periodic_gas() {
  GasSet g = random_gas(2000, 1.0, 1e-3, 0.5, 0.5, 2.0, 201);
  for (Vec3& x : g.position) x = {x.x * kSlab.length[0], x.y * kSlab.length[1], x.z * kSlab.length[2]};
  return g;
}

// Three Gaussian clumps of widths 0.02, 0.06 and 0.15 apart in a sparse uniform background
// in [0, 3) x [0, 3) x [0, 1) (open box): densities spanning 10^4, so the first halo (from one
// h for all) is too narrow for the background and is widened.
GasSet clumpy_gas() {
  GasSet g = random_gas(150, 1.0, 1e-3, 0.5, 0.5, 2.0, 202);
  for (Vec3& x : g.position) x = {3 * x.x, 3 * x.y, x.z};
  std::mt19937_64 rng(203);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const struct { Vec3 centre; double width; int n; } clumps[] = {
      {{0.5, 0.5, 0.5}, 0.02, 350}, {{2.5, 0.6, 0.4}, 0.06, 350}, {{1.5, 2.3, 0.5}, 0.15, 350}};
  for (const auto& c : clumps)
    for (int p = 0; p < c.n; ++p)
      add_particle(g, c.centre + c.width * Vec3{gauss(rng), gauss(rng), gauss(rng)}, 1e-3 * (1 + u(rng)),
                   {0.5 * gauss(rng), 0.5 * gauss(rng), 0.5 * gauss(rng)}, 0.5 + 1.5 * u(rng));
  return g;
}

// The full set with the pass's h and density block, the particles this rank checks (every
// size-th by ID) first as the "local" part: the brute force sums over all of them.
GasSet with_results(const GasSet& all, const std::vector<Result>& results, std::vector<std::size_t>& order) {
  const std::size_t n = all.size(), rank = static_cast<std::size_t>(comm_rank()),
                    size = static_cast<std::size_t>(comm_size());
  order.clear();
  for (std::size_t i = rank; i < n; i += size) order.push_back(i);
  for (std::size_t i = 0; i < n; ++i)
    if (i % size != rank) order.push_back(i);
  GasSet g;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    add_particle(g, all.position[i], all.mass[i], all.velocity[i], all.entropy[i]);
    g.id[k] = all.id[i];
    g.smoothing_length[k] = results[i].h;
    g.density[k] = results[i].density;
    g.grad_h_factor[k] = results[i].grad_h_factor;
    g.div_v[k] = results[i].div_v;  // the Balsara switch of the brute-force viscosity
    g.curl_v[k] = results[i].curl_v;
  }
  g.n_local = (n - rank + size - 1) / size;
  return g;
}

void check_against_brute_force_and_one_rank(const GasSet& all, const Box& box, const char* name) {
  const Pass pass = solve_on(all, box, MPI_COMM_WORLD);
  const Pass single = solve_on(all, box, MPI_COMM_SELF);
  const std::size_t n = all.size();
  ASSERT_EQ(pass.results.size(), n);
  ASSERT_EQ(single.results.size(), n);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(pass.results[i].id, all.id[i]) << "particle IDs 1..N, once each";
  if (comm_size() > 1) {
    // Not vacuous: every rank holds gas and the halo is in use.
    EXPECT_GT(pass.fewest_local, n / (2 * static_cast<std::size_t>(comm_size())));
    EXPECT_GT(pass.imported, 0u);
  }

  // (a) the brute force at the pass's h, for this rank's share of the particles.
  std::vector<std::size_t> order;
  GasSet g = with_results(all, pass.results, order);
  std::vector<double> rho, f, divv, curlv;
  brute_density<Kernel>(g, box, rho, f, divv, curlv);
  const BruteForces ref = brute_forces<Kernel, Eos>(g, box, kAlpha, 0.0);
  double acc_scale = 0, heat_scale = 0;
  for (std::size_t k = 0; k < g.n_local; ++k) {
    acc_scale = std::max(acc_scale, norm(ref.acc[k]));
    heat_scale = std::max(heat_scale, std::abs(ref.dadt[k]));
  }
  MPI_Allreduce(MPI_IN_PLACE, &acc_scale, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &heat_scale, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  double worst[6] = {0, 0, 0, 0, 0, 0};  // rho, f, acc, dA/dt, neighbour number off the band, vs 1 rank
  const DensityConfig& cfg = pass.density;
  std::size_t failures = 0;
  for (std::size_t k = 0; k < g.n_local; ++k) {
    const Result& r = pass.results[order[k]];
    const Vec3 acc{r.acceleration[0], r.acceleration[1], r.acceleration[2]};
    const double e_rho = std::abs(r.density - rho[k]) / rho[k], e_f = std::abs(r.grad_h_factor - f[k]) / f[k],
                 e_acc = norm(acc - ref.acc[k]) / acc_scale, e_heat = std::abs(r.entropy_rate - ref.dadt[k]) / heat_scale,
                 e_v = std::max(std::abs(r.div_v - divv[k]), std::abs(r.curl_v - curlv[k])) /
                       (std::abs(divv[k]) + curlv[k] + 1);
    // h solves (4 pi/3) h^3 rho / m_mean = DesNumNgb +- MaxNumNgbDeviation (thesis eq. 2.4),
    // rho from the brute force.
    const double ngb = 4 * std::numbers::pi / 3 * r.h * r.h * r.h * rho[k] / cfg.mean_mass;
    const double off_band = std::max(0.0, std::abs(ngb - cfg.des_num_ngb) - cfg.max_num_ngb_deviation);
    worst[0] = std::max(worst[0], e_rho);
    worst[1] = std::max({worst[1], e_f, e_v});
    worst[2] = std::max(worst[2], e_acc);
    worst[3] = std::max(worst[3], e_heat);
    worst[4] = std::max(worst[4], off_band);
    if (!(e_rho <= 1e-12 && e_f <= 1e-10 && e_acc <= 1e-11 && e_heat <= 1e-11 && e_v <= 1e-10 && off_band <= 1e-9) && failures++ < 5)
      ADD_FAILURE() << name << " on " << comm_size() << " ranks, particle ID " << r.id << ": rho " << r.density
                    << " (brute force " << rho[k] << "), f " << r.grad_h_factor << " (" << f[k] << "), |a - a_brute| "
                    << norm(acc - ref.acc[k]) << " of max |a| " << acc_scale << ", dA/dt " << r.entropy_rate << " ("
                    << ref.dadt[k] << "), neighbour number " << ngb;
  }
  EXPECT_EQ(failures, 0u) << name << ": particles off the brute force";

  // (b) the one-rank pass, every particle.
  std::size_t differ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Result &r = pass.results[i], &s = single.results[i];
    double e = std::max({std::abs(r.h - s.h) / s.h, std::abs(r.density - s.density) / s.density,
                         std::abs(r.grad_h_factor - s.grad_h_factor) / s.grad_h_factor,
                         std::abs(r.entropy_rate - s.entropy_rate) / heat_scale});
    for (int d = 0; d < 3; ++d) e = std::max(e, std::abs(r.acceleration[d] - s.acceleration[d]) / acc_scale);
    worst[5] = std::max(worst[5], e);
    if (!(e <= 1e-11) && differ++ < 5)
      ADD_FAILURE() << name << " on " << comm_size() << " ranks, particle ID " << r.id << " differs from one rank by "
                    << e << ": h " << r.h << " (" << s.h << "), rho " << r.density << " (" << s.density << ")";
  }
  EXPECT_EQ(differ, 0u) << name << ": particles off the one-rank pass";

  MPI_Allreduce(MPI_IN_PLACE, worst, 6, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  if (comm_rank() == 0)
    std::printf("  %s, %zu particles on %d ranks (%zu imported, %d widenings): vs brute force: rho %.1e, f and div/curl v %.1e, "
                "|a| %.1e, dA/dt %.1e (of the max), neighbour number off the band by %.1e; vs one rank %.1e\n",
                name, n, comm_size(), pass.imported, pass.widenings, worst[0], worst[1], worst[2], worst[3], worst[4],
                worst[5]);
}

}  // namespace

// Tolerances: rho 1e-12 and f 1e-10 relative, div v and |curl v| 1e-10 of |div v| + |curl v| + 1, a and dA/dt 1e-11 of the largest |a|, |dA/dt|
// (the single-rank tests' bounds in test_sph_density.cpp and test_sph_forces.cpp: sums of
// ~100 terms in another order); 1e-11 against the one-rank pass for h, rho, f, a, dA/dt,
// since h comes from the same Newton steps on sums equal to round-off.
TEST(SphMpi, PeriodicGasMatchesBruteForceAndOneRank) {
  check_against_brute_force_and_one_rank(periodic_gas(), kSlab, "periodic random gas");
}

TEST(SphMpi, ClumpyOpenGasMatchesBruteForceAndOneRank) {
  check_against_brute_force_and_one_rank(clumpy_gas(), open_box(), "clumpy open gas");
}

// Individual time steps (src/run/hierarchy.cpp): with a third of the gas active, on the
// state the full pass left (each inactive particle with its h, rho, f, div v, curl v), the
// active particles get the h, rho and forces of the full pass to round-off, on every rank
// count: 1e-12 of the largest |a| and |dA/dt| (measured below 1e-15; sums of the same
// terms, the partners of the inactive found by the reverse search).
// The largest difference between two passes over the particles `picked` (by index of the
// set): h and rho relative, a and dA/dt in units of the full pass's largest |a| and |dA/dt|.
double largest_difference(const Pass& full, const Pass& part, const std::function<bool(std::size_t)>& picked,
                          std::size_t& count) {
  double acc_scale = 0, heat_scale = 0;
  for (const Result& r : full.results) {
    acc_scale = std::max(acc_scale, std::hypot(r.acceleration[0], r.acceleration[1], r.acceleration[2]));
    heat_scale = std::max(heat_scale, std::abs(r.entropy_rate));
  }
  double worst = 0;
  count = 0;
  for (std::size_t i = 0; i < full.results.size(); ++i) {
    const Result &f = full.results[i], &p = part.results[i];
    if (!picked(i)) continue;
    ++count;
    double e = std::max({std::abs(p.h - f.h) / f.h, std::abs(p.density - f.density) / f.density,
                         std::abs(p.entropy_rate - f.entropy_rate) / heat_scale});
    for (int d = 0; d < 3; ++d) e = std::max(e, std::abs(p.acceleration[d] - f.acceleration[d]) / acc_scale);
    worst = std::max(worst, e);
  }
  return worst;
}

// Individual time steps (src/run/hierarchy.cpp): with a third of the gas active, on the
// state the full pass left (each inactive particle with its h, rho, f, div v, curl v), the
// active particles get the h, rho and forces of the full pass to round-off, on every rank
// count: 1e-12 of the largest |a| and |dA/dt| (measured below 1e-15; sums of the same
// terms, the partners of the inactive found by the reverse search).
TEST(SphMpi, ActiveThirdGetsTheResultsOfTheFullPass) {
  const GasSet all = clumpy_gas();
  const Pass full = solve_on(all, open_box(), MPI_COMM_WORLD);
  const Pass part = solve_on(all, open_box(), MPI_COMM_WORLD, [](std::uint64_t id, const Vec3&) { return id % 3 == 0; });
  const std::size_t n = all.size();
  ASSERT_EQ(part.results.size(), n);
  std::size_t active = 0;
  const double worst = largest_difference(full, part, [&](std::size_t i) { return all.id[i] % 3 == 0; }, active);
  EXPECT_GT(active, n / 4);
  EXPECT_LE(worst, 1e-12);
  if (comm_rank() == 0)
    std::printf("  a third of %zu particles active on %d ranks: largest difference from the full pass %.1e\n", n,
                comm_size(), worst);
}

// Only the solved gas asks for a halo: with one clump active (the one of width 0.06, within
// 0.15 of its centre), its particles get the full pass's results as above, and the halo is
// that clump's surroundings. Asked for around every local particle, as for a full pass, it
// would be the full pass's halo; the clump's is less than half of it (measured: 394 of 1200
// particles on 2 ranks, where the cut runs through the clump; 270 of 2398 on 3).
TEST(SphMpi, ActiveClumpAsksForItsOwnHaloOnly) {
  const GasSet all = clumpy_gas();
  const Vec3 centre{2.5, 0.6, 0.4};
  const auto in_clump = [&](const Vec3& x) { return norm(x - centre) < 0.15; };
  const Pass full = solve_on(all, open_box(), MPI_COMM_WORLD);
  const Pass part = solve_on(all, open_box(), MPI_COMM_WORLD, [&](std::uint64_t, const Vec3& x) { return in_clump(x); });
  ASSERT_EQ(part.results.size(), all.size());
  std::size_t active = 0;
  const double worst = largest_difference(full, part, [&](std::size_t i) { return in_clump(all.position[i]); }, active);
  EXPECT_GT(active, 250u);
  EXPECT_LE(worst, 1e-12);
  if (comm_size() > 1) {
    EXPECT_GT(part.imported, 0u);
    EXPECT_LE(part.imported, full.imported / 2) << "the halo of one active clump is not less than the full pass's";
  }
  if (comm_rank() == 0)
    std::printf("  one clump of %zu particles active on %d ranks: largest difference from the full pass %.1e, halo %zu "
                "(full pass %zu)\n", active, comm_size(), worst, part.imported, full.imported);
}

// Patches of the solved gas end where the next particle lies far beyond its h: with the cores
// of the two outer clumps of a row of three solved, the middle clump (no pair of theirs) is
// not in any halo. As one patch (fewer than 128 solved particles), their box would hold it.
TEST(SphMpi, SolvedGasFarApartAsksForNothingBetween) {
  GasSet all;
  std::mt19937_64 rng(204);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vec3 centres[3] = {{0.5, 0.5, 0.5}, {2.5, 0.5, 0.5}, {4.5, 0.5, 0.5}};
  for (const Vec3& c : centres)
    for (int p = 0; p < 300; ++p)
      add_particle(all, c + 0.05 * Vec3{gauss(rng), gauss(rng), gauss(rng)}, 1e-3, 0.3 * Vec3{gauss(rng), gauss(rng), gauss(rng)});
  const auto solved = [&](const Vec3& x) { return norm(x - centres[0]) < 0.03 || norm(x - centres[2]) < 0.03; };
  const Pass full = solve_on(all, open_box(), MPI_COMM_WORLD);
  const Pass part = solve_on(all, open_box(), MPI_COMM_WORLD, [&](std::uint64_t, const Vec3& x) { return solved(x); });
  std::size_t active = 0;
  const double worst = largest_difference(full, part, [&](std::size_t i) { return solved(all.position[i]); }, active);
  EXPECT_GT(active, 20u);
  EXPECT_LE(worst, 1e-12);
  unsigned long long between = 0;
  for (const Vec3& x : part.halo) between += norm(x - centres[1]) < 0.5;
  MPI_Allreduce(MPI_IN_PLACE, &between, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(between, 0u) << "particles of the middle clump were imported";
  if (comm_rank() == 0)
    std::printf("  two far cores, %zu particles active on %d ranks: largest difference from the full pass %.1e, halo %zu "
                "(full pass %zu), of the middle clump %llu\n", active, comm_size(), worst, part.imported, full.imported,
                between);
}

// The halo's byte exchange of the time-step limiter (src/run/timestep_limiter.cpp):
// GhostExchange::share gives every imported particle its owner's value, return_max raises
// each owner's value to the largest its copies on other ranks were given. Values from the
// IDs (exact small integers), on the periodic slab after the density pass and the refresh
// (the halo the limiter sees): every imported copy must carry its owner's value, and every
// local particle must come back with the larger of its own value and its copies' if some
// rank imported it, its own if none did.
TEST(SphMpi, HaloBytesReachImportersAndReturnToOwners) {
  const GasSet all = periodic_gas();
  const Box& box = kSlab;
  ParticleStore store = initial_share(all, MPI_COMM_WORLD);
  domain::decompose(store, {}, MPI_COMM_WORLD);
  DensityConfig cfg;
  double mass = 0;
  for (double m : all.mass) mass += m;
  cfg.mean_mass = mass / static_cast<double>(all.size());
  cfg.initial_smoothing_length = std::cbrt(3.0 * cfg.des_num_ngb * box.length[0] * box.length[1] * box.length[2] /
                                           (4.0 * std::numbers::pi * static_cast<double>(all.size())));
  GasSet gas;
  GhostExchange ghosts(box, MPI_COMM_WORLD);
  NeighbourLists lists;
  load_local_gas(store, gas);
  ghosts.import(gas, cfg.initial_smoothing_length);
  for (int attempt = 0;; ++attempt) {
    const NeighbourTree tree(gas.position, box);
    compute_density<Kernel>(gas, tree, cfg, lists);
    if (ghosts.margin_sufficient(gas)) break;
    ASSERT_LT(attempt, 20);
    ghosts.widen(gas);
    load_local_gas(store, gas);
    ghosts.reimport(gas);
  }
  ghosts.refresh(gas, lists);
  const std::size_t n_local = gas.n_local;
  const auto owner_value = [](std::uint64_t id) { return static_cast<std::uint8_t>(1 + id % 200); };
  const auto copy_value = [](std::uint64_t id) { return static_cast<std::uint8_t>(1 + (7 * id) % 200); };

  std::vector<std::uint8_t> values(gas.size(), 0);
  for (std::size_t i = 0; i < n_local; ++i) values[i] = owner_value(gas.id[i]);
  ghosts.share(values, n_local);
  std::size_t wrong = 0;
  for (std::size_t j = n_local; j < gas.size(); ++j) wrong += values[j] != owner_value(gas.id[j]);
  EXPECT_EQ(wrong, 0u) << "imported copies without their owner's value";

  // Every rank's imported IDs, to know which local particles have copies.
  std::vector<std::uint64_t> imported_ids(gas.id.begin() + static_cast<std::ptrdiff_t>(n_local), gas.id.end());
  int count = static_cast<int>(imported_ids.size());
  std::vector<int> counts(static_cast<std::size_t>(comm_size())), offsets(counts.size());
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (std::size_t r = 1; r < counts.size(); ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<std::uint64_t> every(static_cast<std::size_t>(offsets.back() + counts.back()));
  MPI_Allgatherv(imported_ids.data(), count, MPI_UINT64_T, every.data(), counts.data(), offsets.data(), MPI_UINT64_T,
                 MPI_COMM_WORLD);
  std::sort(every.begin(), every.end());
  if (comm_size() > 1) {
    EXPECT_GT(every.size(), 0u);
  }

  // The owners keep their own values: those below their copies' must rise, the others stay.
  for (std::size_t j = n_local; j < gas.size(); ++j) values[j] = copy_value(gas.id[j]);
  ghosts.return_max(values, n_local);
  wrong = 0;
  for (std::size_t i = 0; i < n_local; ++i) {
    const bool has_copies = std::binary_search(every.begin(), every.end(), gas.id[i]);
    const std::uint8_t own = owner_value(gas.id[i]);
    wrong += values[i] != (has_copies ? std::max(own, copy_value(gas.id[i])) : own);
  }
  EXPECT_EQ(wrong, 0u) << "owners without the value of their copies";
}
