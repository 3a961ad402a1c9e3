// A uniform cell grid over the gas (local + imported): the simple, correct neighbour finder
// for gas of about uniform density (the time loop uses sph/neighbour_tree.hpp, which follows
// clustered gas). Particles are binned once (counting sort),
// with a copy of their positions in cell order, so a search scans contiguous memory: each
// row of cells along x within the search cube is one or a few contiguous runs.
//
// Periodic directions are tiled by a whole number of cells and every image within the
// radius is returned (so h may exceed half the box width, not the width itself). Open
// directions span the bounding box of the particles.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/vec3.hpp"
#include "sph/gas_set.hpp"
#include "sph/neighbours.hpp"

namespace gcturb::sph {

class CellGrid {
 public:
  // cell_size <= 0: chosen from the mean particle spacing (about 2 particles per cell).
  // Throws gcturb::Error naming the particle when a periodic position lies outside
  // [0, BoxSize) or a position is not finite.
  CellGrid(const std::vector<Vec3>& positions, const Box& box, double cell_size = 0);

  void find(const Vec3& center, double radius, Candidates& out) const;
  void find_box(const Vec3& lo, const Vec3& hi, double radius, GroupCandidates& out) const;
  // The groups are the cells (some empty).
  std::size_t groups() const { return cell_start_.size() - 1; }
  std::span<const std::uint32_t> group(std::size_t c) const {
    return {index_.data() + cell_start_[c], cell_start_[c + 1] - cell_start_[c]};
  }
  // Periodic: just below the smallest periodic length (images s in {-1, 0, 1}); open: none.
  double max_search_radius() const { return max_radius_; }
  // Open box: twice the diagonal of the bounding box (every particle is then within h/2 of
  // any center), the cap of an isolated particle's h; periodic: max_search_radius().
  double max_useful_radius() const { return useful_radius_; }
  const ImageShifts& shifts() const { return shifts_; }
  const Box& box() const { return box_; }
  // Mean interparticle spacing in the cell holding x: (cell volume / particles)^(1/3), for a
  // first guess of h.
  double spacing_at(const Vec3& x) const;
  double cell_size(int k) const { return cell_[k]; }

 private:
  template <class Visit>
  void walk(const Vec3& lo, const Vec3& hi, double radius, Visit&& visit) const;

 public:
  int cells(int k) const { return n_[k]; }

 private:
  Box box_;
  ImageShifts shifts_;
  int n_[3] = {1, 1, 1};
  double cell_[3] = {1, 1, 1}, inv_cell_[3] = {1, 1, 1}, origin_[3] = {0, 0, 0};
  double max_radius_ = 0, useful_radius_ = 0;
  std::vector<std::uint32_t> cell_start_;  // n_cells + 1
  std::vector<double> x_, y_, z_;          // positions in cell order
  std::vector<std::uint32_t> index_;       // GasSet index of each sorted slot
};

static_assert(GroupNeighbourFinder<CellGrid>);

}  // namespace gcturb::sph
