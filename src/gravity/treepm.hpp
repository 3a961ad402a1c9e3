// Self-gravity by TreePM (Springel 2005 §2.2): the long-range force from the PM mesh
// (pm_force.hpp), the short-range erfc-truncated force from the tree walk (tree_gravity_mpi,
// with TreeGravityOptions::split and, in a periodic box, the nearest image). The one call the
// time loop makes when the build has PMGRID > 0.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <mpi.h>

#include "core/params.hpp"
#include "core/particles.hpp"
#include "gravity/pm_force.hpp"
#include "gravity/tree_gravity_mpi.hpp"

namespace gcturb::gravity {

// As tree_gravity_mpi (same arguments, same result fields, same returned cost), with the
// mesh's long-range force added (to every particle: the mesh is solved whole each call). In a periodic box the local positions are first wrapped
// into [0, side). options.split and options.period are set from `pm`. Collective.
std::vector<std::uint32_t> treepm_gravity_mpi(ParticleStore& local, const std::vector<double>& spline_support,
                                              const std::vector<double>& old_acceleration_magnitude, double G,
                                              TreeGravityOptions options, PmLongRange& pm, MPI_Comm comm,
                                              TreeGravityStats* stats = nullptr,
                                              EssentialTreeStats* exchange = nullptr,
                                              std::span<const std::uint8_t> active = {});

// The mesh of a run: PMGRID = grid (the build's), ASMTH and RCUT from the parameters, the
// box BoxSize if PeriodicBoundariesOn is 1. Null for grid 0 (the plain tree). Throws
// gcturb::Error naming the key for a mesh the parameters cannot have (PeriodicBoundariesOn 1
// without PMGRID, GravitySolver direct with PMGRID, a cut beyond half the box).
std::unique_ptr<PmLongRange> pm_from_parameters(const params::ParameterSet& params, int grid);

}  // namespace gcturb::gravity
