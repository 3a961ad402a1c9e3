// Tree gravity that is the same bit for bit on any number of ranks (TreeRankInvariant 1).
//
// Every rank gathers (position, mass, h, |a_old|, ID) of all particles and builds the one
// octree of all of them in their bounding cube, with particles of equal Morton key in ID
// order (Octree::rebuild's tie_id), so the tree does not depend on the gathering order; then
// it walks that tree (tree_gravity) for the target groups that hold one of its own particles
// and keeps the results of those. The tree's nodes, moments, target groups, opening
// decisions and summation order are then functions of the global particle set only, and a
// particle's force is the one a single rank computes, whichever rank owns it. A group split between ranks is walked
// by each of them (tree_gravity gives an active target the result of the full walk).
//
// Cost (docs/architecture.md, "Results independent of the rank count"): every rank holds
// the whole particle set (~200 bytes per particle at the peak, with the tree) and builds
// the whole tree, so the build does not shrink with the rank count; only the walk is
// divided. Meant for the runs of up to a few 1e6 particles where a result must not depend on
// the cluster size (regression references, restarts on another rank count), not for the
// largest runs.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

#include "core/particles.hpp"
#include "gravity/tree_gravity.hpp"

namespace gcturb::gravity {

// The contract of tree_gravity_mpi (tree_gravity_mpi.hpp), with results that do not depend
// on the number of ranks nor on which rank owns which particle. Collective.
std::vector<std::uint32_t> tree_gravity_replicated(ParticleStore& local, const std::vector<double>& spline_support,
                                                   const std::vector<double>& old_acceleration_magnitude, double G,
                                                   const TreeGravityOptions& options, MPI_Comm comm,
                                                   TreeGravityStats* stats, std::span<const std::uint8_t> active);

}  // namespace gcturb::gravity
