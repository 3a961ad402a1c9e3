// bench/gravity, TreePM in an isolated box: where a TreePM force evaluation's time goes,
// beside the plain tree, on a Plummer sphere (the reference fork: 0.27 s per step at 4000
// particles with TreePM against 0.05 s with the tree). For each PMGRID it prints the wall and
// CPU seconds of the plain tree_gravity_mpi, and of treepm_gravity_mpi split into the
// short-range tree walk and the mesh's phases (PmStats: assignment, the rank-sum of the
// density, the padded FFTs with the Green's function, interpolation; the kernel setup, an FFT
// of the doubled mesh, happens once while the region stays). Run under mpirun for several
// ranks: every rank holds and transforms the whole mesh.
//
// usage: bench_treepm [--n N] [--grids 32,64,128] [--reps N]
#include <mpi.h>
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "bench/common/timing.hpp"
#include "bench/gravity/distributions.hpp"
#include "domain/decomposition.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"
#include "gravity/treepm.hpp"

using namespace gcturb;

namespace {

using bench::process_cpu_seconds;

double max_over_ranks(double x) {
  MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::size_t n = 4000;
  int reps = 5;
  std::vector<int> grids = {32, 64, 128};
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--n") n = static_cast<std::size_t>(std::atol(argv[i + 1]));
    else if (a == "--reps") reps = std::atoi(argv[i + 1]);
    else if (a == "--grids") {
      grids.clear();
      std::stringstream in(argv[i + 1]);
      for (std::string g; std::getline(in, g, ',');) grids.push_back(std::atoi(g.c_str()));
    }
  }
  const bench::ParticleSet s = bench::plummer_sphere(n, 3);
  ParticleStore local;
  if (rank == 0) {
    local.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      local.position[i] = s.position[i];
      local.mass[i] = s.mass[i];
      local.id[i] = i + 1;
    }
  }
  domain::decompose(local, {}, MPI_COMM_WORLD);
  const std::vector<double> h(local.size(), gravity::kSplineSupportPerPlummer * 0.01);
  gravity::TreeGravityOptions options;  // relative criterion, ErrTolForceAcc 0.005
  std::vector<double> old;
  gravity::tree_gravity_mpi(local, h, {}, s.G, options, MPI_COMM_WORLD);
  for (const Vec3& a : local.gravity_acceleration) old.push_back(norm(a));

  auto per_particle = [&](const std::vector<std::uint32_t>& cost) {
    double c = 0;
    for (auto k : cost) c += k;
    double all[2] = {c, static_cast<double>(cost.size())};
    MPI_Allreduce(MPI_IN_PLACE, all, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    return all[0] / all[1];
  };
  double tree_wall = 1e30, tree_cpu = 1e30, tree_interactions = 0;
  for (int r = 0; r < reps; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime(), c0 = process_cpu_seconds();
    gravity::TreeGravityStats st;
    tree_interactions = per_particle(gravity::tree_gravity_mpi(local, h, old, s.G, options, MPI_COMM_WORLD, &st));
    if (rank == 0 && r == 0)
      std::printf("#   plain tree: walk %.4f / sums %.4f CPU s; %.0f multipole, %.0f particle, %.0f softened "
                  "interactions per particle (rank 0)\n",
                  st.walk_seconds, st.evaluation_seconds,
                  static_cast<double>(st.multipole_interactions) / static_cast<double>(local.size()),
                  static_cast<double>(st.particle_interactions) / static_cast<double>(local.size()),
                  static_cast<double>(st.softened_interactions) / static_cast<double>(local.size()));
    tree_wall = std::min(tree_wall, max_over_ranks(MPI_Wtime() - t0));
    tree_cpu = std::min(tree_cpu, max_over_ranks(process_cpu_seconds() - c0));
  }
  if (rank == 0) {
    std::printf("# TreePM, isolated Plummer sphere N = %zu, %d rank(s) x %d thread(s), ErrTolForceAcc 0.005; "
                "seconds per force evaluation (best of %d; max over ranks)\n", n, ranks, omp_get_max_threads(), reps);
    std::printf("%-8s %8s %8s | %8s %8s %8s %8s %8s %8s %6s\n", "PMGRID", "wall", "cpu", "tree", "assign", "reduce",
                "fft", "interp", "setup", "int/p");
    std::printf("%-8s %8.4f %8.4f | %62.0f\n", "tree", tree_wall, tree_cpu, tree_interactions);
  }
  for (int grid : grids) {
    gravity::PmOptions pmo;
    pmo.grid = grid;
    gravity::PmLongRange pm(pmo);
    // kernel setup: the first evaluation (the region is new)
    const double s0 = MPI_Wtime();
    gravity::treepm_gravity_mpi(local, h, old, s.G, options, pm, MPI_COMM_WORLD);
    const double first = max_over_ranks(MPI_Wtime() - s0);
    double best = 1e30, best_cpu = 1e30, best_tree = 0, interactions = 0;
    gravity::PmStats best_stats;
    for (int r = 0; r < reps; ++r) {
      pm.stats = {};
      MPI_Barrier(MPI_COMM_WORLD);
      const double t0 = MPI_Wtime(), c0 = process_cpu_seconds();
      gravity::EssentialTreeStats ex;
      gravity::TreeGravityStats st;
      const auto cost = gravity::treepm_gravity_mpi(local, h, old, s.G, options, pm, MPI_COMM_WORLD, &st, &ex);
      if (rank == 0 && r == 0)
        std::printf("#   PMGRID %d short-range tree: walk %.4f / sums %.4f CPU s; %.0f multipole, %.0f particle, %.0f "
                    "softened interactions per particle (rank 0)\n",
                    grid, st.walk_seconds, st.evaluation_seconds,
                    static_cast<double>(st.multipole_interactions) / static_cast<double>(local.size()),
                    static_cast<double>(st.particle_interactions) / static_cast<double>(local.size()),
                    static_cast<double>(st.softened_interactions) / static_cast<double>(local.size()));
      const double wall = max_over_ranks(MPI_Wtime() - t0), cpu = max_over_ranks(process_cpu_seconds() - c0);
      if (wall < best) {
        best = wall;
        best_cpu = cpu;
        best_tree = max_over_ranks(ex.build_seconds + ex.exchange_seconds + ex.walk_seconds);
        best_stats = pm.stats;
      }
      interactions = per_particle(cost);
    }
    if (rank == 0) {
      std::printf("%-8d %8.4f %8.4f | %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %6.0f  (mesh %d^3 padded to %d^3; first "
                  "call %.4f; r_s %.3g)\n",
                  grid, best, best_cpu, best_tree, best_stats.assign_seconds, best_stats.reduce_seconds,
                  best_stats.fft_seconds, best_stats.interpolate_seconds, first - best, interactions, grid, 2 * grid,
                  first, pm.split().scale);
      std::printf("BENCH {\"bench\": \"treepm\", \"n\": %zu, \"ranks\": %d, \"grid\": %d, \"seconds\": %.4f, "
                  "\"tree_only_seconds\": %.4f, \"fft_seconds\": %.4f, \"short_range_seconds\": %.4f}\n",
                  n, ranks, grid, best, tree_wall, best_stats.fft_seconds, best_tree);
    }
  }
  MPI_Finalize();
  return 0;
}
