// One turbulence injection (thesis eq. 4.4): dv_i = A F(rho_i) I(x_i) for every local gas
// particle in an active cell of the tiling, with A from the amplitude solve over all ranks
// (kick_amplitude.hpp). Particles outside the tiled domain or in inactive cells are not
// touched: their kick is exactly zero, never a stale value from an earlier injection.
//
// The sign of injection j is +1 for even j, -1 for odd j, applied to the field before the
// amplitude is solved (so the exact mode adds exactly dE_in both ways).
//
// Optional bulk-motion removal: before the solve, the mass-weighted mean of
// u_i = F_i I_i over the particles of each cell (over all ranks) is subtracted from u_i, so
// sum m dv vanishes cell by cell (with F = sqrt(G rho) or rho^-1/4 the kicks otherwise carry
// net momentum) and the amplitude couples to the orbital flow only through its shear inside a
// cell. Default off (the thesis method).
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/vec3.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/cube_tiling.hpp"
#include "turbulence/kick_amplitude.hpp"

namespace gcturb::turbulence {

struct KickParams {
  double energy_per_injection = 0;  // dE_in, code energy units (> 0)
  DensityFactor density_factor = DensityFactor::FreeFall;
  double gravity_constant = 0;      // G in code units, for F = sqrt(G rho)
  AmplitudeMode amplitude_mode = AmplitudeMode::Exact;
  bool remove_cube_mean = false;
  // Sums over ranks exact (RankCountInvariant 1): a, b and the cube means are then the same
  // bits on any rank count; the measured energy and momenta of the record stay plain sums.
  bool exact_sums = false;
  void check() const;  // throws gcturb::Error
};

// The local gas particles, as arrays over [0, n_gas) of the particle store.
struct GasParticles {
  std::span<const Vec3> position;
  std::span<Vec3> velocity;
  std::span<const double> mass;
  std::span<const double> density;
  std::span<const std::uint64_t> id;  // may be empty; names particles in error messages
};

// What one injection did, summed over all ranks (identical on every rank): one line of the
// turbulence log (OutTestTurbFile).
struct InjectionRecord {
  std::uint64_t injection = 0;
  int sign = +1;
  double amplitude = 0;        // |A|; the kick is sign * amplitude * F I
  double energy_target = 0;    // dE_in
  double energy_injected = 0;  // 1/2 sum m (|v_after|^2 - |v_before|^2), from the velocities
  std::uint64_t particles_kicked = 0;
  Vec3 momentum_added;          // sum m dv
  Vec3 angular_momentum_added;  // sum m x cross dv (about the origin)
  double max_kick_speed = 0;    // max |dv|
  bool applied = false;         // false: no kick at all (see warning)
  std::string warning;          // why not, for the log; empty when applied
};

class KickInjector {
 public:
  KickInjector(CubeLibraryView library, const TilingParams& tiling, const KickParams& kick);

  // Injection number `injection` (its cells, active set and sign follow from the index).
  // Collective over comm. Throws gcturb::Error (on every rank) if a particle to be kicked
  // has a density F cannot use (not finite, or <= 0 with F != 1).
  InjectionRecord inject(std::uint64_t injection, const GasParticles& gas, MPI_Comm comm) const;

  const CubeTiling& tiling() const { return tiling_; }
  const KickParams& params() const { return kick_; }
  CubeLibraryView library() const { return library_; }

 private:
  CubeLibraryView library_;
  CubeTiling tiling_;
  KickParams kick_;
  // Work arrays, kept between injections: allocating ~10 MB anew at each injection at 1e5
  // particles costs page faults comparable to the kick itself (bench/turbulence/
  // bench_injection: first injections 24 ms CPU, later ones 10 ms).
  struct Pending {  // a particle whose lattice values are to be interpolated
    CubeStencil stencil;
    double factor = 0;  // sign F(rho)
    std::size_t particle = 0;
    std::uint32_t cell = 0;
  };
  struct alignas(64) Scratch {  // one per thread (the first also holds the joined result)
    std::vector<std::size_t> index;   // the local particles kicked, in increasing order
    std::vector<std::uint32_t> cell;  // their cells (for the cube mean removal only)
    std::vector<Vec3> u;              // their sign F(rho) I(x), then minus the cell mean
    std::array<Pending, 256> block;   // one block's stencils (20 kB: in L1)
    std::array<std::uint64_t, 1024> members;  // MemberCache's slots (kick_injector.cpp; its type checks the size)
    std::string bad_density;          // the first particle whose density F(rho) cannot use
    double bad_count = 0;
  };
  mutable std::vector<Scratch> scratch_;
};

}  // namespace gcturb::turbulence
