// Self-gravity from the octree (Springel 2005 §3.1): a group walk with Gadget-2's opening
// criteria, quadrupole moments and spline softening, threaded with OpenMP.
//
// Targets are taken in groups: tree nodes with at most `max_group_size` particles
// (Octree::groups). Each group gets one interaction list, built by one walk, which every
// target of the group then sums in vectorised loops (interaction_kernels.hpp). The opening
// test is evaluated for the whole group, conservatively: with r the distance from the node's
// centre of mass to the nearest point of the group's bounding box and the smallest |a_old|
// of its targets, so a node accepted for the group passes the per-particle test for each
// of its targets. A node of side l and mass M is opened when
//   - Barnes-Hut (TypeOfOpeningCriterion 0, and any group with a target that has no old
//     acceleration, i.e. Gadget-2's first step): l > ErrTolTheta r;
//   - relative (TypeOfOpeningCriterion 1): G M l^2 / r^4 > ErrTolForceAcc |a_old|
//     (Springel 2005 eq. 18);
//   - the group comes within 0.6 l of the node's geometric centre in every dimension
//     (Gadget-2's guard: a node containing, or next to, a target is never used whole);
//   - the node holds a softening larger than some target's and r < that softening
//     (Gadget-2, ADAPTIVE_GRAVSOFT_FORGAS).
// An accepted node is used as a quadrupole where no pair it stands for can be softened
// (r >= max(h) of targets and node), else as a softened monopole with h = max(h_i, h_node)
// as Gadget-2 does; an opened leaf contributes its particles, softened with h = max(h_i,
// h_j) (pair-symmetric) where they may be within it.
//
// The walk is a recursion over the target nodes of a task (a subtree of at most ~N/64
// particles, one per thread at a time): candidate source nodes are carried down, a node
// accepted for a target node is shared by every group below it, one neither accepted nor
// larger than the target node is passed to its children. Results do not depend on the
// number of threads (bit for bit).
//
// Towards MPI: the walk is a function of (source tree, target nodes); walking imported
// essential nodes, or walking the local tree for targets exported by other ranks (grouped
// the same way), is the same walk with another source tree or another target set.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/vec3.hpp"
#include "gravity/octree.hpp"
#include "gravity/short_range.hpp"

namespace gcturb::gravity {

struct OpeningCriterion {
  enum class Type { BarnesHut = 0, Relative = 1 };  // Gadget-2's TypeOfOpeningCriterion
  Type type = Type::Relative;
  double error_tol_theta = 0.5;        // ErrTolTheta (Barnes-Hut, and the first step)
  double error_tol_force_acc = 0.005;  // ErrTolForceAcc, alpha of the relative criterion
};

struct TreeGravityOptions {
  OpeningCriterion criterion;
  bool quadrupole = true;    // false: monopole only (as Gadget-2)
  // Targets that share one walk and one interaction list. 128 (with 16-particle leaves) was
  // the fastest at equal error on the clumpy galactic-centre set (bench/gravity).
  int max_group_size = 128;
  // TreePM (pm_force.hpp): the short-range force only, and nodes wholly beyond split.cut
  // from a group are skipped (Springel 2005 §2.2). Off by default: the Newtonian tree.
  ForceSplit split;
  // Periodic box sides (all > 0), particles in [0, side): every source is taken at its
  // image nearest the target group (needs split.cut < side / 2, which pm_force ensures).
  // Zeros: vacuum.
  Vec3 period{};
  bool periodic() const { return period.x > 0; }
  // tree_gravity_mpi: one octree of all particles on every rank, so that the forces do not
  // depend on the rank count (tree_gravity_replicated.hpp); false: the essential-tree exchange.
  bool rank_invariant = false;
};

// Where the time went, for benchmarks and the timings log (CPU seconds summed over threads).
struct TreeGravityStats {
  double walk_seconds = 0;        // building interaction lists
  double evaluation_seconds = 0;  // summing them
  std::uint64_t groups = 0;
  std::uint64_t nodes_visited = 0;
  std::uint64_t multipole_interactions = 0;  // target-node pairs with quadrupoles
  std::uint64_t particle_interactions = 0;   // unsoftened monopole pairs (particles; nodes without quadrupoles)
  std::uint64_t softened_interactions = 0;   // pairs summed with the spline kernel (particles, softened nodes)
};

struct GravityField {
  // Per particle, in the order of the arrays the tree was built from.
  std::vector<Vec3> acceleration;
  std::vector<double> potential;            // per unit mass, self-interaction excluded
  std::vector<std::uint32_t> interactions;  // nodes + particles summed: the particle's cost
};

// Gravity of the tree's particles on themselves. old_acceleration: |a| of each particle
// from its previous force computation (input order, the self-gravity acceleration as
// Gadget-2's OldAcc), or empty for the first step; used by the relative criterion only.
// G: the gravitational constant in code units. `stats` may be null.
// active: which particles (input order, nonzero = yes) are targets; empty: all. The walk is
// the one for all targets with the groups that hold no active particle skipped and the sums
// of inactive particles left out, so an active particle's result is bit for bit the one of
// the full computation; inactive particles get zeros.
GravityField tree_gravity(const Octree& tree, std::span<const double> old_acceleration, double G,
                          const TreeGravityOptions& options, TreeGravityStats* stats = nullptr,
                          std::span<const std::uint8_t> active = {});

// Source nodes and particles imported from other ranks (tree_gravity_mpi.hpp): pieces of
// their octrees in the same root cube, each walked from one of `roots`. A node's children
// are consecutive nodes; a leaf holds particles [first, first + count) of the arrays here;
// a leaf with count 0 and mass > 0 is a node its sender accepted for every target of this
// rank (conservatively), sent without children: the walk uses it whole and never opens it.
struct ImportedTree {
  std::vector<TreeNode> nodes;
  std::vector<std::uint32_t> roots;
  std::vector<Vec3> position;
  std::vector<double> mass;
  std::vector<double> softening;  // spline support h
};

// Adds the gravity of `imported` on the particles of `tree` to `field` (a field of
// tree_gravity for this tree, or zeros), with the same walk, criteria and softening as
// tree_gravity; interactions are added too. No self-pair is skipped: the imported
// particles are other particles. active: as for tree_gravity.
void add_imported_gravity(const Octree& tree, const ImportedTree& imported, std::span<const double> old_acceleration,
                          double G, const TreeGravityOptions& options, GravityField& field,
                          TreeGravityStats* stats = nullptr, std::span<const std::uint8_t> active = {});

}  // namespace gcturb::gravity
