// Tree gravity across MPI ranks, with the contract of direct_summation: every rank builds an
// octree of its own particles in the global root cube (so the nodes of all ranks are cells
// of one global octree), and sends every other rank the "locally essential" part of its tree
// for that rank (Salmon 1991; Springel 2005 §3.1 describes Gadget-2's alternative of
// exporting targets). The receiver walks its own tree with tree_gravity and the imported
// pieces with add_imported_gravity.
//
// The essential tree for rank r is the walk of the sender's tree against r's domain, given
// as pieces: the nodes of r's tree with at most max(max_group_size, n_r / 128) particles,
// each with the tight bounding box of its particles, their smallest and largest softening
// and smallest |a_old|, all allgathered. Every target group of r lies inside one piece. A
// node is sent whole (without children, as a multipole the receiver never opens) when it
// passes Gadget-2's tests for every piece still walking it (a piece drops out below a node
// it accepted), which makes it pass them for every target group of r that reaches it:
//   - Barnes-Hut l <= ErrTolTheta r with r the distance from its centre of mass to the box
//     (required if some particle of r uses the geometric test: first step, |a_old| = 0 or
//     TypeOfOpeningCriterion 0),
//   - the relative criterion G M l^2 / r^4 <= ErrTolForceAcc min_r |a_old| (Springel 2005
//     eq. 18; required if some particle of r has an old acceleration),
//   - r's box not within 0.6 l of the node's centre in every dimension (Gadget-2's guard),
//   - not (the node holds a softening larger than r's smallest and r < it).
// Otherwise the node is sent as an internal node (with its multipole: the receiver may still
// accept it for a group farther away) and its children are examined; an opened leaf is sent
// with its particles. The forces therefore use at least the accuracy of the single-rank
// walk; they are not bit-for-bit independent of the rank count (direct_summation is).
//
// One rank: exactly tree_gravity on a tree of the local particles, nothing else.
// options.rank_invariant: instead the replicated tree of tree_gravity_replicated.hpp, whose
// forces are the same bit for bit on any number of ranks.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

#include "core/particles.hpp"
#include "gravity/tree_gravity.hpp"

namespace gcturb::gravity {

// What the exchange moved, for benchmarks and the timings log (this rank's share).
struct EssentialTreeStats {
  std::uint64_t nodes_sent = 0, particles_sent = 0;
  std::uint64_t nodes_received = 0, particles_received = 0;
  double build_seconds = 0;     // wall-clock: bounding box, tree build
  double exchange_seconds = 0;  // wall-clock: essential-tree walks and Alltoallv
  double walk_seconds = 0;      // wall-clock: tree_gravity + add_imported_gravity
};

// Fills local.gravity_acceleration and local.potential (self-gravity only, self term
// excluded) of every local particle from all particles of all ranks. spline_support: each
// local particle's h (2.8 x its Plummer-equivalent softening); a pair uses max(h_i, h_j).
// old_acceleration_magnitude: |a| of the self-gravity acceleration of each local particle
// from its previous force computation, or empty on the first step (Barnes-Hut test then).
// Returns the number of interactions (nodes + particles) summed for each local particle,
// the cost to give domain::decompose as work. `stats` (may be null) receives the walk's
// counters summed over this rank's threads, `exchange` (may be null) the exchange's.
// Throws gcturb::Error on every rank for mismatched array sizes, non-finite positions,
// negative or non-finite masses or softenings. Collective.
// active (individual time steps): which local particles need their force now (nonzero =
// yes), or empty for all. Every particle is a source; only the pieces that hold an active
// particle are sent essential trees, and inactive particles get zero acceleration, potential
// and cost (the caller keeps their previous ones).
std::vector<std::uint32_t> tree_gravity_mpi(ParticleStore& local, const std::vector<double>& spline_support,
                                            const std::vector<double>& old_acceleration_magnitude, double G,
                                            const TreeGravityOptions& options, MPI_Comm comm,
                                            TreeGravityStats* stats = nullptr,
                                            EssentialTreeStats* exchange = nullptr,
                                            std::span<const std::uint8_t> active = {});

}  // namespace gcturb::gravity
