// Benchmark: the time of one turbulence injection (the thesis fork
// spends ~0.2 s per injection whatever N; gcturb must cost < 5% of a step at 1e5 particles).
//   mpirun -np R build/generic/bench/turbulence/bench_injection [library.hdf5] [N ...]
// CMZ-like set-up (thesis §2.3-2.4): 64^3 cubes of 8 pc (code units pc, km/s, Msun), N gas
// particles in 100 clouds of 4 pc radius in a 30-200 pc annulus on 100 km/s circular orbits,
// F = sqrt(G rho), dE_in = 1e47 erg. Without a library file a 10 x 128^3 library is generated.
// Prints a table and one "BENCH" line per case.
#include <mpi.h>

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "bench/common/timing.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/kick_injector.hpp"
#include "turbulence/philox.hpp"
#include "turbulence/shared_cube_library.hpp"

using namespace gcturb;
using namespace gcturb::turbulence;

namespace {

using bench::process_cpu_seconds;
using bench::seconds_since;

long minor_faults() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return r.ru_minflt;
}

double u01(std::uint64_t i, std::uint32_t k) {
  const auto w = philox4x32_10({k, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i >> 32), 5}, {1, 2});
  return static_cast<double>(CounterRandom::bits64(w) >> 11) * 0x1.0p-53;
}

struct Gas {
  std::vector<Vec3> x, v;
  std::vector<double> m, rho;
};

// The local share (i % ranks == rank) of N particles in 100 clouds.
Gas clouds(std::size_t n, int rank, int ranks) {
  Gas g;
  const double r_cloud = 4, v_c = 100;
  for (std::size_t i = static_cast<std::size_t>(rank); i < n; i += static_cast<std::size_t>(ranks)) {
    const std::uint64_t c = i * 100 / n;  // cloud by cloud, as ICs (and roughly a Peano-Hilbert order) store them
    const double rc = std::sqrt(30 * 30 + (200 * 200 - 30 * 30) * u01(c, 0)), phic = 2 * std::numbers::pi * u01(c, 1);
    const Vec3 centre{rc * std::cos(phic), rc * std::sin(phic), 30 * (u01(c, 2) - 0.5)};
    // Uniform in the cloud's sphere.
    const double r = r_cloud * std::cbrt(u01(i, 3)), mu = 2 * u01(i, 4) - 1, ph = 2 * std::numbers::pi * u01(i, 5);
    const double s = std::sqrt(1 - mu * mu);
    const Vec3 x = centre + Vec3{r * s * std::cos(ph), r * s * std::sin(ph), r * mu};
    const double R = std::hypot(x.x, x.y);
    g.x.push_back(x);
    g.v.push_back({-v_c * x.y / R, v_c * x.x / R, 0});
    g.m.push_back(30.0);
    g.rho.push_back(30.0 * static_cast<double>(n / 100) / (4.0 / 3.0 * std::numbers::pi * r_cloud * r_cloud * r_cloud));
  }
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  {
    std::unique_ptr<SharedCubeLibrary> library;
    const std::string file = argc > 1 ? argv[1] : "";
    if (!file.empty() && file != "generate") {
      library = std::make_unique<SharedCubeLibrary>(MPI_COMM_WORLD, file);
    } else {
      library = std::make_unique<SharedCubeLibrary>(MPI_COMM_WORLD, CubeLibraryParams{}, 2);
    }
    std::vector<std::size_t> sizes;
    for (int a = 2; a < argc; ++a) sizes.push_back(static_cast<std::size_t>(std::atol(argv[a])));
    if (sizes.empty()) sizes = {20000, 100000};

    // pc, km/s, Msun: G = 4.3009e-3 pc (km/s)^2 / Msun; 1e47 erg = 1e47 / (1.98841e33 * 1e10).
    TilingParams tiling;  // 64^3 x 8 pc (the thesis text)
    tiling.seed = 11;
    KickParams kick;
    kick.energy_per_injection = 1e47 / (1.98841e33 * 1e10);
    kick.density_factor = DensityFactor::FreeFall;
    kick.gravity_constant = 4.30091e-3;
    if (rank == 0)
      std::printf("one injection, %d rank(s), library %d x %d^3, tiling 64^3 x 8 pc, F = sqrt(G rho), exact mode\n",
                  ranks, library->params().cube_count, library->params().points_per_side);
    for (bool remove_mean : {false, true}) {
      kick.remove_cube_mean = remove_mean;
      const KickInjector injector(library->view(), tiling, kick);
      for (std::size_t n : sizes) {
        Gas g = clouds(n, rank, ranks);
        const GasParticles view{g.x, g.v, g.m, g.rho, {}};
        const int repeats = 20;
        // The first injection of a case (cold caches and TLB for the cubes it touches) is timed
        // apart from the steady state.
        MPI_Barrier(MPI_COMM_WORLD);
        const double c_first = process_cpu_seconds();
        const long f0 = minor_faults();
        for (int j = 0; j < 5; ++j) injector.inject(1000 + static_cast<std::uint64_t>(j), view, MPI_COMM_WORLD);
        const double first = (process_cpu_seconds() - c_first) / 5;
        const long first_faults = minor_faults() - f0;
        MPI_Barrier(MPI_COMM_WORLD);
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = process_cpu_seconds();
        InjectionRecord rec;
        for (int j = 1; j <= repeats; ++j) rec = injector.inject(static_cast<std::uint64_t>(j), view, MPI_COMM_WORLD);
        const double per = seconds_since(t0) / repeats;
        const double cpu = (process_cpu_seconds() - c0) / repeats;
        if (rank == 0) {
          std::printf("  N = %7zu  mean removal %-3s  %8.2f ms wall, %8.2f ms CPU (rank 0) per injection, "
                      "first five %.2f ms CPU each (%ld page faults)  (%llu kicked, dE/dE_in - 1 = %.1e)\n",
                      n, remove_mean ? "on" : "off", 1e3 * per, 1e3 * cpu, 1e3 * first, first_faults,
                      static_cast<unsigned long long>(rec.particles_kicked),
                      rec.energy_injected / kick.energy_per_injection - 1);
          std::printf("BENCH injection N=%zu ranks=%d mean_removal=%d ms_wall=%.3f ms_cpu=%.3f ms_cpu_first=%.3f\n", n,
                      ranks, remove_mean ? 1 : 0, 1e3 * per, 1e3 * cpu, 1e3 * first);
        }
      }
    }
  }
  MPI_Finalize();
  return 0;
}
