// The MPI layer of SPH: the gas of other ranks that this rank's pair sums need (design.md:
// "physics code is written for a local set of particles plus imported neighbours").
//
// Halo import around each rank's bounding box of local gas. A pair (i, j) matters to the
// owner of i when r_ij < max(h_i, h_j) (density: r_ij < h_i; forces: either support), and
// x_i lies in its owner's box, so j is needed when its distance d_j to that box (periodic
// images included) is below max(margin, h_j) with margin >= max_i h_i:
//  1. import(): before the density pass, every rank sends the gas within `margin` of the
//     other ranks' boxes (margin: that rank's own estimate of its largest h, enlarged);
//  2. the density pass solves the local particles on local + imported candidates; if some
//     local h came out above the margin, the import is redone with a wider one (the caller
//     checks with margin_sufficient(); it is collective);
//  3. refresh(): after the density pass, every rank sends again the same particles, in the
//     same order, with their new density block, and appends those with d_j < h_j that the
//     margin missed. The imported indices of step 1 stay valid, so the density pass's
//     neighbour lists serve the force pass unchanged (one neighbour list, both passes).
// Every pair of the sums is then present on the rank of i exactly once per image, whatever
// the rank count; only the summation order changes with it (round-off).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <mpi.h>

#include "sph/gas_set.hpp"
#include "sph/neighbours.hpp"

namespace gcturb::sph {

class GhostExchange {
 public:
  GhostExchange() = default;
  GhostExchange(const Box& box, MPI_Comm comm);

  // Replaces the imported part of `gas` (after load_local_gas) by the gas of other ranks
  // within `margin` of this rank's local box (margin is this rank's; collective).
  void import(GasSet& gas, double margin);
  // Collective: true on every rank if every rank's largest local h is within its margin.
  bool margin_sufficient(const GasSet& gas) const;
  // The margin a rank should ask for when margin_sufficient() failed (this rank's).
  double wider_margin(const GasSet& gas) const;
  // After the density pass: refreshes the imported particles (density block, h) and appends
  // those whose own h reaches this rank's box; `lists` grows with them (no list of their own).
  void refresh(GasSet& gas, NeighbourLists& lists);

  std::size_t imported() const { return imported_; }

 private:
  struct Record;
  // Gas particle j of this rank goes to `rank`: distance to its box below `reach`.
  bool within(const Vec3& x, int rank, double reach) const;
  void exchange(GasSet& gas, bool refresh);

  Box box_;
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, ranks_ = 1;
  std::vector<std::array<double, 6>> boxes_;  // per rank: lo x y z, hi x y z (lo > hi: no gas)
  std::vector<double> margins_;               // per rank
  std::vector<std::vector<std::uint32_t>> send_;  // per destination: local indices, in order
  std::vector<std::size_t> imported_from_;        // per source: particles of the import (step 1)
  std::size_t imported_ = 0;
};

}  // namespace gcturb::sph
