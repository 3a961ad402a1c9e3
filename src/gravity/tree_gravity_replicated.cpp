// The replicated octree (tree_gravity_replicated.hpp): allgather, one global tree with equal
// keys in ID order, the walk of this rank's target groups.
#include "gravity/tree_gravity_replicated.hpp"

#include <algorithm>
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
};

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
               old_acceleration_magnitude.empty() ? 0.0 : old_acceleration_magnitude[i], local.id[i]};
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

  // Rank order; the tree orders by Morton key, equal keys by ID, so the input order is lost.
  std::vector<Vec3> position(total);
  std::vector<double> mass(total), h(total), old_acc(old_acceleration_magnitude.empty() ? 0 : total);
  std::vector<std::uint64_t> id(total);
  std::vector<std::uint8_t> target(total, 0);
  const auto first = static_cast<std::size_t>(offsets[rank]);
  for (std::size_t k = 0; k < total; ++k) {
    const Record& r = all[k];
    position[k] = {r.x, r.y, r.z};
    mass[k] = r.mass;
    h[k] = r.h;
    id[k] = r.id;
    if (!old_acc.empty()) old_acc[k] = r.old_acceleration;
  }
  for (std::size_t i = 0; i < n; ++i) target[first + i] = active.empty() || active[i];
  all = {};

  // The root cube of one rank's tree: the smallest cube about all particles (Octree::build).
  Octree tree;
  try {
    tree.rebuild(position, mass, h, OctreeOptions{}, std::nullopt, id);
  } catch (const Error& e) {
    problem = e.what();
  }
  domain::throw_if_any_rank(problem, comm);
  GravityField field = tree_gravity(tree, old_acc, G, options, stats, target);

  local.gravity_acceleration.assign(n, Vec3{});
  local.potential.assign(n, 0.0);
  std::vector<std::uint32_t> cost(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = first + i;
    if (!target[k]) continue;
    local.gravity_acceleration[i] = field.acceleration[k];
    local.potential[i] = field.potential[k];
    cost[i] = field.interactions[k];
  }
  return cost;
}

}  // namespace gcturb::gravity
