// bench/gravity, direct summation: the pair-interaction rate of gravity::direct_summation
// (the exact reference the tree is checked against) on a Plummer sphere of N particles
// (default 4096) with softening lengths 0.02 .. 0.2, the particles dealt round-robin over the
// ranks of the job; best wall time of --reps calls. Its correctness is tested in
// tests/unit/test_direct_summation.cpp; this only times it.
// Run as `bench_direct_summation` or `mpirun -np 2 bench_direct_summation`. Prints one
// table row and one machine-readable "BENCH {...}" line.
//
// usage: bench_direct_summation [--n N] [--reps N]
#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench/common/timing.hpp"
#include "bench/gravity/distributions.hpp"
#include "gravity/direct_summation.hpp"

using namespace gcturb;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::size_t n = 4096;
  int reps = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--n" && i + 1 < argc) {
      n = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--reps" && i + 1 < argc) {
      reps = std::max(1, std::atoi(argv[++i]));
    } else {
      if (rank == 0) std::fprintf(stderr, "bench_direct_summation: unknown argument %s\n", a.c_str());
      MPI_Finalize();
      return 2;
    }
  }

  const bench::ParticleSet set = bench::plummer_sphere(n, 11);
  bench::Random rng(12);
  ParticleStore local;
  std::vector<double> softening;
  for (std::size_t i = 0; i < n; ++i) {
    const double h = rng.uniform(0.02, 0.2);
    if (static_cast<int>(i % static_cast<std::size_t>(ranks)) != rank) continue;
    const std::size_t k = local.size();
    local.resize(k + 1);
    local.position[k] = set.position[i];
    local.mass[k] = set.mass[i];
    local.id[k] = i + 1;
    local.type[k] = 1;
    softening.push_back(h);
  }

  double best = 1e30, cpu = 0;
  for (int r = 0; r < reps; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double start = MPI_Wtime(), cpu_start = bench::process_cpu_seconds();
    gravity::direct_summation(local, softening, set.G, MPI_COMM_WORLD);
    MPI_Barrier(MPI_COMM_WORLD);
    const double seconds = MPI_Wtime() - start;
    if (seconds < best) {
      best = seconds;
      cpu = bench::process_cpu_seconds() - cpu_start;
    }
  }
  MPI_Allreduce(MPI_IN_PLACE, &cpu, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  const double pairs = static_cast<double>(n) * static_cast<double>(n - 1);
  if (rank == 0) {
    std::printf("direct_summation, Plummer N = %zu, %d rank(s): %.4f s (CPU %.4f s summed over ranks), "
                "%.3g pair interactions/s\n", n, ranks, best, cpu, pairs / best);
    std::printf("BENCH {\"bench\": \"direct_summation\", \"n\": %zu, \"ranks\": %d, \"seconds\": %.6g, "
                "\"cpu_seconds\": %.6g, \"pairs_per_second\": %.6g}\n", n, ranks, best, cpu, pairs / best);
  }
  MPI_Finalize();
  return 0;
}
