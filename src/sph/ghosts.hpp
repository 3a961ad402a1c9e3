// The MPI layer of SPH: the gas of other ranks that this rank's pair sums need (the physics
// code works on a local set of particles plus imported neighbours, docs/architecture.md).
//
// Halo import around patches of each rank's local gas: the local particles in Morton order,
// cut into runs of kPatchSize, each with its tight box and its own margin (1.3 times the
// largest h in it). A pair (i, j) matters to the owner of i when r_ij < max(h_i, h_j)
// (density: r_ij < h_i; forces: either support), and x_i lies in a patch box of its owner,
// so j is needed when its distance d_j to that box (periodic images included) is below
// max(margin of the patch, h_j) with the patch's margin >= h_i. One margin for the whole
// rank (its largest h) imports whole clouds' worth of gas on clumpy sets; per patch, the
// halo follows the local h. Only the particles the passes solve need their pairs (individual
// time steps: the active gas), so only theirs make the patches a rank asks for, and a patch
// also ends before a particle that would stretch its box beyond kPatchStretch times its
// largest h (few active particles lie far apart along the curve). What a rank sends is
// looked up through runs of kPatchSize of all its gas:
//  1. import(): before the density pass, every rank sends the gas within the margin of some
//     patch of the other ranks (margins from the h the particles start with);
//  2. the density pass solves the local particles on local + imported candidates; if some
//     local h came out above its patch's margin, widen() enlarges those margins and the
//     import is redone (the caller checks with margin_sufficient(); it is collective);
//  3. refresh(): after the density pass, every rank sends again the same particles, in the
//     same order, with their new density block, and appends those with d_j < h_j to some
//     patch box that the margins missed. The imported indices of step 1 stay valid, so the
//     density pass's neighbour lists serve the force pass unchanged (one neighbour list).
// Every pair of the sums is then present on the rank of i exactly once per image, whatever
// the rank count; only the summation order changes with it (round-off).
#pragma once

#include <array>
#include <cstdint>
#include <span>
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
  // within the margins of the patches of this rank's `solved` gas (one flag per local
  // particle; empty: all): 1.3 times the largest h of each patch, `fallback_h` standing for
  // h <= 0 (collective).
  void import(GasSet& gas, double fallback_h, std::span<const std::uint8_t> solved = {});
  // Collective: true on every rank if every solved local h is within its patch's margin.
  bool margin_sufficient(const GasSet& gas) const;
  // After margin_sufficient() failed: margins of 1.25 times the patches' largest h of this
  // attempt where that is wider; then load the local gas again and reimport().
  void widen(const GasSet& gas);
  void reimport(GasSet& gas);
  // After the density pass: refreshes the imported particles (density block, h) and appends
  // those whose own h reaches a patch of this rank; `lists` grows with them (no list of their own).
  void refresh(GasSet& gas, NeighbourLists& lists);

  std::size_t imported() const { return imported_; }

  // After refresh(), one byte per particle of `gas` (the time bins of the limiter of
  // individual steps, src/run/timestep_limiter.cpp), collective:
  // share() sets the imported entries [n_local, size()) to their owners' local entries;
  // return_max() sends the imported entries back and raises each owner's local entry to the
  // largest value any rank gave its copies.
  void share(std::vector<std::uint8_t>& values, std::size_t n_local) const;
  void return_max(std::vector<std::uint8_t>& values, std::size_t n_local) const;

 private:
  struct Record;
  // A patch: the tight box of its particles (lo x y z, hi x y z) and its margin.
  using Patch = std::array<double, 7>;
  static constexpr std::size_t kPatchSize = 128;
  static constexpr double kPatchStretch = 4;  // an asked-for patch's box: sides up to this x its largest h
  // Squared distance between two boxes (a point: lo = hi), periodic images included.
  double distance2(const double* a, const double* b) const;
  // For each patch q of mine_, the patches b of `rank` whose box lies within reach(q, b) of q's.
  template <class Reach>
  std::vector<std::vector<std::uint32_t>> near_patches(int rank, Reach&& reach) const;
  // x lies within `radius` (< 0: each patch's margin) of one of the listed patches.
  bool near(const Vec3& x, double radius, const std::vector<std::uint32_t>& candidates) const;
  void exchange(GasSet& gas, bool refresh);
  // The largest h of order[first, last), and of the asked-for patch p.
  double h_max(const GasSet& gas, const std::vector<std::uint32_t>& order, std::size_t first, std::size_t last) const;
  double asked_h_max(const GasSet& gas, std::size_t p) const;
  double h_of(const GasSet& gas, std::uint32_t i) const;  // its h, fallback_h_ for h <= 0

  Box box_;
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, ranks_ = 1;
  double fallback_h_ = 0;
  std::vector<std::uint32_t> order_;          // local particles in Morton order
  std::vector<Patch> mine_;                   // boxes of the runs of order_ of kPatchSize: what is sent
  std::vector<std::uint32_t> solved_order_;   // the solved local particles, in order_'s order
  std::vector<Patch> asked_;                  // runs of solved_order_ with margins: what is asked for
  std::vector<std::size_t> asked_begin_;      // per asked-for patch + 1: its first place in solved_order_
  std::vector<Patch> patches_;                // every rank's asked_, by rank
  std::vector<int> patch_begin_;              // per rank + 1: first patch in patches_
  std::vector<std::vector<std::uint32_t>> send_;  // per destination: local indices, in order
  std::vector<std::size_t> imported_from_;        // per source: particles of the import (step 1)
  std::vector<int> received_from_;                // per source: records of the last exchange
  std::vector<std::size_t> slot_;                 // of each record received, by source: imported index
  std::size_t imported_ = 0;
};

}  // namespace gcturb::sph
