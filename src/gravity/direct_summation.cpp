// Direct-summation self-gravity (see direct_summation.hpp).
//
// Every rank gathers (position, mass, h, ID) of all particles and sorts them by ID; each
// local particle then sums over all others in that order. The sum for particle i thus
// involves the same numbers in the same order whatever the number of ranks, and the result
// is bit-for-bit the same on 1, 2 or 4 ranks.
//
// The loop vectorises over targets, not sources: a block of kBlock local particles is held
// in small arrays, and for each source j (in ID order) all kBlock lanes are updated. Each
// lane's accumulator receives its terms in source order, so no floating-point reduction is
// reordered and the compiler needs no -ffast-math to vectorise. Every target goes through
// the same full-width block code (a short last block is padded), so no target is computed
// by a scalar remainder loop that might round differently.
//
// Self-potential: the pair sum runs over j != i only (the self term is never added), which
// is what Gadget-2 arrives at by subtracting m_i/epsilon_i = m_i w(0, h_i) after its tree
// walk (potential.c, "remove self-potential"). So 1/2 sum_i m_i phi_i equals the pair sum
// -G sum_{i<j} m_i m_j w(r_ij, max(h_i, h_j)).
#include "gravity/direct_summation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>

#include "domain/collective_error.hpp"
#include "gravity/softening.hpp"

namespace gcturb::gravity {
namespace {

// One gathered particle, as sent over MPI.
struct Source {
  double x, y, z, mass, h;
  std::uint64_t id;
};

// Gathered sources in ID order, one array per field (the loop streams them).
struct Sources {
  std::vector<double> x, y, z, mass, h, hinv;
};

constexpr std::size_t kBlock = 16;  // targets per block: 2 x 8 (AVX-512) or 4 x 4 (AVX2) lanes

std::uint64_t bits_of(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Total order on sources: by ID, and for (invalid but possible) duplicate IDs by the bits of
// the other fields, so that the order never depends on the gathering order. Identical
// duplicates contribute identical terms, so their relative order does not matter.
bool before(const Source& a, const Source& b) {
  if (a.id != b.id) return a.id < b.id;
  const double fa[5] = {a.x, a.y, a.z, a.mass, a.h}, fb[5] = {b.x, b.y, b.z, b.mass, b.h};
  for (int k = 0; k < 5; ++k)
    if (bits_of(fa[k]) != bits_of(fb[k])) return bits_of(fa[k]) < bits_of(fb[k]);
  return false;
}

// Accelerations (without -G) and potentials (without -G) of the targets in one block.
// self[k] is the index in `src` of target k itself (excluded), or -1.
void sum_block(const Sources& src, const double* xi, const double* yi, const double* zi,
               const double* hi, const double* hinvi, const std::int64_t* self,
               double* ax, double* ay, double* az, double* pot) {
  alignas(64) double sx[kBlock] = {}, sy[kBlock] = {}, sz[kBlock] = {}, sp[kBlock] = {};
  const std::size_t n = src.x.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double xj = src.x[j], yj = src.y[j], zj = src.z[j];
    const double mj = src.mass[j], hj = src.h[j], hinvj = src.hinv[j];
    const auto jj = static_cast<std::int64_t>(j);
#pragma GCC ivdep
    for (std::size_t k = 0; k < kBlock; ++k) {
      const double dx = xi[k] - xj, dy = yi[k] - yj, dz = zi[k] - zj;
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double r = std::sqrt(r2);
      const double rinv = 1.0 / r;  // inf at r = 0: spline_factors then takes the inner branch
      const double h = hi[k] > hj ? hi[k] : hj;
      const double hinv = hinvi[k] < hinvj ? hinvi[k] : hinvj;  // = 1 / max(h_i, h_j)
      const SplineFactors f = spline_factors(r, rinv, h, hinv);
      const bool is_self = self[k] == jj;
      const double g = is_self ? 0.0 : mj * f.force;
      const double w = is_self ? 0.0 : mj * f.potential;
      sx[k] += g * dx;
      sy[k] += g * dy;
      sz[k] += g * dz;
      sp[k] += w;
    }
  }
  for (std::size_t k = 0; k < kBlock; ++k) {
    ax[k] = sx[k];
    ay[k] = sy[k];
    az[k] = sz[k];
    pot[k] = sp[k];
  }
}

}  // namespace

void direct_summation(ParticleStore& local, const std::vector<double>& softening, double G,
                      MPI_Comm comm, std::span<const std::uint8_t> active) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const std::size_t n = local.size();

  std::string problem;
  if (softening.size() != n)
    problem = "direct_summation: " + std::to_string(softening.size()) + " softening lengths for " +
              std::to_string(n) + " local particles";
  else if (!active.empty() && active.size() != n)
    problem = "direct_summation: " + std::to_string(active.size()) + " active flags for " + std::to_string(n) +
              " local particles";
  for (std::size_t i = 0; problem.empty() && i < n; ++i) {
    if (!(softening[i] >= 0) || !std::isfinite(softening[i]))
      problem = "direct_summation: particle ID " + std::to_string(local.id[i]) +
                " has softening length " + std::to_string(softening[i]);
    else if (!is_finite(local.position[i]) || !std::isfinite(local.mass[i]))
      problem = "direct_summation: particle ID " + std::to_string(local.id[i]) +
                " has a non-finite position or mass";
  }
  domain::throw_if_any_rank(problem, comm);

  // --- gather every particle, in rank order ---
  std::vector<Source> mine(n);
  for (std::size_t i = 0; i < n; ++i)
    mine[i] = {local.position[i].x, local.position[i].y, local.position[i].z, local.mass[i],
               softening[i], local.id[i]};
  const int my_count = static_cast<int>(n);
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&my_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  const std::size_t total = static_cast<std::size_t>(offsets[ranks - 1]) + counts[ranks - 1];
  std::vector<Source> all(total);
  MPI_Datatype source_type;
  MPI_Type_contiguous(static_cast<int>(sizeof(Source)), MPI_BYTE, &source_type);
  MPI_Type_commit(&source_type);
  MPI_Allgatherv(mine.data(), my_count, source_type, all.data(), counts.data(), offsets.data(),
                 source_type, comm);
  MPI_Type_free(&source_type);

  // --- order by ID; remember where each local particle went ---
  std::vector<std::size_t> order(total);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return before(all[a], all[b]); });
  std::vector<std::int64_t> sorted_index(total);
  Sources src;
  for (auto* v : {&src.x, &src.y, &src.z, &src.mass, &src.h, &src.hinv}) v->resize(total);
  for (std::size_t k = 0; k < total; ++k) {
    const Source& s = all[order[k]];
    sorted_index[order[k]] = static_cast<std::int64_t>(k);
    src.x[k] = s.x;
    src.y[k] = s.y;
    src.z[k] = s.z;
    src.mass[k] = s.mass;
    src.h[k] = s.h;
    src.hinv[k] = 1.0 / s.h;  // inf for h = 0: then min(1/h_i, 1/h_j) picks the other
  }

  // --- sum, one block of targets at a time (the active ones; each lane is independent of
  // the others, so a target's result does not depend on which others share its block) ---
  local.gravity_acceleration.assign(n, Vec3{});
  local.potential.assign(n, 0.0);
  std::vector<std::size_t> targets;
  for (std::size_t i = 0; i < n; ++i)
    if (active.empty() || active[i]) targets.push_back(i);
  const std::size_t nt = targets.size();
  const std::size_t first = static_cast<std::size_t>(offsets[rank]);
  for (std::size_t start = 0; start < nt; start += kBlock) {
    alignas(64) double xi[kBlock], yi[kBlock], zi[kBlock], hi[kBlock], hinvi[kBlock];
    alignas(64) double ax[kBlock], ay[kBlock], az[kBlock], pot[kBlock];
    alignas(64) std::int64_t self[kBlock];
    for (std::size_t k = 0; k < kBlock; ++k) {
      const std::size_t i = targets[start + k < nt ? start + k : start];  // pad with a copy of the first
      xi[k] = local.position[i].x;
      yi[k] = local.position[i].y;
      zi[k] = local.position[i].z;
      hi[k] = softening[i];
      hinvi[k] = 1.0 / softening[i];
      self[k] = sorted_index[first + i];
    }
    sum_block(src, xi, yi, zi, hi, hinvi, self, ax, ay, az, pot);
    for (std::size_t k = 0; k < kBlock && start + k < nt; ++k) {
      local.gravity_acceleration[targets[start + k]] = {-G * ax[k], -G * ay[k], -G * az[k]};
      local.potential[targets[start + k]] = -G * pot[k];
    }
  }
}

}  // namespace gcturb::gravity
