// bench/gravity, MPI mode: seconds per force evaluation of gravity::tree_gravity_mpi on the
// clumpy galactic-centre set (100 clouds of 1000; adaptive softening, 64 neighbours, floor
// 2.8 x 0.001 pc) at ErrTolForceAcc 0.005, decomposed with domain::decompose over the ranks
// of the job, and the force error against direct summation on a random subset of targets.
// Run as `bench_gravity_mpi` (1 rank) or `mpirun -np 2 bench_gravity_mpi` (2 ranks), with
// OMP_NUM_THREADS to choose threads per rank. Prints a table row per phase and one
// machine-readable "BENCH {...}" line.
//
// usage: bench_gravity_mpi [--clouds N] [--per-cloud N] [--targets N] [--reps N] [--alpha A]
#include <mpi.h>
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "bench/common/timing.hpp"
#include "bench/gravity/distributions.hpp"
#include "domain/decomposition.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"

using namespace gcturb;

namespace {

using bench::process_cpu_seconds;

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int ranks = 1, rank = 0;
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int clouds = 100, per_cloud = 1000, targets = 1000, reps = 3;
  double alpha = 0.005;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::atof(argv[++i]) : 0.0; };
    if (a == "--clouds") clouds = static_cast<int>(next());
    else if (a == "--per-cloud") per_cloud = static_cast<int>(next());
    else if (a == "--targets") targets = static_cast<int>(next());
    else if (a == "--reps") reps = static_cast<int>(next());
    else if (a == "--alpha") alpha = next();
    else {
      if (rank == 0) std::fprintf(stderr, "bench_gravity_mpi: unknown argument %s\n", a.c_str());
      MPI_Abort(MPI_COMM_WORLD, 2);
    }
  }

  // The set, on rank 0, then decomposed; the spline support travels as smoothing_length.
  const bench::ParticleSet s = bench::clumpy_galactic_centre(clouds, per_cloud, 2);
  const std::size_t n = s.position.size();
  std::vector<double> h_all = bench::neighbour_radii(s.position, 64);
  for (auto& x : h_all) x = std::max(x, gravity::kSplineSupportPerPlummer * 0.001);
  ParticleStore local;
  if (rank == 0) {
    local.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      local.position[i] = s.position[i];
      local.mass[i] = s.mass[i];
      local.id[i] = i + 1;
      local.type[i] = 0;
      local.smoothing_length[i] = h_all[i];
    }
  }
  domain::decompose(local, {}, MPI_COMM_WORLD);
  const std::vector<double> h = local.smoothing_length;

  gravity::TreeGravityOptions options;
  options.criterion.error_tol_force_acc = alpha;
  // old accelerations as in a run: a first-step (Barnes-Hut) force, then one relative one
  auto magnitudes = [](const std::vector<Vec3>& a) {
    std::vector<double> m(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) m[i] = norm(a[i]);
    return m;
  };
  gravity::tree_gravity_mpi(local, h, {}, s.G, options, MPI_COMM_WORLD);
  std::vector<double> old = magnitudes(local.gravity_acceleration);
  gravity::tree_gravity_mpi(local, h, old, s.G, options, MPI_COMM_WORLD);
  old = magnitudes(local.gravity_acceleration);

  double best = 1e300;
  gravity::EssentialTreeStats best_ex;
  double best_cpu = 1e300;  // CPU seconds of the walks summed over ranks and threads (load-independent)
  // CPU seconds of the whole call summed over ranks and threads (includes MPI's and OpenMP's
  // busy waiting, so on an idle machine about cores x wall seconds)
  double best_total_cpu = 1e300;
  std::vector<std::uint32_t> interactions;
  for (int r = 0; r < reps; ++r) {
    gravity::EssentialTreeStats ex;
    gravity::TreeGravityStats st;
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime(), c0 = process_cpu_seconds();
    interactions = gravity::tree_gravity_mpi(local, h, old, s.G, options, MPI_COMM_WORLD, &st, &ex);
    double dt = MPI_Wtime() - t0, dc = process_cpu_seconds() - c0;
    MPI_Allreduce(MPI_IN_PLACE, &dt, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &dc, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    best_total_cpu = std::min(best_total_cpu, dc);
    double cpu = st.walk_seconds + st.evaluation_seconds;
    MPI_Allreduce(MPI_IN_PLACE, &cpu, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    best_cpu = std::min(best_cpu, cpu);
    if (dt < best) { best = dt; best_ex = ex; }
  }
  double phase[3] = {best_ex.build_seconds, best_ex.exchange_seconds, best_ex.walk_seconds};
  MPI_Allreduce(MPI_IN_PLACE, phase, 3, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  unsigned long long imported[2] = {best_ex.nodes_received, best_ex.particles_received};
  MPI_Allreduce(MPI_IN_PLACE, imported, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  double inter = 0;
  for (auto k : interactions) inter += k;
  MPI_Allreduce(MPI_IN_PLACE, &inter, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);

  // Errors on targets chosen by ID: every rank sums its targets directly over the whole set.
  bench::Random rng(7);
  std::vector<char> is_target(n + 1, 0);
  for (int k = 0; k < targets; ++k) is_target[1 + static_cast<std::size_t>(rng.uniform() * static_cast<double>(n))] = 1;
  std::vector<double> err;
  for (std::size_t i = 0; i < local.size(); ++i) {
    if (!is_target[local.id[i]]) continue;
    const std::size_t a = local.id[i] - 1;
    Vec3 exact{};
    for (std::size_t j = 0; j < n; ++j) {
      if (j == a) continue;
      const Vec3 d = s.position[j] - s.position[a];
      exact += s.G * s.mass[j] * gravity::spline_force_factor(norm(d), std::max(h_all[a], h_all[j])) * d;
    }
    err.push_back(norm(local.gravity_acceleration[i] - exact) / norm(exact));
  }
  int count = static_cast<int>(err.size());
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<double> all_err(rank == 0 ? static_cast<std::size_t>(offsets[ranks - 1] + counts[ranks - 1]) : 0);
  MPI_Gatherv(err.data(), count, MPI_DOUBLE, all_err.data(), counts.data(), offsets.data(), MPI_DOUBLE, 0,
              MPI_COMM_WORLD);
  if (rank == 0) {
    const int threads = omp_get_max_threads();
    const double med = percentile(all_err, 0.5), p99 = percentile(all_err, 0.99);
    std::printf("tree_gravity_mpi, clumpy %zu particles, ErrTolForceAcc %g, %d rank(s) x %d thread(s)\n", n, alpha,
                ranks, threads);
    std::printf("  seconds per force evaluation %.3f (max over ranks: build %.3f, essential trees + exchange %.3f, "
                "walks %.3f)\n", best, phase[0], phase[1], phase[2]);
    std::printf("  CPU seconds in the walks, summed over ranks and threads: %.3f (whole call: %.3f)\n", best_cpu,
                best_total_cpu);
    std::printf("  interactions per particle %.0f, imported %llu nodes and %llu particles in all\n",
                inter / static_cast<double>(n), imported[0], imported[1]);
    std::printf("  force error on %zu targets: median %.2e, p99 %.2e\n", all_err.size(), med, p99);
    std::printf("  particle-force evaluations per second per core: %.3g\n",
                static_cast<double>(n) / best / (ranks * threads));
    std::printf("BENCH {\"bench\": \"gravity_mpi\", \"n\": %zu, \"alpha\": %g, \"ranks\": %d, \"threads\": %d, "
                "\"seconds\": %.4f, \"exchange_seconds\": %.4f, \"walk_cpu_seconds\": %.4f, \"cpu_seconds\": %.4f, \"interactions\": %.1f, \"median\": %.3e, "
                "\"p99\": %.3e}\n",
                n, alpha, ranks, threads, best, phase[1], best_cpu, best_total_cpu, inter / static_cast<double>(n), med, p99);
  }
  MPI_Finalize();
  return 0;
}
