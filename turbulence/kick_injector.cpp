// One turbulence injection over all ranks (kick_injector.hpp).
#include "turbulence/kick_injector.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "domain/exact_sum.hpp"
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

// Direct-mapped caches keyed by cell (MemberCache, remove_cell_means): 1024 slots, indexed by
// a multiplicative (Fibonacci) hash, since the low bits of neighbouring cells' indices
// repeat every N_y N_z cells along x.
constexpr std::size_t kCellCacheSlots = 1024;
inline std::size_t cell_cache_slot(std::uint32_t cell) { return (cell * 2654435769u) >> 22; }

// The library member of each cell at one injection (CubeTiling::member, a Philox draw:
// ~1 ms per 1e5 particles if drawn for every particle), in a direct-mapped cache.
class MemberCache {
 public:
  using Slots = std::array<std::uint64_t, kCellCacheSlots>;  // (cell << 32) | member; all ones: empty
  MemberCache(const CubeTiling& tiling, std::uint64_t injection, Slots& slots)
      : tiling_(tiling), injection_(injection), slots_(slots) {
    slots_.fill(~std::uint64_t{0});  // cell 2^32 - 1 does not exist (CubeTiling)
  }
  int operator()(std::uint32_t cell) {
    std::uint64_t& slot = slots_[cell_cache_slot(cell)];
    if (static_cast<std::uint32_t>(slot >> 32) != cell)
      slot = (std::uint64_t{cell} << 32) | static_cast<std::uint32_t>(tiling_.member(cell, injection_));
    return static_cast<int>(static_cast<std::uint32_t>(slot));
  }

 private:
  const CubeTiling& tiling_;
  std::uint64_t injection_;
  Slots& slots_;
};

// Subtract from u the mass-weighted mean of u over the particles of each cell, over all
// ranks; u[k] belongs to local particle index[k], in cell cell[k]. Only the cells some rank
// occupies take part: their union is gathered, then one reduction of (m, m u) per cell in the
// union's order. Neighbouring particles share cells, so a direct-mapped cache of recent
// cells drops most repeats before the sort and answers most slot lookups (sorting all 1e5
// cells and a binary search per particle cost as much as the kick itself).
// Per cell the exact sums of (m, m u_x, m u_y, m u_z) over all ranks, in place of the plain
// ones in `sums` (4 per cell of the union, this rank's terms given by slot/index/u). Each
// term is rounded to a fixed point of 2^-100 of the largest term of its kind over all ranks
// (so to far below double precision of any cell whose sum is not itself at round-off of the
// largest) and the integers added exactly, in three 42-bit chunks so that one MPI_SUM of
// int64 adds them on any number of ranks.
__extension__ using Int128 = __int128;  // GCC and Clang: exact sums of up to 2^26 terms below 2^100

void exact_cell_sums(const std::vector<std::size_t>& index, const std::vector<std::uint32_t>& slot,
                     std::span<const double> mass, const std::vector<Vec3>& u, std::vector<double>& sums,
                     MPI_Comm comm) {
  const std::size_t cells = sums.size() / 4;
  const auto term = [&](std::size_t k, int kind) {
    const double m = mass[index[k]];
    return kind == 0 ? m : m * u[k][kind - 1];
  };
  std::array<double, 4> largest{};
  for (std::size_t k = 0; k < index.size(); ++k)
    for (int kind = 0; kind < 4; ++kind) largest[kind] = std::max(largest[kind], std::abs(term(k, kind)));
  MPI_Allreduce(MPI_IN_PLACE, largest.data(), 4, MPI_DOUBLE, MPI_MAX, comm);
  std::array<int, 4> shift{};  // term x 2^shift: an integer below 2^100 in magnitude
  for (int kind = 0; kind < 4; ++kind) shift[kind] = largest[kind] > 0 ? 100 - (std::ilogb(largest[kind]) + 1) : 0;
  std::vector<Int128> total(4 * cells, 0);
  for (std::size_t k = 0; k < index.size(); ++k)
    for (int kind = 0; kind < 4; ++kind)
      total[4 * std::size_t{slot[k]} + static_cast<std::size_t>(kind)] +=
          static_cast<Int128>(std::nearbyint(std::ldexp(term(k, kind), shift[kind])));
  constexpr int kChunk = 42;
  constexpr std::int64_t kMask = (std::int64_t{1} << kChunk) - 1;
  std::vector<std::int64_t> chunks(3 * total.size());
  for (std::size_t j = 0; j < total.size(); ++j) {
    const Int128 v = total[j];  // |v| < 2^126: the chunks of its two's complement, the top one signed
    chunks[3 * j] = static_cast<std::int64_t>(v & kMask);
    chunks[3 * j + 1] = static_cast<std::int64_t>((v >> kChunk) & kMask);
    chunks[3 * j + 2] = static_cast<std::int64_t>(v >> (2 * kChunk));
  }
  MPI_Allreduce(MPI_IN_PLACE, chunks.data(), static_cast<int>(chunks.size()), MPI_INT64_T, MPI_SUM, comm);
  for (std::size_t j = 0; j < total.size(); ++j) {
    const Int128 v = static_cast<Int128>(chunks[3 * j]) + (static_cast<Int128>(chunks[3 * j + 1]) << kChunk) +
                       (static_cast<Int128>(chunks[3 * j + 2]) << (2 * kChunk));
    sums[j] = std::ldexp(static_cast<double>(v), -shift[j % 4]);
  }
}

void remove_cell_means(const std::vector<std::size_t>& index, const std::vector<std::uint32_t>& cell,
                       std::span<const double> mass, std::vector<Vec3>& u, MPI_Comm comm, bool exact) {
  constexpr std::uint32_t empty = ~std::uint32_t{0};  // no cell has this index (CubeTiling)
  std::array<std::uint32_t, kCellCacheSlots> seen;
  seen.fill(empty);
  std::vector<std::uint32_t> mine;
  for (const std::uint32_t c : cell) {
    std::uint32_t& s = seen[cell_cache_slot(c)];
    if (s != c) {
      s = c;
      mine.push_back(c);
    }
  }
  std::sort(mine.begin(), mine.end());
  mine.erase(std::unique(mine.begin(), mine.end()), mine.end());

  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  std::vector<std::uint32_t> all;
  if (ranks == 1) {
    all = std::move(mine);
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

  // Per particle its cell's place in `all`, through the cache (cell, place).
  std::array<std::pair<std::uint32_t, std::uint32_t>, kCellCacheSlots> places;
  places.fill({empty, 0});
  std::vector<std::uint32_t> slot(cell.size());
  std::vector<double> sums(4 * all.size(), 0.0);  // per cell: m, m u_x, m u_y, m u_z
  for (std::size_t k = 0; k < cell.size(); ++k) {
    auto& p = places[cell_cache_slot(cell[k])];
    if (p.first != cell[k])
      p = {cell[k], static_cast<std::uint32_t>(std::lower_bound(all.begin(), all.end(), cell[k]) - all.begin())};
    slot[k] = p.second;
    double* s = &sums[4 * std::size_t{p.second}];
    const double m = mass[index[k]];
    s[0] += m;
    s[1] += m * u[k].x;
    s[2] += m * u[k].y;
    s[3] += m * u[k].z;
  }
  if (exact)
    exact_cell_sums(index, slot, mass, u, sums, comm);
  else if (ranks > 1)
    MPI_Allreduce(MPI_IN_PLACE, sums.data(), static_cast<int>(sums.size()), MPI_DOUBLE, MPI_SUM, comm);
  for (std::size_t k = 0; k < cell.size(); ++k) {
    const double* s = &sums[4 * std::size_t{slot[k]}];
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

  // u_i = sign F(rho_i) I(x_i) for the particles in active cells (the sign flips the field;
  // in the thesis mode the field keeps +1 and the sign goes on the root), block by block. The lattice lookups are memory-latency bound (a 10 x 128^3 library is
  // 250 MB and a particle's eight lattice points lie on ~5 cache lines), so a block's
  // stencils are built first (positions, cells and densities only), then interpolated with
  // the lattice values of the particle `ahead` prefetched, in a tight loop whose iterations
  // the core overlaps; the block's stencils stay in L1 (those of all particles were 6.4 MB at
  // 1e5). Prefetching as each stencil is built was slower (14 against 9 ms at 1e5 particles):
  // the construction then stalls on the full miss queue. A cell's library member is drawn
  // once per injection (MemberCache).
  const ActiveCells active = tiling_.active_cells(injection);
  const double sign = kick_.amplitude_mode == AmplitudeMode::Thesis ? 1.0 : rec.sign;
  // OpenMP's threads take contiguous ranges of the particles, each with its own
  // block and member cache, and their kicked particles are joined in range order: the same u
  // in the same order as one thread gives, and the sums below run over them in that order.
  const int threads = std::max(1, std::min(omp_get_max_threads(), static_cast<int>(n / 4096) + 1));
  if (scratch_.size() < static_cast<std::size_t>(threads)) scratch_.resize(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    Scratch& own = scratch_[static_cast<std::size_t>(t)];
    own.index.clear();
    own.cell.clear();
    own.u.clear();
    own.bad_density.clear();
    own.bad_count = 0;
    auto& block = own.block;
    MemberCache members(tiling_, injection, own.members);
    const std::size_t begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads);
    const std::size_t end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads);
    for (std::size_t first = begin; first < end; first += block.size()) {
      const std::size_t last = std::min(end, first + block.size());
      std::size_t queued = 0;
      for (std::size_t i = first; i < last; ++i) {
        const auto at = tiling_.locate(gas.position[i]);
        if (!at || !active.contains(at->cell)) continue;
        const double rho = gas.density[i];
        const bool usable = std::isfinite(rho) && (kick_.density_factor == DensityFactor::One || rho > 0);
        if (!usable) {
          if (own.bad_count == 0) {
            std::ostringstream s;
            s << "turbulence injection " << injection << ": " << particle_name(gas, i) << " has density " << rho
              << ", which F(rho) of DensityDepenTurb " << static_cast<int>(kick_.density_factor)
              << " cannot use (are the densities computed?)";
            own.bad_density = s.str();
          }
          ++own.bad_count;
          continue;
        }
        Pending& p = block[queued++];
        p.stencil = cube_stencil(library_, members(at->cell), at->fx, at->fy, at->fz);
        p.factor = sign * density_factor(kick_.density_factor, rho, kick_.gravity_constant);
        p.particle = i;
        p.cell = at->cell;
      }
      constexpr std::size_t ahead = 8;
      for (std::size_t k = 0; k < std::min(ahead, queued); ++k) prefetch(block[k].stencil);
      for (std::size_t k = 0; k < queued; ++k) {
        if (k + ahead < queued) prefetch(block[k + ahead].stencil);
        const Pending& p = block[k];
        own.u.push_back(interpolate(p.stencil) * p.factor);
        own.index.push_back(p.particle);
        if (kick_.remove_cube_mean) own.cell.push_back(p.cell);
      }
    }
  }
  Scratch& joined = scratch_[0];
  std::vector<std::size_t>& index = joined.index;
  std::vector<std::uint32_t>& cell = joined.cell;
  std::vector<Vec3>& u = joined.u;
  std::string bad_density = joined.bad_density;
  double bad_count = joined.bad_count;
  for (std::size_t t = 1; t < static_cast<std::size_t>(threads); ++t) {
    const Scratch& other = scratch_[t];
    index.insert(index.end(), other.index.begin(), other.index.end());
    cell.insert(cell.end(), other.cell.begin(), other.cell.end());
    u.insert(u.end(), other.u.begin(), other.u.end());
    if (bad_count == 0) bad_density = other.bad_density;
    bad_count += other.bad_count;
  }

  // a = 1/2 sum m |u|^2, b = sum m u.v over all ranks (thesis eq. 2.16, unequal masses),
  // each rank's sum compensated and sent with its carry, in the particles' order (after the
  // cell means are removed, if they are).
  // (exact_sums: exact, so the same on any rank count.)
  CompensatedSum sum_a, sum_b;
  std::array<domain::ExactSum, 2> exact_ab;
  if (kick_.remove_cube_mean) remove_cell_means(index, cell, gas.mass, u, comm, kick_.exact_sums);
  for (std::size_t k = 0; k < index.size(); ++k) {
    const std::size_t i = index[k];
    const double ai = 0.5 * gas.mass[i] * norm2(u[k]), bi = gas.mass[i] * dot(u[k], gas.velocity[i]);
    if (kick_.exact_sums) {
      exact_ab[0].add(ai);
      exact_ab[1].add(bi);
    } else {
      sum_a.add(ai);
      sum_b.add(bi);
    }
  }

  // One reduction: the sums, the count kicked and the count of unusable densities (so every
  // rank learns of a bad density here, and all throw together).
  double reduced[6] = {sum_a.sum, sum_a.carry, sum_b.sum, sum_b.carry, static_cast<double>(index.size()), bad_count};
  MPI_Allreduce(MPI_IN_PLACE, reduced, 6, MPI_DOUBLE, MPI_SUM, comm);
  if (reduced[5] > 0) {
    if (!bad_density.empty()) throw Error(bad_density);
    throw Error("turbulence injection " + std::to_string(injection) + ": " + std::to_string(long(reduced[5])) +
                " particle(s) on other ranks have densities F(rho) cannot use");
  }
  double a = reduced[0] + reduced[1], b = reduced[2] + reduced[3];
  if (kick_.exact_sums) {
    const std::vector<double> ab = domain::exact_global_sums(exact_ab, comm);
    a = ab[0];
    b = ab[1];
  }
  const double kicked_total = reduced[4];

  const AmplitudeSolution solution = kick_.amplitude_mode == AmplitudeMode::Unbiased
                                         ? unbiased_amplitude(a, kick_.energy_per_injection)
                                         : solve_exact_amplitude(a, b, kick_.energy_per_injection);
  if (!solution.ok) {
    rec.warning = "turbulence injection " + std::to_string(injection) + ": no kick: " + solution.problem;
    return rec;
  }
  rec.amplitude = solution.amplitude;
  rec.applied = true;
  // The thesis mode puts the sign on the root solved for the unsigned field (thesis §2.8).
  const double amplitude = kick_.amplitude_mode == AmplitudeMode::Thesis ? rec.sign * solution.amplitude
                                                                          : solution.amplitude;

  // Apply, measuring what was done from the velocities before and after (the energy
  // compensated like b, for the same reason).
  CompensatedSum energy;
  double sums[8] = {0, 0, 0, 0, 0, 0, 0, 0};  // energy and its carry, momentum (3), angular momentum (3)
  double max_speed2 = 0;
  for (std::size_t k = 0; k < index.size(); ++k) {
    const std::size_t i = index[k];
    Vec3& v = gas.velocity[i];
    const Vec3 before = v;
    v += u[k] * amplitude;
    const Vec3 dv = v - before;
    // (v1 - v0).(v1 + v0) = |v1|^2 - |v0|^2 without cancelling two large squares.
    energy.add(0.5 * gas.mass[i] * dot(dv, v + before));
    const Vec3 p = dv * gas.mass[i];
    const Vec3 l = cross(gas.position[i], p);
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
