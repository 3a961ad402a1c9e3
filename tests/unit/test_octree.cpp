// Octree construction: every node's moments equal the sums over its particles, the nodes
// partition the particles into contiguous ranges, extents contain their particles, the
// neighbour range search finds exactly the brute-force set, and degenerate inputs (one
// point, coincident particles, one particle, none) build a finite tree.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <omp.h>
#include <string>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "core/error.hpp"
#include "gravity/octree.hpp"

namespace {

using gcturb::Vec3;
using gcturb::gravity::Octree;
using gcturb::gravity::OctreeOptions;
using gcturb::gravity::TreeNode;

struct Set {
  std::vector<Vec3> x;
  std::vector<double> m, h;
};

Set clumpy(int clouds, int per_cloud) {
  auto s = gcturb::bench::clumpy_galactic_centre(clouds, per_cloud, 11);
  Set out{s.position, s.mass, std::vector<double>(s.position.size())};
  gcturb::bench::Random rng(5);
  for (std::size_t i = 0; i < out.x.size(); ++i) {
    out.m[i] = 50 + 100 * rng.uniform();  // unequal masses exercise the weighting
    out.h[i] = 0.01 + rng.uniform();
  }
  return out;
}

// Checks every structural invariant; returns the number of leaves.
int check_tree(const Octree& t, const Set& s, const OctreeOptions& opt) {
  const std::size_t n = s.x.size();
  EXPECT_EQ(t.size(), n);
  // particle_index is a permutation and the tree-order copies match it
  std::vector<std::uint32_t> seen(t.particle_index);
  std::sort(seen.begin(), seen.end());
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(seen[k], k);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(t.position[k], s.x[t.particle_index[k]]);
    EXPECT_EQ(t.mass[k], s.m[t.particle_index[k]]);
  }
  int leaves = 0;
  for (std::size_t n_i = 0; n_i < t.nodes.size(); ++n_i) {
    const TreeNode& node = t.nodes[n_i];
    EXPECT_LE(node.level, 21);
    // moments against direct sums over the node's particle range
    double m = 0, hmax = 0;
    Vec3 mx{};
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
      m += t.mass[k];
      mx += t.mass[k] * t.position[k];
      hmax = std::max(hmax, t.softening[k]);
    }
    const Vec3 com = mx * (1.0 / m);
    EXPECT_NEAR(node.mass, m, 1e-6 * m);
    EXPECT_NEAR(norm(node.com - com), 0.0, 1e-9 * (1 + norm(com)));
    EXPECT_GE(node.max_softening, hmax);
    EXPECT_LE(node.max_softening, hmax * (1 + 1e-6));
    double q[6] = {0, 0, 0, 0, 0, 0}, qscale = 0;
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
      const Vec3 y = t.position[k] - com;
      const double mk = t.mass[k], y2 = norm2(y);
      q[0] += mk * (3 * y.x * y.x - y2); q[1] += mk * (3 * y.y * y.y - y2); q[2] += mk * (3 * y.z * y.z - y2);
      q[3] += mk * 3 * y.x * y.y; q[4] += mk * 3 * y.x * y.z; q[5] += mk * 3 * y.y * y.z;
      qscale += 3 * mk * y2;
    }
    for (int c = 0; c < 6; ++c) EXPECT_NEAR(node.quadrupole[c], q[c], 1e-5 * qscale + 1e-30);
    // the bounding box holds every particle and each lies in the node's cube
    const Vec3 lo = node.lower(), hi = node.upper(), centre = node.centre();
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
      for (int d = 0; d < 3; ++d) {
        EXPECT_LE(lo[d], t.position[k][d]);
        EXPECT_GE(hi[d], t.position[k][d]);
        EXPECT_LE(std::abs(t.position[k][d] - centre[d]), 0.5 * node.side * (1 + 1e-6));
      }
    // children partition the parent's range, in order, one level down, half the side
    if (node.is_leaf()) {
      ++leaves;
      EXPECT_TRUE(node.count <= static_cast<std::uint32_t>(opt.max_leaf_size) || node.level == opt.max_depth ||
                  t.key[node.first] == t.key[node.first + node.count - 1]);
    } else {
      std::uint32_t next = node.first;
      for (std::uint32_t c = node.child; c < node.child + node.child_count; ++c) {
        EXPECT_GT(c, n_i);
        EXPECT_EQ(t.nodes[c].first, next);
        EXPECT_GT(t.nodes[c].count, 0u);
        EXPECT_EQ(t.nodes[c].level, node.level + 1);
        EXPECT_FLOAT_EQ(t.nodes[c].side, 0.5f * node.side);
        next += t.nodes[c].count;
      }
      EXPECT_EQ(next, node.first + node.count);
    }
  }
  return leaves;
}

TEST(Octree, MomentsAndRangesMatchParticleSums) {
  const Set s = clumpy(12, 250);
  for (int leaf : {1, 8, 16}) {
    OctreeOptions opt;
    opt.max_leaf_size = leaf;
    const Octree t = Octree::build(s.x, s.m, s.h, opt);
    ASSERT_FALSE(t.nodes.empty());
    EXPECT_EQ(t.nodes[0].count, s.x.size());
    EXPECT_GT(check_tree(t, s, opt), 0);
  }
}

TEST(Octree, GroupsCoverEveryParticleOnceInOrder) {
  const Set s = clumpy(5, 400);
  const Octree t = Octree::build(s.x, s.m, s.h);
  for (std::uint32_t g : {1u, 32u, 128u, 100000u}) {
    std::uint32_t next = 0;
    for (std::uint32_t n : t.groups(g)) {
      EXPECT_EQ(t.nodes[n].first, next);
      EXPECT_TRUE(t.nodes[n].count <= g || t.nodes[n].is_leaf());
      next += t.nodes[n].count;
    }
    EXPECT_EQ(next, s.x.size());
  }
}

TEST(Octree, RangeSearchFindsExactlyTheNeighbours) {
  const Set s = clumpy(3, 500);
  const Octree t = Octree::build(s.x, s.m, s.h);
  gcturb::bench::Random rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 x = s.x[static_cast<std::size_t>(rng.uniform() * static_cast<double>(s.x.size()))];
    const double r = 0.5 + 5 * rng.uniform();
    std::vector<std::uint32_t> found, expect;
    t.for_each_particle_within(x, r, [&](std::uint32_t k) { found.push_back(t.particle_index[k]); });
    for (std::size_t i = 0; i < s.x.size(); ++i)
      if (norm2(s.x[i] - x) <= r * r) expect.push_back(static_cast<std::uint32_t>(i));
    std::sort(found.begin(), found.end());
    EXPECT_EQ(found, expect);
  }
}

TEST(Octree, GivenRootCubeIsUsedAndChecked) {
  const Set s = clumpy(2, 100);
  const gcturb::gravity::Cube cube{{0, 0, 0}, 1024};
  const Octree t = Octree::build(s.x, s.m, s.h, {}, cube);
  EXPECT_EQ(t.root.side, 1024);
  EXPECT_FLOAT_EQ(t.nodes[0].side, 1024.0f);
  const gcturb::gravity::Cube small{{0, 0, 0}, 1};
  EXPECT_THROW(Octree::build(s.x, s.m, s.h, {}, small), gcturb::Error);
}

TEST(Octree, BadInputThrows) {
  std::vector<Vec3> x{{0, 0, 0}, {1, 1, 1}};
  std::vector<double> m{1, 1}, h{0.1, 0.1};
  EXPECT_THROW(Octree::build(x, std::vector<double>{1}, h), gcturb::Error);
  x[1].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Octree::build(x, m, h), gcturb::Error);
  x[1].y = 1;
  m[0] = -1;
  EXPECT_THROW(Octree::build(x, m, h), gcturb::Error);
  OctreeOptions bad;
  bad.max_leaf_size = 0;
  m[0] = 1;
  EXPECT_THROW(Octree::build(x, m, h, bad), gcturb::Error);
}

TEST(Octree, DegenerateInputsBuildFiniteTrees) {
  // all particles at one point: one leaf, however many
  {
    Set s{std::vector<Vec3>(1000, Vec3{3, -2, 7}), std::vector<double>(1000, 1.0), std::vector<double>(1000, 0.1)};
    const Octree t = Octree::build(s.x, s.m, s.h);
    ASSERT_EQ(t.nodes.size(), 1u);
    EXPECT_TRUE(t.nodes[0].is_leaf());
    EXPECT_EQ(t.nodes[0].count, 1000u);
    check_tree(t, s, {});
  }
  // a tight pair inside a wide set: the depth stops at the key resolution
  {
    Set s = clumpy(2, 50);
    s.x.push_back(s.x[0]);  // a coincident pair
    s.x.push_back(s.x[1] + Vec3{1e-13, 0, 0});  // closer than the finest cell
    for (int k = 0; k < 2; ++k) { s.m.push_back(1.0); s.h.push_back(0.1); }
    OctreeOptions opt;
    opt.max_leaf_size = 1;
    const Octree t = Octree::build(s.x, s.m, s.h, opt);
    EXPECT_LE(t.depth, 21);
    check_tree(t, s, opt);
  }
  // a depth cap below the key resolution
  {
    const Set s = clumpy(4, 100);
    OctreeOptions opt;
    opt.max_leaf_size = 1;
    opt.max_depth = 3;
    const Octree t = Octree::build(s.x, s.m, s.h, opt);
    EXPECT_LE(t.depth, 3);
    check_tree(t, s, opt);
  }
  // one particle, and none
  {
    Set s{{Vec3{1, 2, 3}}, {2.0}, {0.1}};
    const Octree t = Octree::build(s.x, s.m, s.h);
    ASSERT_EQ(t.nodes.size(), 1u);
    EXPECT_EQ(t.nodes[0].com, (Vec3{1, 2, 3}));
    const Octree e = Octree::build({}, {}, {});
    EXPECT_TRUE(e.nodes.empty());
    EXPECT_TRUE(e.groups(32).empty());
    int calls = 0;
    e.for_each_particle_within({0, 0, 0}, 1.0, [&](std::uint32_t) { ++calls; });
    EXPECT_EQ(calls, 0);
  }
}

// A rebuild reuses the tree's arrays: from a larger set to
// a smaller one and back, every node must equal that of a fresh build bit for bit.
TEST(Octree, RebuildReusesTheTree) {
  const Set a = clumpy(3, 200), b = clumpy(2, 150);
  Octree t;
  for (const Set* s : {&a, &b, &a}) {
    t.rebuild(s->x, s->m, s->h);
    check_tree(t, *s, {});
    const Octree fresh = Octree::build(s->x, s->m, s->h);
    ASSERT_EQ(t.nodes.size(), fresh.nodes.size());
    for (std::size_t n = 0; n < t.nodes.size(); ++n) {
      const TreeNode &x = t.nodes[n], &y = fresh.nodes[n];
      EXPECT_EQ(x.com, y.com);
      EXPECT_EQ(x.count, y.count);
      EXPECT_EQ(x.mass, y.mass);
      EXPECT_EQ(x.max_softening, y.max_softening);
      for (int k = 0; k < 6; ++k) EXPECT_EQ(x.quadrupole[k], y.quadrupole[k]) << "node " << n;
      for (int d = 0; d < 3; ++d) {
        EXPECT_EQ(x.lower_offset[d], y.lower_offset[d]);
        EXPECT_EQ(x.upper_offset[d], y.upper_offset[d]);
      }
    }
  }
}

TEST(Octree, ThreadsBuildTheSameTree) {
  // The checks, keys, sort, copies and the root's subtrees run on OpenMP's threads: the
  // same tree, node for node, on any number of them (the set is above the size from which
  // the build shares its work).
  const Set s = clumpy(40, 2500);
  ASSERT_GE(s.x.size(), 65536u);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const Octree one = Octree::build(s.x, s.m, s.h);
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    const Octree many = Octree::build(s.x, s.m, s.h);
    ASSERT_EQ(many.depth, one.depth);
    ASSERT_EQ(many.particle_index, one.particle_index);
    ASSERT_EQ(many.nodes.size(), one.nodes.size());
    for (std::size_t n = 0; n < one.nodes.size(); ++n) {
      const TreeNode &x = many.nodes[n], &y = one.nodes[n];
      ASSERT_EQ(x.com, y.com) << "node " << n << ", " << threads << " threads";
      ASSERT_EQ(x.first, y.first);
      ASSERT_EQ(x.count, y.count);
      ASSERT_EQ(x.child, y.child) << "node " << n;
      ASSERT_EQ(x.child_count, y.child_count);
      ASSERT_EQ(x.level, y.level);
      ASSERT_EQ(x.mass, y.mass);
      ASSERT_EQ(x.side, y.side);
      ASSERT_EQ(x.max_softening, y.max_softening);
      for (int k = 0; k < 6; ++k) ASSERT_EQ(x.quadrupole[k], y.quadrupole[k]);
      for (int d = 0; d < 3; ++d) {
        ASSERT_EQ(x.centre_offset[d], y.centre_offset[d]);
        ASSERT_EQ(x.lower_offset[d], y.lower_offset[d]);
        ASSERT_EQ(x.upper_offset[d], y.upper_offset[d]);
      }
    }
    check_tree(many, s, {});
  }
  // a bad particle is named, the first of several, whichever thread met it
  Set bad = s;
  bad.m[90000] = -1;
  bad.x[70000].z = std::numeric_limits<double>::infinity();
  try {
    Octree::build(bad.x, bad.m, bad.h);
    ADD_FAILURE() << "no error";
  } catch (const gcturb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 70000 has a non-finite position"), std::string::npos) << e.what();
  }
  omp_set_num_threads(before);
}

}  // namespace
