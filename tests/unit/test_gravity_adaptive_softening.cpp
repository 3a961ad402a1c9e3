// Adaptive gas softening (ADAPTIVE_GRAVSOFT=1; Gadget-2 ADAPTIVE_GRAVSOFT_FORGAS, thesis
// §2.2.1): supports max(h_i, 2.8 SofteningGas) that differ from particle to particle. The
// pair kernel uses max(h_i, h_j), so forces are antisymmetric: momentum is conserved to
// round-off by direct summation, and by the tree for an isolated pair; the tree (and
// TreePM) with unequal supports stays within its error of the direct sum, since its opening
// rules open nodes holding a support larger than a target's within reach.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity.hpp"

namespace {

using gcturb::ParticleStore;
using gcturb::Vec3;
using namespace gcturb::gravity;

TEST(AdaptiveGasSoftening, SupportIsTheSmoothingLengthAboveTheFloor) {
  EXPECT_DOUBLE_EQ(adaptive_gas_support(0.5, 0.1), 0.5);
  EXPECT_DOUBLE_EQ(adaptive_gas_support(0.1, 0.1), 0.28);
}

TEST(AdaptiveGasSoftening, UnequalSupportsConserveMomentum) {
  auto p = gcturb::bench::clumpy_galactic_centre(6, 400, 5);
  const std::size_t n = p.position.size();
  // gas-like supports: a 32-neighbour radius (varies by 10x and more), floor 2.8 x 1e-3
  std::vector<double> h = gcturb::bench::neighbour_radii(p.position, 32);
  for (double& x : h) x = adaptive_gas_support(x, 1e-3);
  const auto [hmin, hmax] = std::minmax_element(h.begin(), h.end());
  ParticleStore d;
  d.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    d.position[i] = p.position[i];
    d.mass[i] = p.mass[i];
    d.id[i] = i + 1;
  }
  direct_summation(d, h, p.G, MPI_COMM_SELF);
  Vec3 total{};
  double scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    total += p.mass[i] * d.gravity_acceleration[i];
    scale += p.mass[i] * norm(d.gravity_acceleration[i]);
  }
  std::printf("supports %.3g .. %.3g; direct: |sum m a| / sum |m a| = %.2e\n", *hmin, *hmax, norm(total) / scale);
  EXPECT_LT(norm(total) / scale, 1e-12);  // round-off of the double-precision sum
  // the tree with unequal supports, against the direct sum
  TreeGravityOptions o;
  std::vector<double> old(n);
  for (std::size_t i = 0; i < n; ++i) old[i] = norm(d.gravity_acceleration[i]);
  const GravityField t = tree_gravity(Octree::build(p.position, p.mass, h), old, p.G, o);
  std::vector<double> e;
  Vec3 tree_total{};
  for (std::size_t i = 0; i < n; ++i) {
    e.push_back(norm(t.acceleration[i] - d.gravity_acceleration[i]) / norm(d.gravity_acceleration[i]));
    tree_total += p.mass[i] * t.acceleration[i];
  }
  std::sort(e.begin(), e.end());
  std::printf("tree (ErrTolForceAcc 0.005): p99 %.2e, |sum m a| / sum |m a| = %.2e\n", e[e.size() * 99 / 100],
              norm(tree_total) / scale);
  EXPECT_LT(e[e.size() * 99 / 100], 0.01);  // p99 < 1%, as for equal supports
}

TEST(AdaptiveGasSoftening, TreePairWithUnequalSupportsIsAntisymmetric) {
  // two particles at r inside the larger support only: both feel the kernel of h = 0.5
  const std::vector<Vec3> x{{0, 0, 0}, {0.3, 0.1, -0.05}};
  const std::vector<double> m{1.0, 3.0}, h{0.05, 0.5};
  const GravityField t = tree_gravity(Octree::build(x, m, h), {}, 1.0, TreeGravityOptions{});
  const Vec3 p = m[0] * t.acceleration[0] + m[1] * t.acceleration[1];
  EXPECT_LT(norm(p), 1e-6 * m[0] * norm(t.acceleration[0]));  // single-precision kernel
  const double r = norm(x[1] - x[0]);
  EXPECT_NEAR(norm(t.acceleration[0]), m[1] * spline_force_factor(r, 0.5) * r, 1e-6 * norm(t.acceleration[0]));
}

}  // namespace
