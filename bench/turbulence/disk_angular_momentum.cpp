// Experiment: the angular momentum that turbulence kicks add to a
// rotating disk, with every other force off, for the exact and the unbiased amplitude modes,
// with and without per-cube mean removal. Only the kicks change v; positions stay fixed.
//
//   build/generic/bench/turbulence/disk_angular_momentum [injections] [csv-file]
//
// The disk, the tiling and the injections: rotating_disk.hpp (the injector the time loop
// uses); here a library of 10 cubes of 64^3 with E(k) ~ k^-4, 2 <= k <= 128.
//
// For each mode: the mean of dL_z per injection (from dv alone: sum m x cross dv), its
// standard error over injections, the mean in units of the standard error, the cumulative
// dL_z relative to the disk's L_z, the mean energy injected relative to dE_in, and the
// largest kick relative to the nominal speed sqrt(2 dE_in / M), the net momentum added. The
// cumulative curves (20000 particles, F = 1) go to the CSV file if one is named. ~40 s.
#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "bench/turbulence/rotating_disk.hpp"

using namespace gcturb;
using namespace gcturb::turbulence;
using namespace gcturb::turbulence::disk_experiment;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  const int injections = argc > 1 ? std::atoi(argv[1]) : 200;
  const std::string csv = argc > 2 ? argv[2] : "";
  CubeLibraryParams lp;
  lp.points_per_side = 64;
  lp.seed = 2718;
  const CubeLibrary library = generate_cube_library(lp, 2);

  struct Case {
    const char* name;
    AmplitudeMode mode;
    bool remove_mean;
  };
  const Case cases[] = {{"exact", AmplitudeMode::Exact, false},
                        {"exact + mean removal", AmplitudeMode::Exact, true},
                        {"unbiased", AmplitudeMode::Unbiased, false},
                        {"unbiased + mean removal", AmplitudeMode::Unbiased, true}};
  std::vector<Result> curves;
  // F = 1 at three particle numbers (the scaling with particles per cube), F = sqrt(G rho) at one.
  const std::pair<DensityFactor, std::size_t> sweep[] = {{DensityFactor::One, 5000},
                                                          {DensityFactor::One, 20000},
                                                          {DensityFactor::One, 80000},
                                                          {DensityFactor::FreeFall, 20000}};
  for (const auto& [f, n] : sweep) {
    {
      const Disk probe = make_disk(n);
      std::printf("\n%zu particles (%.1f per occupied 8-pc cube), F = %s, %d injections, dE_in = 1e-8 KE; "
                  "L_z = %.4e Msun pc km/s\n",
                  n, particles_per_cube(probe), f == DensityFactor::One ? "1" : "sqrt(G rho)", injections, probe.lz);
      std::printf("  %-24s %12s %12s %9s %14s %10s %10s %12s %10s %10s\n", "mode", "<dLz>/inj", "std.err",
                  "<dLz>/se", "sum dLz / Lz", "<E/dE_in>", "sd(E/dE)", "max|E/dE-1|", "max|dv|/v0", "|P|/Mv0");
      for (const Case& c : cases) {
        Result r = run(library, n, c.mode, c.remove_mean, f, injections);
        std::printf("  %-24s %12.4e %12.4e %9.2f %14.4e %10.4f %10.3g %12.2e %10.1f %10.3f\n", c.name, r.mean,
                    r.standard_error, r.mean / r.standard_error, r.cumulative_over_lz, r.energy_ratio,
                    r.energy_ratio_sd, r.max_energy_error, r.max_kick_ratio, r.momentum);
        std::printf("BENCH disk_angular_momentum N=%zu F=%d mode=%s mean_removal=%d injections=%d mean_dLz=%.6e "
                    "se_dLz=%.6e t=%.3f cum_over_Lz=%.6e energy_ratio=%.9f max_kick_ratio=%.3f\n",
                    n, static_cast<int>(f), to_string(c.mode), c.remove_mean ? 1 : 0, injections, r.mean,
                    r.standard_error, r.mean / r.standard_error, r.cumulative_over_lz, r.energy_ratio,
                    r.max_kick_ratio);
        if (n == 20000 && f == DensityFactor::One) curves.push_back(std::move(r));
      }
    }
  }
  if (!csv.empty()) {
    std::FILE* out = std::fopen(csv.c_str(), "w");
    if (out) {
      std::fprintf(out, "# cumulative dL_z / L_z, 20000 particles, F = 1\n");
      std::fprintf(out, "injection,exact,exact_mean_removal,unbiased,unbiased_mean_removal\n");
      for (int j = 0; j < injections; ++j)
        std::fprintf(out, "%d,%.8e,%.8e,%.8e,%.8e\n", j + 1, curves[0].cumulative[j], curves[1].cumulative[j],
                     curves[2].cumulative[j], curves[3].cumulative[j]);
      std::fclose(out);
      std::printf("\ncumulative curves: %s\n", csv.c_str());
    }
  }
  MPI_Finalize();
  return 0;
}
