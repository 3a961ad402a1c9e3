// One turbulence injection over all ranks (kick_injector.hpp).
#include "turbulence/kick_injector.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "turbulence/injection_cadence.hpp"

namespace gcturb::turbulence {

void KickParams::check() const {
  if (!(energy_per_injection > 0) || !std::isfinite(energy_per_injection))
    throw Error("turbulence: the energy per injection (TurbEnergyIn) must be positive, not " +
                std::to_string(energy_per_injection));
  if (density_factor == DensityFactor::FreeFall && !(gravity_constant > 0))
    throw Error("turbulence: F = sqrt(G rho) (DensityDepenTurb 1) needs a positive G, not " +
                std::to_string(gravity_constant));
}

KickInjector::KickInjector(CubeLibraryView library, const TilingParams& tiling, const KickParams& kick)
    : library_(library), tiling_(tiling, library.cube_count), kick_(kick) {
  kick_.check();
  if (!library_.data || library_.points_per_side < 2) throw Error("turbulence: the cube library is empty");
}

namespace {

// Subtract from u the mass-weighted mean of u over the particles of each cell, over all
// ranks. Only the cells some rank occupies take part: their union is gathered, then one
// reduction of (m, m u) per cell in the union's order.
void remove_cell_means(const std::vector<std::uint32_t>& cell, const std::vector<double>& mass,
                       std::vector<Vec3>& u, MPI_Comm comm) {
  std::vector<std::uint32_t> mine(cell);
  std::sort(mine.begin(), mine.end());
  mine.erase(std::unique(mine.begin(), mine.end()), mine.end());

  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  std::vector<std::uint32_t> all;
  if (ranks == 1) {
    all = mine;
  } else {
    const int count = static_cast<int>(mine.size());
    std::vector<int> counts(ranks), offsets(ranks, 0);
    MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
    for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
    all.resize(static_cast<std::size_t>(offsets[ranks - 1] + counts[ranks - 1]));
    MPI_Allgatherv(mine.data(), count, MPI_UINT32_T, all.data(), counts.data(), offsets.data(), MPI_UINT32_T, comm);
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
  }

  std::vector<double> sums(4 * all.size(), 0.0);  // per cell: m, m u_x, m u_y, m u_z
  std::vector<std::size_t> slot(cell.size());
  for (std::size_t k = 0; k < cell.size(); ++k) {
    slot[k] = static_cast<std::size_t>(std::lower_bound(all.begin(), all.end(), cell[k]) - all.begin());
    double* s = &sums[4 * slot[k]];
    s[0] += mass[k];
    s[1] += mass[k] * u[k].x;
    s[2] += mass[k] * u[k].y;
    s[3] += mass[k] * u[k].z;
  }
  if (ranks > 1) MPI_Allreduce(MPI_IN_PLACE, sums.data(), static_cast<int>(sums.size()), MPI_DOUBLE, MPI_SUM, comm);
  for (std::size_t k = 0; k < cell.size(); ++k) {
    const double* s = &sums[4 * slot[k]];
    if (s[0] > 0) u[k] -= Vec3{s[1], s[2], s[3]} * (1.0 / s[0]);
  }
}

// Neumaier's compensated sum. In the exact mode the injected energy a A^2 + b A is a small
// difference of two large terms when the field happens to oppose the flow (|b| A up to ~1e5
// dE_in on a rotating disk with dE_in = 1e-8 of its kinetic energy), so the rounding of the
// sums shows in the energy injected: measured on bench/turbulence/disk_angular_momentum
// (20k particles, 200 injections), naive sums miss dE_in by up to 1.7e-9, compensated ones
// by 2e-10.
struct CompensatedSum {
  double sum = 0, carry = 0;
  void add(double x) {
    const double t = sum + x;
    carry += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
};

std::string particle_name(const GasParticles& gas, std::size_t i) {
  std::ostringstream s;
  if (i < gas.id.size())
    s << "particle ID " << gas.id[i];
  else
    s << "local gas particle " << i;
  return s.str();
}

}  // namespace

InjectionRecord KickInjector::inject(std::uint64_t injection, const GasParticles& gas, MPI_Comm comm) const {
  const std::size_t n = gas.position.size();
  if (gas.velocity.size() != n || gas.mass.size() != n || gas.density.size() != n)
    throw Error("turbulence: position, velocity, mass and density arrays differ in length");

  InjectionRecord rec;
  rec.injection = injection;
  rec.sign = InjectionCadence::sign_of(injection);
  rec.energy_target = kick_.energy_per_injection;

  // u_i = sign F(rho_i) I(x_i) for the particles in active cells (the sign flips the field).
  const ActiveCells active = tiling_.active_cells(injection);
  auto& index = scratch_.index;
  auto& cell = scratch_.cell;
  auto& mass = scratch_.mass;
  auto& factor = scratch_.factor;
  auto& stencil = scratch_.stencil;
  index.clear();
  cell.clear();
  mass.clear();
  factor.clear();
  stencil.clear();
  std::string bad_density;
  double bad_count = 0;
  const double sign = rec.sign;
  for (std::size_t i = 0; i < n; ++i) {
    const auto at = tiling_.locate(gas.position[i]);
    if (!at || !active.contains(at->cell)) continue;
    const double rho = gas.density[i];
    const bool usable = std::isfinite(rho) && (kick_.density_factor == DensityFactor::One || rho > 0);
    if (!usable) {
      if (bad_count == 0) {
        std::ostringstream s;
        s << "turbulence injection " << injection << ": " << particle_name(gas, i) << " has density " << rho
          << ", which F(rho) of DensityDepenTurb " << static_cast<int>(kick_.density_factor)
          << " cannot use (are the densities computed?)";
        bad_density = s.str();
      }
      ++bad_count;
      continue;
    }
    index.push_back(i);
    cell.push_back(at->cell);
    mass.push_back(gas.mass[i]);
    factor.push_back(sign * density_factor(kick_.density_factor, rho, kick_.gravity_constant));
    stencil.push_back(cube_stencil(library_, tiling_.member(at->cell, injection), at->fx, at->fy, at->fz));
  }
  // The lattice lookups, with the values of a few particles ahead prefetched. At 1e5
  // particles and a 10 x 128^3 library (250 MB) they are memory-latency bound (~6 cache
  // misses per particle: 76 ms per injection in the program against 28 ms with 10 x 32^3).
  constexpr std::size_t ahead = 8;
  auto& u = scratch_.u;
  u.resize(index.size());
  for (std::size_t k = 0; k < index.size(); ++k) {
    if (k + ahead < index.size()) prefetch(stencil[k + ahead]);
    u[k] = interpolate(stencil[k]) * factor[k];
  }

  // Every rank learns of a bad density before anyone enters another collective.
  double bad_total = bad_count;
  MPI_Allreduce(MPI_IN_PLACE, &bad_total, 1, MPI_DOUBLE, MPI_SUM, comm);
  if (bad_total > 0) {
    if (!bad_density.empty()) throw Error(bad_density);
    throw Error("turbulence injection " + std::to_string(injection) + ": " + std::to_string(long(bad_total)) +
                " particle(s) on other ranks have densities F(rho) cannot use");
  }

  if (kick_.remove_cube_mean) remove_cell_means(cell, mass, u, comm);

  // a = 1/2 sum m |u|^2, b = sum m u.v over all ranks (thesis eq. 2.16, unequal masses),
  // each rank's sum compensated and sent with its carry.
  CompensatedSum sum_a, sum_b;
  for (std::size_t k = 0; k < index.size(); ++k) {
    sum_a.add(0.5 * mass[k] * norm2(u[k]));
    sum_b.add(mass[k] * dot(u[k], gas.velocity[index[k]]));
  }
  double reduced[5] = {sum_a.sum, sum_a.carry, sum_b.sum, sum_b.carry, static_cast<double>(index.size())};
  MPI_Allreduce(MPI_IN_PLACE, reduced, 5, MPI_DOUBLE, MPI_SUM, comm);
  const double a = reduced[0] + reduced[1], b = reduced[2] + reduced[3];
  const double kicked_total = reduced[4];

  const AmplitudeSolution solution = kick_.amplitude_mode == AmplitudeMode::Exact
                                         ? solve_exact_amplitude(a, b, kick_.energy_per_injection)
                                         : unbiased_amplitude(a, kick_.energy_per_injection);
  if (!solution.ok) {
    rec.warning = "turbulence injection " + std::to_string(injection) + ": no kick: " + solution.problem;
    return rec;
  }
  rec.amplitude = solution.amplitude;
  rec.applied = true;

  // Apply, measuring what was done from the velocities before and after (the energy
  // compensated like b, for the same reason).
  CompensatedSum energy;
  double sums[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // energy and its carry, momentum (3), angular momentum (3)
  double max_speed2 = 0;
  for (std::size_t k = 0; k < index.size(); ++k) {
    Vec3& v = gas.velocity[index[k]];
    const Vec3 before = v;
    v += u[k] * solution.amplitude;
    const Vec3 dv = v - before;
    // (v1 - v0).(v1 + v0) = |v1|^2 - |v0|^2 without cancelling two large squares.
    energy.add(0.5 * mass[k] * dot(dv, v + before));
    const Vec3 p = dv * mass[k];
    const Vec3 l = cross(gas.position[index[k]], p);
    sums[2] += p.x; sums[3] += p.y; sums[4] += p.z;
    sums[5] += l.x; sums[6] += l.y; sums[7] += l.z;
    max_speed2 = std::max(max_speed2, norm2(dv));
  }
  sums[0] = energy.sum;
  sums[1] = energy.carry;
  MPI_Allreduce(MPI_IN_PLACE, sums, 8, MPI_DOUBLE, MPI_SUM, comm);
  MPI_Allreduce(MPI_IN_PLACE, &max_speed2, 1, MPI_DOUBLE, MPI_MAX, comm);
  rec.energy_injected = sums[0] + sums[1];
  rec.momentum_added = {sums[2], sums[3], sums[4]};
  rec.angular_momentum_added = {sums[5], sums[6], sums[7]};
  rec.max_kick_speed = std::sqrt(max_speed2);
  rec.particles_kicked = static_cast<std::uint64_t>(kicked_total + 0.5);
  return rec;
}

}  // namespace gcturb::turbulence
