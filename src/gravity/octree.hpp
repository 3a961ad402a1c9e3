// The octree over a rank's particles (Barnes & Hut 1986; Springel 2005 §3.1): one tree that
// gravity walks and the SPH neighbour search reuses. Particles are sorted along the Morton
// curve of the root cube, so every node is a contiguous range [first, first + count) of the
// tree's particle arrays, with its tight bounding box. The children of a node are stored
// together, after it. The depth is capped at 21 levels (the key resolution): particles that
// share a finest cell end in one leaf, however many.
//
// Towards MPI: when every rank builds with the same root cube (the global box of
// domain::global_bounding_box), the nodes of all ranks are cells of one global octree, so a
// top-level tree shared by all ranks is a set of these cells, and a remote cell's multipole
// is a TreeNode record that can be sent as it is.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/vec3.hpp"

namespace gcturb::gravity {

struct OctreeOptions {
  // A node with at most this many particles is a leaf (Gadget-2 uses 1). Larger buckets
  // make a shallower tree and a cheaper walk at the price of more particle interactions;
  // 16 was the fastest at equal force error in bench/gravity.
  int max_leaf_size = 16;
  int max_depth = 21;  // levels below the root; at most 21 (the Morton key resolution)
};

struct Cube {
  Vec3 centre;
  double side = 0;
};

// One node: everything the walk and the neighbour search read, in two adjacent cache
// lines. The children of a node are consecutive nodes [child, child + child_count), so a
// walk pushes them without touching them, and they sit together in memory.
struct alignas(128) TreeNode {
  Vec3 com;                 // centre of mass (the cube's centre for a massless node)
  float mass = 0;           // total mass
  float side = 0;           // l: side of the node's cube (Springel 2005 eq. 18)
  float max_softening = 0;  // largest spline support h of the node's particles
  float centre_offset[3] = {0, 0, 0};  // geometric centre of the cube minus com
  // Traceless quadrupole about the centre of mass, Q_ab = sum m (3 y_a y_b - y^2 delta_ab)
  // with y = x - com, in the order xx yy zz xy xz yz: the potential at d from the com is
  // -G [M/|d| + Q_ab d_a d_b / (2 |d|^5)] (Springel et al. 2001, eq. 3).
  float quadrupole[6] = {0, 0, 0, 0, 0, 0};
  // Tight bounding box of the particles, as offsets from com rounded outwards.
  float lower_offset[3] = {0, 0, 0}, upper_offset[3] = {0, 0, 0};
  std::uint32_t first = 0;       // first particle, tree order
  std::uint32_t count = 0;       // number of particles
  std::uint32_t child = 0;       // first child
  std::uint8_t child_count = 0;  // 0 for a leaf
  std::uint8_t level = 0;        // 0 for the root
  std::uint16_t unused = 0;

  bool is_leaf() const { return child_count == 0; }
  Vec3 centre() const { return {com.x + centre_offset[0], com.y + centre_offset[1], com.z + centre_offset[2]}; }
  Vec3 lower() const { return {com.x + lower_offset[0], com.y + lower_offset[1], com.z + lower_offset[2]}; }
  Vec3 upper() const { return {com.x + upper_offset[0], com.y + upper_offset[1], com.z + upper_offset[2]}; }
};
static_assert(sizeof(TreeNode) == 128);

class Octree {
 public:
  // Builds the tree over the particles. softening[i] is particle i's spline support h
  // (2.8 x its Plummer-equivalent softening; softening.hpp). `root`: the cube to subdivide
  // (the global domain under MPI); by default the smallest cube around the particles.
  // Throws gcturb::Error for non-finite positions, negative masses or softenings,
  // mismatched array sizes, or particles outside a given root cube.
  static Octree build(std::span<const Vec3> position, std::span<const double> mass,
                      std::span<const double> softening, const OctreeOptions& options = {},
                      const std::optional<Cube>& root = std::nullopt);
  // The same into this tree, reusing its arrays. tie_id (empty, or one per particle):
  // particles of equal Morton key in the order of these IDs rather than in input order, so
  // that the tree does not depend on the input order at all.
  void rebuild(std::span<const Vec3> position, std::span<const double> mass, std::span<const double> softening,
               const OctreeOptions& options = {}, const std::optional<Cube>& root = std::nullopt,
               std::span<const std::uint64_t> tie_id = {});

  std::size_t size() const { return particle_index.size(); }

  // Nodes with at most max_particles particles whose parent has more (or leaves that
  // exceed it, at the depth cap): disjoint ranges that cover every particle, in tree order.
  // These are the target groups of group walks (gravity, SPH neighbour search).
  std::vector<std::uint32_t> groups(std::uint32_t max_particles) const;

  // Calls f(k) for every tree-order particle k with |position[k] - x| <= radius.
  template <class F>
  void for_each_particle_within(const Vec3& x, double radius, F&& f) const;

  Cube root;
  int depth = 0;                // deepest level present
  std::vector<TreeNode> nodes;  // node 0 is the root (an empty tree has no nodes)
  // Per particle, in tree order:
  std::vector<std::uint32_t> particle_index;  // tree order -> index in the input arrays
  std::vector<std::uint64_t> key;             // Morton key in the root cube
  std::vector<Vec3> position;
  std::vector<double> mass;
  std::vector<double> softening;
};

template <class F>
void Octree::for_each_particle_within(const Vec3& x, double radius, F&& f) const {
  if (nodes.empty()) return;
  const double r2max = radius * radius;
  std::uint32_t stack[8 * 24];  // at most 7 siblings wait per level, 22 levels
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const TreeNode& node = nodes[stack[--top]];
    const Vec3 lo = node.lower(), hi = node.upper();
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = x[k] < lo[k] ? lo[k] - x[k] : (x[k] > hi[k] ? x[k] - hi[k] : 0.0);
      d2 += d * d;
    }
    if (d2 > r2max) continue;
    if (node.is_leaf()) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
        if (norm2(position[k] - x) <= r2max) f(k);
    } else {
      for (std::uint32_t c = 0; c < node.child_count; ++c) stack[top++] = node.child + c;
    }
  }
}

}  // namespace gcturb::gravity
