// The replicated octree (tree_gravity_replicated.hpp): allgather, ID order, one global tree,
// the walk of this rank's target groups.
#include "gravity/tree_gravity_replicated.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <string>

#include "core/error.hpp"
#include "domain/collective_error.hpp"
#include "gravity/octree.hpp"

namespace gcturb::gravity {
namespace {

// One gathered particle, as sent.
struct Record {
  double x, y, z, mass, h, old_acceleration;
  std::uint64_t id;
  std::uint64_t target;  // 1: a local target of the rank that sent it
};

std::uint64_t bits_of(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Total order: by ID, and for (invalid) duplicate IDs by the bits of the other fields, so
// that the order never depends on the gathering order (as direct_summation.cpp).
bool before(const Record& a, const Record& b) {
  if (a.id != b.id) return a.id < b.id;
  const double fa[6] = {a.x, a.y, a.z, a.mass, a.h, a.old_acceleration};
  const double fb[6] = {b.x, b.y, b.z, b.mass, b.h, b.old_acceleration};
  for (int k = 0; k < 6; ++k)
    if (bits_of(fa[k]) != bits_of(fb[k])) return bits_of(fa[k]) < bits_of(fb[k]);
  return false;
}

}  // namespace

std::vector<std::uint32_t> tree_gravity_replicated(ParticleStore& local, const std::vector<double>& spline_support,
                                                   const std::vector<double>& old_acceleration_magnitude, double G,
                                                   const TreeGravityOptions& options, MPI_Comm comm,
                                                   TreeGravityStats* stats, std::span<const std::uint8_t> active) {
  int ranks = 1, rank = 0;
  MPI_Comm_size(comm, &ranks);
  MPI_Comm_rank(comm, &rank);
  const std::size_t n = local.size();
  std::string problem;
  if (spline_support.size() != n || (!old_acceleration_magnitude.empty() && old_acceleration_magnitude.size() != n) ||
      (!active.empty() && active.size() != n))
    problem = "tree_gravity_replicated: " + std::to_string(n) + " particles but " +
              std::to_string(spline_support.size()) + " softening lengths, " +
              std::to_string(old_acceleration_magnitude.size()) + " old accelerations and " +
              std::to_string(active.size()) + " active flags";
  domain::throw_if_any_rank(problem, comm);

  std::vector<Record> mine(n);
  for (std::size_t i = 0; i < n; ++i)
    mine[i] = {local.position[i].x, local.position[i].y, local.position[i].z, local.mass[i], spline_support[i],
               old_acceleration_magnitude.empty() ? 0.0 : old_acceleration_magnitude[i], local.id[i],
               active.empty() || active[i] ? 1u : 0u};
  const int my_count = static_cast<int>(n);
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&my_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  const std::size_t total = static_cast<std::size_t>(offsets[ranks - 1]) + static_cast<std::size_t>(counts[ranks - 1]);
  std::vector<Record> all(total);
  MPI_Datatype record_type;
  MPI_Type_contiguous(static_cast<int>(sizeof(Record)), MPI_BYTE, &record_type);
  MPI_Type_commit(&record_type);
  MPI_Allgatherv(mine.data(), my_count, record_type, all.data(), counts.data(), offsets.data(), record_type, comm);
  MPI_Type_free(&record_type);

  // ID order: the tree's input order, hence its order among particles of one Morton key.
  std::vector<std::size_t> order(total);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return before(all[a], all[b]); });
  std::vector<Vec3> position(total);
  std::vector<double> mass(total), h(total), old_acc(old_acceleration_magnitude.empty() ? 0 : total);
  std::vector<std::uint8_t> target(total, 0);
  std::vector<std::size_t> sorted_of_local(n);
  const auto first = static_cast<std::size_t>(offsets[rank]);
  for (std::size_t k = 0; k < total; ++k) {
    const Record& r = all[order[k]];
    position[k] = {r.x, r.y, r.z};
    mass[k] = r.mass;
    h[k] = r.h;
    if (!old_acc.empty()) old_acc[k] = r.old_acceleration;
    if (order[k] >= first && order[k] < first + n) {
      sorted_of_local[order[k] - first] = k;
      target[k] = r.target != 0;
    }
  }
  all = {};

  // The root cube of one rank's tree: the smallest cube about all particles (Octree::build).
  Octree tree;
  try {
    tree.rebuild(position, mass, h);
  } catch (const Error& e) {
    problem = e.what();
  }
  domain::throw_if_any_rank(problem, comm);
  GravityField field = tree_gravity(tree, old_acc, G, options, stats, target);

  local.gravity_acceleration.assign(n, Vec3{});
  local.potential.assign(n, 0.0);
  std::vector<std::uint32_t> cost(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = sorted_of_local[i];
    if (!target[k]) continue;
    local.gravity_acceleration[i] = field.acceleration[k];
    local.potential[i] = field.potential[k];
    cost[i] = field.interactions[k];
  }
  return cost;
}

}  // namespace gcturb::gravity
