// The net self-gravity force of a tree or TreePM evaluation, and its removal.
//
// The exact self-force is pairwise antisymmetric, so sum_i m_i a_i = 0 and total momentum is
// conserved. The tree's forces are not (a target sees a node's multipole, the node's
// particles see the target, each with its own truncation error), so sum_i m_i a_i is pure
// force error, and a run drifts in momentum by about that much per unit time. Subtracting
// the uniform acceleration sum_j m_j a_j / M from every particle makes the net force zero to
// round-off; it changes each force by the mean of the errors, far less than each particle's
// own error (TreeRemoveNetForce 1; 0 keeps Gadget-2's behaviour, which leaves it).
#pragma once

#include <vector>

#include <mpi.h>

#include "core/vec3.hpp"

namespace gcturb::gravity {

// sum_i m_i a_i over all ranks (one MPI_Allreduce). Collective.
Vec3 net_force(const std::vector<double>& mass, const std::vector<Vec3>& acceleration, MPI_Comm comm);

// a_i -= (sum_j m_j a_j) / (sum_j m_j) for every local particle, sums over all ranks (one
// MPI_Allreduce of 4 doubles). Apply it to the self-gravity acceleration only: an external
// potential's force is not an error and has no reason to sum to zero. Returns the uniform
// acceleration removed (zero if the total mass is zero). exact: the sums of m_j a_j and m_j
// exact (domain/exact_sum.hpp), so the result does not depend on the rank count. Collective.
Vec3 remove_net_force(const std::vector<double>& mass, std::vector<Vec3>& acceleration, MPI_Comm comm,
                      bool exact = false);

}  // namespace gcturb::gravity
