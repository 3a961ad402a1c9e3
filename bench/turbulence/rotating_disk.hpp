// The rotating-disk experiment, shared by
// bench/turbulence/disk_angular_momentum.cpp (the table and the cumulative curves) and
// tests/unit/test_turbulence_disk.cpp (the unbiased mode's mean dL_z is consistent with zero).
// It calls KickInjector::inject, the code CubeKicks::drive runs in the time loop; only the
// kicks change v, positions stay fixed (every other force off).
//
// Disk: particles on circular orbits at v_c = 100 km/s, uniform surface density between
// R = 30 and 200 pc, Gaussian thickness sigma_z = 10 pc, masses varying by a factor 3 (total
// 1e7 Msun); 8-pc cubes tiled 64^3 (the CMZ tiling); dE_in = 1e-8 of the disk's kinetic
// energy per injection. Units pc, km/s, Msun.
#pragma once

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "turbulence/cube_library.hpp"
#include "turbulence/kick_injector.hpp"
#include "turbulence/philox.hpp"

namespace gcturb::turbulence::disk_experiment {


inline double u01(std::uint64_t i, std::uint32_t k) {
  const auto w = philox4x32_10({k, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i >> 32), 3}, {4, 4});
  return static_cast<double>(CounterRandom::bits64(w) >> 11) * 0x1.0p-53;
}

constexpr double kG = 4.30091e-3;  // pc (km/s)^2 / Msun
constexpr double kRin = 30, kRout = 200, kSigmaZ = 10, kVc = 100, kMass = 1e7;

struct Disk {
  std::vector<Vec3> x, v;
  std::vector<double> m, rho;
  double kinetic = 0, lz = 0, mass = 0;
};

inline Disk make_disk(std::size_t n) {
  Disk d;
  std::vector<double> weight(n);
  double wsum = 0;
  for (std::size_t i = 0; i < n; ++i) wsum += weight[i] = 0.5 + u01(i, 9);  // masses 0.5 .. 1.5 (x3)
  const double sigma = kMass / (std::numbers::pi * (kRout * kRout - kRin * kRin));
  for (std::size_t i = 0; i < n; ++i) {
    const double R = std::sqrt(kRin * kRin + (kRout * kRout - kRin * kRin) * u01(i, 0));
    const double phi = 2 * std::numbers::pi * u01(i, 1);
    // Gaussian z by Box-Muller.
    const double z = kSigmaZ * std::sqrt(-2 * std::log(1 - u01(i, 2))) * std::cos(2 * std::numbers::pi * u01(i, 3));
    d.x.push_back({R * std::cos(phi), R * std::sin(phi), z});
    d.v.push_back({-kVc * std::sin(phi), kVc * std::cos(phi), 0});
    d.m.push_back(kMass * weight[i] / wsum);
    d.rho.push_back(sigma / (std::sqrt(2 * std::numbers::pi) * kSigmaZ) * std::exp(-z * z / (2 * kSigmaZ * kSigmaZ)));
    d.kinetic += 0.5 * d.m.back() * kVc * kVc;
    d.lz += d.m.back() * R * kVc;
    d.mass += d.m.back();
  }
  return d;
}

// Particles per occupied cell of the 64^3 x 8 pc tiling.
inline double particles_per_cube(const Disk& d) {
  const CubeTiling tiling(TilingParams{}, 1);
  std::vector<std::uint32_t> cells;
  for (const Vec3& x : d.x)
    if (const auto at = tiling.locate(x)) cells.push_back(at->cell);
  std::sort(cells.begin(), cells.end());
  const auto occupied = std::unique(cells.begin(), cells.end()) - cells.begin();
  return static_cast<double>(d.x.size()) / static_cast<double>(occupied);
}

struct Result {
  double mean = 0, standard_error = 0, cumulative_over_lz = 0, energy_ratio = 0, energy_ratio_sd = 0;
  double max_kick_ratio = 0, max_energy_error = 0;  // max |E / dE_in - 1|
  double momentum = 0;  // |sum over injections of sum m dv| / (M v_nominal)
  std::vector<double> cumulative;
};

inline Result run(const CubeLibrary& library, std::size_t n, AmplitudeMode mode, bool remove_mean, DensityFactor f,
           int injections) {
  Disk disk = make_disk(n);
  TilingParams tiling;  // 64^3 x 8 pc
  tiling.seed = 314159;
  KickParams kick;
  kick.energy_per_injection = 1e-8 * disk.kinetic;
  kick.density_factor = f;
  kick.gravity_constant = kG;
  kick.amplitude_mode = mode;
  kick.remove_cube_mean = remove_mean;
  const KickInjector injector(library.view(), tiling, kick);
  const double v_nominal = std::sqrt(2 * kick.energy_per_injection / disk.mass);
  Result r;
  double s = 0, s2 = 0, energy = 0, energy2 = 0, cum = 0;
  Vec3 p;
  for (int j = 0; j < injections; ++j) {
    const InjectionRecord rec =
        injector.inject(static_cast<std::uint64_t>(j), {disk.x, disk.v, disk.m, disk.rho, {}}, MPI_COMM_WORLD);
    const double dl = rec.angular_momentum_added.z;
    s += dl;
    s2 += dl * dl;
    cum += dl;
    p += rec.momentum_added;
    r.cumulative.push_back(cum / disk.lz);
    const double excess = rec.energy_injected / kick.energy_per_injection - 1;  // about 1, to keep digits
    energy += excess;
    energy2 += excess * excess;
    r.max_energy_error = std::max(r.max_energy_error, std::abs(excess));
    r.max_kick_ratio = std::max(r.max_kick_ratio, rec.max_kick_speed / v_nominal);
  }
  const double k = injections;
  r.mean = s / k;
  r.standard_error = std::sqrt((s2 / k - r.mean * r.mean) / (k - 1));
  r.cumulative_over_lz = cum / disk.lz;
  r.energy_ratio = 1 + energy / k;
  r.energy_ratio_sd = std::sqrt(std::max(0.0, energy2 / k - (energy / k) * (energy / k)));
  r.momentum = norm(p) / (disk.mass * v_nominal);
  return r;
}


}  // namespace gcturb::turbulence::disk_experiment
