// Octree construction: Morton keys, a radix sort, a top-down split of the sorted key range
// and moments (mass, centre of mass, quadrupole, softening, extent) combined bottom-up.
#include "gravity/octree.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <omp.h>
#include <string>

#include "core/error.hpp"
#include "core/radix_sort.hpp"
#include "core/threads.hpp"
#include "gravity/morton.hpp"

namespace gcturb::gravity {
namespace {

Cube bounding_cube(std::span<const Vec3> position) {
  Vec3 lo = position[0], hi = position[0];
  for (const Vec3& x : position)
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], x[k]); hi[k] = std::max(hi[k], x[k]); }
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  const Vec3 centre = 0.5 * (lo + hi);
  const double scale = std::max({std::abs(centre.x), std::abs(centre.y), std::abs(centre.z), extent});
  // Enlarge a little so no particle sits on the upper faces; a zero extent (one particle,
  // or all at one point) still gets a finite cube.
  double side = extent * (1.0 + 1e-6) + 1e-12 * scale;
  if (!(side > 0)) side = 1.0;
  return {centre, side};
}

// Rounds a double offset to a float no larger (down) or no smaller (up) than it.
float float_down(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) <= x ? f : std::nextafter(f, -std::numeric_limits<float>::infinity());
}
float float_up(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) >= x ? f : std::nextafter(f, std::numeric_limits<float>::infinity());
}

// The builder's working arrays, Octree::rebuild's for the time of one build.
struct NodeMoments {  // double-precision moments and box of a node while it is built
  double mass = 0;
  Vec3 com, lower, upper;
  double q[6] = {0, 0, 0, 0, 0, 0};
  double max_softening = 0;
};
struct Subtree {  // a subtree of the root built on a thread of its own
  std::vector<TreeNode> nodes;
  std::vector<NodeMoments> moments;
  std::vector<Vec3> cube_centre;
};
struct BuildScratch {
  std::vector<Subtree> parts;
  std::vector<NodeMoments> moments;
  std::vector<Vec3> cube_centre;
  std::vector<std::uint64_t> sort_keys;
  std::vector<std::uint32_t> sort_index;
};

struct Builder {
  using Moments = NodeMoments;
  const OctreeOptions& options;
  const Octree& tree;  // its particles, sorted
  std::vector<TreeNode>& nodes;
  // Double-precision moments and boxes per node, so that sums up the tree keep their digits.
  std::vector<Moments>& moments;
  std::vector<Vec3>& cube_centre;
  int depth = 0;

  void leaf_moments(std::uint32_t n) {
    const TreeNode& node = nodes[n];
    Moments& mo = moments[n];
    Vec3 mx{}, lo = tree.position[node.first], hi = lo;
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
      const Vec3& x = tree.position[k];
      mo.mass += tree.mass[k];
      mx += tree.mass[k] * x;
      mo.max_softening = std::max(mo.max_softening, tree.softening[k]);
      for (int d = 0; d < 3; ++d) { lo[d] = std::min(lo[d], x[d]); hi[d] = std::max(hi[d], x[d]); }
    }
    mo.lower = lo;
    mo.upper = hi;
    mo.com = mo.mass > 0 ? mx * (1.0 / mo.mass) : cube_centre[n];
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
      const Vec3 y = tree.position[k] - mo.com;
      const double mk = tree.mass[k], y2 = norm2(y);
      mo.q[0] += mk * (3 * y.x * y.x - y2);
      mo.q[1] += mk * (3 * y.y * y.y - y2);
      mo.q[2] += mk * (3 * y.z * y.z - y2);
      mo.q[3] += mk * 3 * y.x * y.y;
      mo.q[4] += mk * 3 * y.x * y.z;
      mo.q[5] += mk * 3 * y.y * y.z;
    }
  }

  // From the children, with the parallel-axis theorem for Q.
  void internal_moments(std::uint32_t n) {
    const TreeNode& node = nodes[n];
    Moments& mo = moments[n];
    Vec3 mx{};
    mo.lower = moments[node.child].lower;
    mo.upper = moments[node.child].upper;
    for (std::uint32_t c = node.child; c < node.child + node.child_count; ++c) {
      const Moments& ch = moments[c];
      mo.mass += ch.mass;
      mx += ch.mass * ch.com;
      mo.max_softening = std::max(mo.max_softening, ch.max_softening);
      for (int d = 0; d < 3; ++d) {
        mo.lower[d] = std::min(mo.lower[d], ch.lower[d]);
        mo.upper[d] = std::max(mo.upper[d], ch.upper[d]);
      }
    }
    mo.com = mo.mass > 0 ? mx * (1.0 / mo.mass) : cube_centre[n];
    for (std::uint32_t c = node.child; c < node.child + node.child_count; ++c) {
      const Moments& ch = moments[c];
      const Vec3 y = ch.com - mo.com;
      const double mc = ch.mass, y2 = norm2(y);
      mo.q[0] += ch.q[0] + mc * (3 * y.x * y.x - y2);
      mo.q[1] += ch.q[1] + mc * (3 * y.y * y.y - y2);
      mo.q[2] += ch.q[2] + mc * (3 * y.z * y.z - y2);
      mo.q[3] += ch.q[3] + mc * 3 * y.x * y.y;
      mo.q[4] += ch.q[4] + mc * 3 * y.x * y.z;
      mo.q[5] += ch.q[5] + mc * 3 * y.y * y.z;
    }
  }

  void store(std::uint32_t n) {
    TreeNode& node = nodes[n];
    const Moments& mo = moments[n];
    node.com = mo.com;
    node.mass = static_cast<float>(mo.mass);
    node.max_softening = float_up(mo.max_softening);
    for (int d = 0; d < 3; ++d) {
      node.centre_offset[d] = static_cast<float>(cube_centre[n][d] - mo.com[d]);
      node.lower_offset[d] = float_down(mo.lower[d] - mo.com[d]);
      node.upper_offset[d] = float_up(mo.upper[d] - mo.com[d]);
    }
    for (int k = 0; k < 6; ++k) node.quadrupole[k] = static_cast<float>(mo.q[k]);
  }

  std::uint32_t allocate(std::uint32_t k) {
    const auto first = static_cast<std::uint32_t>(nodes.size());
    nodes.resize(first + k);
    moments.resize(first + k);
    cube_centre.resize(first + k);
    return first;
  }

  // Starts node n (already allocated) for the sorted particle range [b, e) at `level`; true
  // when it is a leaf.
  bool start(std::uint32_t n, std::uint32_t b, std::uint32_t e, int level, const Vec3& centre, double side) {
    TreeNode& node = nodes[n];
    node = TreeNode{};
    node.first = b;
    node.count = e - b;
    node.level = static_cast<std::uint8_t>(level);
    node.side = static_cast<float>(side);
    moments[n] = Moments{};
    cube_centre[n] = centre;
    depth = std::max(depth, level);
    return e - b <= static_cast<std::uint32_t>(options.max_leaf_size) || level >= options.max_depth ||
           tree.key[b] == tree.key[e - 1];
  }

  // The children of node n: their particle ranges [bound[c], bound[c + 1]) (keys are sorted,
  // so the octants at this level are consecutive runs) and cube centres, allocated after the
  // nodes there are; returns their number.
  int split(std::uint32_t n, std::uint32_t b, std::uint32_t e, int level, const Vec3& centre, double side,
            std::uint32_t (&bound)[9], Vec3 (&child_centre)[8]) {
    int nchild = 0;
    std::uint32_t s = b;
    const auto key_begin = tree.key.begin();
    const double q = 0.25 * side;
    for (int oct = 0; oct < 8 && s < e; ++oct) {
      const auto t = static_cast<std::uint32_t>(
          std::partition_point(key_begin + s, key_begin + e,
                               [&](std::uint64_t k) { return morton_octant(k, level) <= oct; }) -
          key_begin);
      if (t > s) {
        bound[nchild] = s;
        child_centre[nchild++] = {centre.x + ((oct & 4) ? q : -q), centre.y + ((oct & 2) ? q : -q),
                                  centre.z + ((oct & 1) ? q : -q)};
      }
      s = t;
    }
    bound[nchild] = e;
    nodes[n].child = allocate(static_cast<std::uint32_t>(nchild));
    nodes[n].child_count = static_cast<std::uint8_t>(nchild);
    return nchild;
  }

  // Fills node n (already allocated) for the sorted particle range [b, e) at `level`.
  void build(std::uint32_t n, std::uint32_t b, std::uint32_t e, int level, const Vec3& centre, double side) {
    if (start(n, b, e, level, centre, side)) {
      leaf_moments(n);
    } else {
      std::uint32_t bound[9];
      Vec3 child_centre[8];
      const int nchild = split(n, b, e, level, centre, side, bound, child_centre);
      const std::uint32_t first_child = nodes[n].child;
      for (int c = 0; c < nchild; ++c)
        build(first_child + static_cast<std::uint32_t>(c), bound[c], bound[c + 1], level + 1, child_centre[c],
              0.5 * side);
      internal_moments(n);
    }
    store(n);
  }

  // build() of the root with its children's subtrees on `threads` threads, each into arrays
  // of its own, spliced in the order build() lays them out (each subtree's nodes after its
  // elder sibling's): the same nodes, in the same places.
  void build_root_in_parallel(std::uint32_t e, const Vec3& centre, double side, int threads,
                              std::vector<Subtree>& parts) {
    if (start(0, 0, e, 0, centre, side)) {
      leaf_moments(0);
      store(0);
      return;
    }
    std::uint32_t bound[9];
    Vec3 child_centre[8];
    const int nchild = split(0, 0, e, 0, centre, side, bound, child_centre);
    parts.resize(8);
    int part_depth[8] = {0, 0, 0, 0, 0, 0, 0, 0};
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (int c = 0; c < nchild; ++c) {
      Subtree& part = parts[static_cast<std::size_t>(c)];
      part.nodes.clear();
      part.moments.clear();
      part.cube_centre.clear();
      Builder sub{options, tree, part.nodes, part.moments, part.cube_centre};
      sub.allocate(1);
      sub.build(0, bound[c], bound[c + 1], 1, child_centre[c], 0.5 * side);
      part_depth[c] = sub.depth;
    }
    // child c in slot 1 + c, its descendants (local index L >= 1) from `base` on
    std::size_t base = nodes.size();
    for (int c = 0; c < nchild; ++c) {
      const Subtree& part = parts[static_cast<std::size_t>(c)];
      const std::size_t count = part.nodes.size();
      nodes.resize(base + count - 1);
      const auto place = [&](std::uint32_t local) {
        return local == 0 ? static_cast<std::uint32_t>(1 + c) : static_cast<std::uint32_t>(base + local - 1);
      };
      for (std::uint32_t local = 0; local < count; ++local) {
        TreeNode node = part.nodes[local];
        if (node.child_count > 0) node.child = place(node.child);
        nodes[place(local)] = node;
      }
      moments[static_cast<std::size_t>(1 + c)] = part.moments[0];
      depth = std::max(depth, part_depth[c]);
      base += count - 1;
    }
    internal_moments(0);
    store(0);
  }
};

}  // namespace

Octree Octree::build(std::span<const Vec3> position, std::span<const double> mass,
                     std::span<const double> softening, const OctreeOptions& options,
                     const std::optional<Cube>& root) {
  Octree tree;
  tree.rebuild(position, mass, softening, options, root);
  return tree;
}

void Octree::rebuild(std::span<const Vec3> position_in, std::span<const double> mass_in,
                     std::span<const double> softening_in, const OctreeOptions& options,
                     const std::optional<Cube>& root_cube, std::span<const std::uint64_t> tie_id) {
  const std::size_t n = position_in.size();
  if (!tie_id.empty() && tie_id.size() != n)
    throw Error("Octree::build: " + std::to_string(n) + " positions but " + std::to_string(tie_id.size()) + " IDs");
  if (mass_in.size() != n || softening_in.size() != n)
    throw Error("Octree::build: " + std::to_string(n) + " positions but " + std::to_string(mass_in.size()) +
                " masses and " + std::to_string(softening_in.size()) + " softening lengths");
  if (n >= std::numeric_limits<std::uint32_t>::max() / 2)
    throw Error("Octree::build: " + std::to_string(n) + " particles on one rank is more than the tree indexes");
  if (options.max_leaf_size < 1 || options.max_depth < 0 || options.max_depth > kMortonBitsPerDim)
    throw Error("Octree::build: max_leaf_size must be >= 1 and max_depth in [0, 21]");
  // The checks, keys and copies run on OpenMP's threads (every particle on its own: the tree
  // does not depend on their number); a failed check is reported for the first such particle.
  const int threads = omp_get_max_threads();
  const auto bad_input = [&](std::size_t i) {
    return !is_finite(position_in[i]) || !(mass_in[i] >= 0) || !(softening_in[i] >= 0) ||
           !std::isfinite(mass_in[i]) || !std::isfinite(softening_in[i]);
  };
  std::size_t first_bad = n;
#pragma omp parallel for num_threads(threads) reduction(min : first_bad) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i)
    if (bad_input(i)) first_bad = std::min(first_bad, i);
  if (first_bad < n)
    throw Error("Octree::build: particle " + std::to_string(first_bad) +
                (is_finite(position_in[first_bad]) ? " has a negative or non-finite mass or softening"
                                                   : " has a non-finite position"));

  depth = 0;
  nodes.clear();
  key.resize(n);
  particle_index.resize(n);
  position.resize(n);
  mass.resize(n);
  softening.resize(n);
  if (n == 0) {
    root = root_cube ? *root_cube : Cube{};
    return;
  }
  root = root_cube ? *root_cube : bounding_cube(position_in);
  const Vec3 lower = root.centre - Vec3{1, 1, 1} * (0.5 * root.side);
  const double cells_per_length = kMortonCellsPerDim / root.side;

  std::size_t first_outside = n;
#pragma omp parallel for num_threads(threads) reduction(min : first_outside) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t cell[3];
    for (int d = 0; d < 3; ++d) {
      const double c = std::floor((position_in[i][d] - lower[d]) * cells_per_length);
      if (root_cube && (c < 0 || c >= kMortonCellsPerDim)) first_outside = std::min(first_outside, i);
      cell[d] = static_cast<std::uint32_t>(std::clamp(c, 0.0, static_cast<double>(kMortonCellsPerDim - 1)));
    }
    key[i] = morton_key(cell[0], cell[1], cell[2]);
    particle_index[i] = static_cast<std::uint32_t>(i);
  }
  if (first_outside < n)
    throw Error("Octree::build: particle " + std::to_string(first_outside) + " lies outside the given root cube");
  // The builder's working arrays, freed when the tree stands (the heap keeps their memory for
  // what follows: src/core/heap.hpp).
  BuildScratch scratch;
  radix_sort_by_key(key, particle_index, scratch.sort_keys, scratch.sort_index, threads, 3 * kMortonBitsPerDim);
  if (!tie_id.empty()) order_equal_keys_by_id(key, particle_index, tie_id);
#pragma omp parallel for num_threads(threads) if (n >= kThreadedLoopFrom)
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = particle_index[k];
    position[k] = position_in[i];
    mass[k] = mass_in[i];
    softening[k] = softening_in[i];
  }

  // An octree with leaves of up to L particles has ~2n/L nodes plus single-child chains.
  const std::size_t guess = 3 * n / static_cast<std::size_t>(options.max_leaf_size) + 64;
  nodes.reserve(guess);
  scratch.moments.reserve(guess);
  scratch.cube_centre.reserve(guess);
  Builder builder{options, *this, nodes, scratch.moments, scratch.cube_centre};
  builder.allocate(1);
  if (threads > 1 && n >= 65536)
    builder.build_root_in_parallel(static_cast<std::uint32_t>(n), root.centre, root.side, threads, scratch.parts);
  else
    builder.build(0, 0, static_cast<std::uint32_t>(n), 0, root.centre, root.side);
  depth = builder.depth;
}

std::vector<std::uint32_t> Octree::groups(std::uint32_t max_particles) const {
  std::vector<std::uint32_t> out;
  if (nodes.empty()) return out;
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const std::uint32_t n = stack.back();
    stack.pop_back();
    const TreeNode& node = nodes[n];
    if (node.count <= max_particles || node.is_leaf()) {
      out.push_back(n);
    } else {
      for (std::uint32_t c = node.child_count; c-- > 0;) stack.push_back(node.child + c);  // tree order
    }
  }
  return out;
}

}  // namespace gcturb::gravity
