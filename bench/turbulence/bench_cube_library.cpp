// Benchmark: generating, writing and loading the cube library (the target:
// 10 x 128^3 generated in under a minute on 2 cores, loaded in under 5 s).
//   mpirun -np R build/generic/bench/turbulence/bench_cube_library [points] [cubes] [threads] [file]
// Rank 0 generates (threads) and writes; then every rank loads the file into the node-shared
// window; then the ranks generate the library into the window as gcturb does at start-up.
// Prints a table and one machine-readable line starting with "BENCH".
#include <mpi.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "bench/common/timing.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/cube_library_file.hpp"
#include "turbulence/shared_cube_library.hpp"

using namespace gcturb::turbulence;

using gcturb::bench::seconds_since;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  CubeLibraryParams p;
  p.points_per_side = argc > 1 ? std::atoi(argv[1]) : 128;
  p.cube_count = argc > 2 ? std::atoi(argv[2]) : 10;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 2;
  const std::string file = argc > 4 ? argv[4] : "/tmp/gcturb_bench_cubes.hdf5";

  double t_generate = 0, t_write = 0, t_read = 0;
  if (rank == 0) {
    auto t0 = std::chrono::steady_clock::now();
    const CubeLibrary lib = generate_cube_library(p, threads);
    t_generate = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    write_cube_library(file, lib);
    t_write = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    const CubeLibrary back = read_cube_library(file);
    t_read = seconds_since(t0);
    if (back.values != lib.values) std::fprintf(stderr, "bench_cube_library: read-back differs!\n");
  }
  MPI_Barrier(MPI_COMM_WORLD);
  auto t0 = std::chrono::steady_clock::now();
  double t_shared = 0;
  int on_node = 0;
  {
    const SharedCubeLibrary shared(MPI_COMM_WORLD, file);
    MPI_Barrier(MPI_COMM_WORLD);
    t_shared = seconds_since(t0);
    on_node = shared.ranks_on_node();
  }
  // Start-up generation straight into the shared window, the node's ranks sharing the cubes.
  MPI_Barrier(MPI_COMM_WORLD);
  t0 = std::chrono::steady_clock::now();
  double t_shared_generate = 0;
  {
    const SharedCubeLibrary shared(MPI_COMM_WORLD, p, ranks > 1 ? 1 : threads);
    MPI_Barrier(MPI_COMM_WORLD);
    t_shared_generate = seconds_since(t0);
  }
  if (rank == 0) {
    const double mb = p.float_count() * 4.0 / 1e6;
    std::printf("cube library %d x %d^3 x 3 float32 = %.1f MB, %d generation thread(s), %d rank(s) (%d on node)\n",
                p.cube_count, p.points_per_side, mb, threads, ranks, on_node);
    std::printf("  generate           %8.2f s\n", t_generate);
    std::printf("  write HDF5         %8.2f s\n", t_write);
    std::printf("  read HDF5 (1 rank) %8.2f s\n", t_read);
    std::printf("  load shared window %8.2f s (read by rank 0, one copy per node)\n", t_shared);
    std::printf("  generate into the shared window at start-up %8.2f s (%d rank(s) x %d thread(s))\n",
                t_shared_generate, ranks, ranks > 1 ? 1 : threads);
    std::printf("BENCH cube_library points=%d cubes=%d threads=%d ranks=%d generate_s=%.3f write_s=%.3f read_s=%.3f "
                "shared_load_s=%.3f shared_generate_s=%.3f MB=%.1f\n",
                p.points_per_side, p.cube_count, threads, ranks, t_generate, t_write, t_read, t_shared,
                t_shared_generate, mb);
  }
  MPI_Finalize();
  return 0;
}
