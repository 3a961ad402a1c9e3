// A neighbour finder for clustered gas (the CMZ's clouds; bench/hydro measures it):
// a binary tree over the particles in Morton order, with tight bounding boxes and leaves of
// at most `leaf_size` particles. A uniform grid sized by the mean density puts a whole
// cloud of the clumpy set into a few cells, so every search there returns ~1000 candidates
// for 64 neighbours; the tree's leaves follow the local density instead, so a search returns
// about the particles within the radius, wherever the gas is.
//
// The groups of the density pass (nearby particles sharing one search) are the largest nodes
// of at most `group_size` particles; a group search returns whole leaves, each as a run with
// its bounding box, so that each member of the group selects its candidates from the leaves
// within its own radius only. The positions are copied in tree order, so a node is one
// contiguous run of memory.
// Periodic boxes: every image s in {-1, 0, 1}^3 within the radius is returned, as CellGrid
// does (the query is shifted by -s L and run against the tree of the primary box).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/vec3.hpp"
#include "sph/gas_set.hpp"
#include "sph/neighbours.hpp"

namespace gcturb::sph {

// The frame of the Morton keys for results independent of the rank count: a cube given by
// the caller (the same on every rank) and the particles' IDs to order equal keys. Every rank's
// tree is then in the global Morton order restricted to its particles (local and imported),
// and since a walk returns leaves in tree order, any search returns its candidates in that
// global order (image by image): an order that does not depend on which rank searches.
struct KeyFrame {
  Vec3 origin;     // lower corner of the cube
  double side = 0; // its side (> 0)
  std::span<const std::uint64_t> id;  // per particle of `positions`
};

class NeighbourTree {
 public:
  // Throws gcturb::Error naming the particle when a periodic position lies outside
  // [0, BoxSize) or a position is not finite.
  // `threads` sort the particles (the tree does not depend on their number).
  // Leaves of 32 and groups of 64: on the clumpy CMZ set and on a lattice the density pass is
  // 8-15% faster than with 16 and 32 (bench/hydro/bench_sph_throughput): a member tests the
  // leaf boxes eight at a time and scans the leaves it reaches with vector compares, so fewer,
  // larger leaves cost less than the extra candidates they bring.
  // frame: the keys' cube and tie-break (null: the particles' bounding cube, ties by index).
  NeighbourTree(const std::vector<Vec3>& positions, const Box& box, int threads = 1, int leaf_size = 32,
                int group_size = 64, const KeyFrame* frame = nullptr);

  void find(const Vec3& center, double radius, Candidates& out) const;

  // Searches by the found particles' radii rather than the center's (Gadget-2's walk with
  // each node's largest h): the particles j whose own radius reaches x.
  using Reach = NeighbourReach;
  // radius[j] per particle of the tree (0: never found; at most max_search_radius()).
  void reach(std::span<const double> radius, Reach& out, int threads = 1) const;
  // Appends every image of every particle j with r < radius_j, where d and r are computed
  // as find(x_j, radius_j) computes them for x: the entry is j with the image of j seen from
  // x (x_j + s L near x), and d = x_j - (x - s L), r^2 = |d|^2, are the separation seen from j.
  // Images at s = 0 with r^2 < inner2 are left out (the caller has them from its own radius;
  // at s = 0 both sides compute r alike, while a shift rounds differently on each side).
  void find_reaching(const Vec3& x, const Reach& reach, Candidates& out, double inner2 = 0) const;
  void find_box(const Vec3& lo, const Vec3& hi, double radius, GroupCandidates& out) const;
  std::size_t size() const { return index_.size(); }  // particles in the tree
  std::size_t groups() const { return groups_.size(); }
  std::span<const std::uint32_t> group(std::size_t g) const {
    const Node& node = nodes_[groups_[g]];
    return {index_.data() + node.begin, node.end - node.begin};
  }
  double max_search_radius() const { return limits_.max_radius; }
  double max_useful_radius() const { return limits_.useful_radius; }
  const ImageShifts& shifts() const { return shifts_; }
  const Box& box() const { return box_; }
  // Mean interparticle spacing around x: (box volume / particles)^(1/3) of the smallest
  // node holding x with at least 64 particles, for a first guess of h.
  double spacing_at(const Vec3& x) const;

 private:
  struct Node {
    double lo[3], hi[3];        // tight bounding box of its particles
    std::uint32_t begin, end;   // slots in tree order
    std::int32_t left = -1, right = -1;  // children (-1: a leaf)
  };
  std::int32_t build(std::uint32_t begin, std::uint32_t end, int bit, const std::vector<std::uint64_t>& key,
                     bool in_group);
  template <class Visit>
  void walk(const Vec3& lo, const Vec3& hi, double radius, Visit&& visit) const;
  template <class Limit2, class Visit>
  void walk_nodes(const Vec3& lo, const Vec3& hi, Limit2&& limit2, Visit&& visit) const;

  Box box_;
  ImageShifts shifts_;
  SearchLimits limits_;
  std::vector<Node> nodes_;              // nodes_[0] is the root (when there is gas)
  std::uint32_t leaf_size_ = 32, group_size_ = 64;
  std::vector<std::uint32_t> groups_;    // node index of each group, in tree order
  std::vector<double> x_, y_, z_;        // positions in tree order
  std::vector<std::uint32_t> index_;     // GasSet index of each slot
};

static_assert(GroupNeighbourFinder<NeighbourTree>);

}  // namespace gcturb::sph
