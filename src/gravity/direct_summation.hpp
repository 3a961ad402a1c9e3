// Direct-summation self-gravity with Gadget-2's spline softening: exact up to round-off, used
// for small N and as the reference the tree is checked against.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

#include "core/particles.hpp"

namespace gcturb::gravity {

// Fills local.gravity_acceleration and local.potential (self-gravity only) for every local
// particle, summing over all particles of all ranks. `softening` holds each local particle's
// spline support h (2.8 x its Plummer-equivalent softening); a pair uses max(h_i, h_j), so
// forces are antisymmetric and momentum is conserved. The sum over j runs in the global
// order of particle IDs, so the result is bit-for-bit independent of how many
// ranks share the work. The potential excludes the particle's own term (as Gadget-2, which
// removes the self-potential), so 1/2 sum_i m_i phi_i is the pair sum
// -G sum_{i<j} m_i m_j w(r_ij, max(h_i, h_j)). Throws gcturb::Error on every rank if
// softening.size() != local.size() or any softening is negative or not finite. Collective.
// active (individual time steps): the local particles to compute (nonzero = yes), or empty
// for all; every particle is a source, and the others get zeros.
void direct_summation(ParticleStore& local, const std::vector<double>& softening, double G,
                      MPI_Comm comm, std::span<const std::uint8_t> active = {});

}  // namespace gcturb::gravity
