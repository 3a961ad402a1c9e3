// Tree gravity against an O(N^2) direct sum (written here, double precision, the same
// spline softening with pair support max(h_i, h_j)): force errors within stated tolerances
// for both opening criteria, monopole and quadrupole; softened close pairs exact; momentum
// conservation reported; results independent of the thread count and of group size;
// degenerate inputs finite and fast.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "core/error.hpp"
#include "gravity/octree.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity.hpp"

namespace {

using gcturb::Vec3;
using namespace gcturb::gravity;

struct Set {
  std::vector<Vec3> x;
  std::vector<double> m, h;
  double G = 1;
};

struct Exact {
  std::vector<Vec3> a;
  std::vector<double> phi;
};

Exact direct_sum(const Set& s) {
  const std::size_t n = s.x.size();
  Exact e{std::vector<Vec3>(n), std::vector<double>(n, 0.0)};
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const Vec3 d = s.x[j] - s.x[i];
      const double r = norm(d), h = std::max(s.h[i], s.h[j]);
      e.a[i] += s.G * s.m[j] * spline_force_factor(r, h) * d;
      e.phi[i] -= s.G * s.m[j] * spline_potential_factor(r, h);
    }
  return e;
}

Set plummer(std::size_t n) {
  auto p = gcturb::bench::plummer_sphere(n, 3);
  return {p.position, p.mass, std::vector<double>(n, kSplineSupportPerPlummer * 0.01), 1.0};
}

// 8 clouds of 400 in the galactic-centre annulus, softening tied to a 32-neighbour radius
Set clumpy() {
  auto p = gcturb::bench::clumpy_galactic_centre(8, 400, 4);
  Set s{p.position, p.mass, gcturb::bench::neighbour_radii(p.position, 32), p.G};
  for (auto& h : s.h) h = std::max(h, kSplineSupportPerPlummer * 0.001);
  return s;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Errors {
  double median, p99, max;
};
Errors force_errors(const GravityField& f, const Exact& e) {
  std::vector<double> err(e.a.size());
  for (std::size_t i = 0; i < err.size(); ++i) err[i] = norm(f.acceleration[i] - e.a[i]) / norm(e.a[i]);
  return {percentile(err, 0.5), percentile(err, 0.99), *std::max_element(err.begin(), err.end())};
}

std::vector<double> magnitudes(const std::vector<Vec3>& a) {
  std::vector<double> m(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) m[i] = norm(a[i]);
  return m;
}

TreeGravityOptions barnes_hut(double theta, bool quadrupole = true) {
  TreeGravityOptions o;
  o.criterion.type = OpeningCriterion::Type::BarnesHut;
  o.criterion.error_tol_theta = theta;
  o.quadrupole = quadrupole;
  return o;
}
TreeGravityOptions relative(double alpha, bool quadrupole = true) {
  TreeGravityOptions o;
  o.criterion.type = OpeningCriterion::Type::Relative;
  o.criterion.error_tol_force_acc = alpha;
  o.quadrupole = quadrupole;
  return o;
}

// Relative criterion as in a run: old accelerations from a Barnes-Hut first step.
GravityField relative_force(const Octree& t, const Set& s, const TreeGravityOptions& o) {
  const auto first = tree_gravity(t, {}, s.G, barnes_hut(0.5, o.quadrupole));
  return tree_gravity(t, magnitudes(first.acceleration), s.G, o);
}

void report(const char* what, const Errors& e, const GravityField& f) {
  double ints = 0;
  for (auto c : f.interactions) ints += c;
  std::printf("  [%s] median %.2e p99 %.2e max %.2e, %.0f interactions per particle\n", what, e.median, e.p99,
              e.max, ints / static_cast<double>(f.interactions.size()));
}

class TreeGravityVsDirect : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plummer_ = new Set(plummer(3000));
    plummer_exact_ = new Exact(direct_sum(*plummer_));
    clumpy_ = new Set(clumpy());
    clumpy_exact_ = new Exact(direct_sum(*clumpy_));
  }
  static void TearDownTestSuite() {
    delete plummer_; delete plummer_exact_; delete clumpy_; delete clumpy_exact_;
  }
  static Set* plummer_;
  static Exact* plummer_exact_;
  static Set* clumpy_;
  static Exact* clumpy_exact_;
};
Set* TreeGravityVsDirect::plummer_ = nullptr;
Exact* TreeGravityVsDirect::plummer_exact_ = nullptr;
Set* TreeGravityVsDirect::clumpy_ = nullptr;
Exact* TreeGravityVsDirect::clumpy_exact_ = nullptr;

// Tolerances: about twice the errors measured when the tests were written, so that a real
// loss of accuracy fails them; the per-criterion numbers are printed.
TEST_F(TreeGravityVsDirect, BarnesHutOnPlummerSphere) {
  const Set& s = *plummer_;
  const Octree t = Octree::build(s.x, s.m, s.h);
  for (double theta : {0.3, 0.5, 0.7}) {
    const GravityField f = tree_gravity(t, {}, s.G, barnes_hut(theta));
    const Errors e = force_errors(f, *plummer_exact_);
    report(("plummer theta " + std::to_string(theta)).c_str(), e, f);
    EXPECT_LT(e.p99, 0.01 * theta * theta * theta / 0.125) << "theta " << theta;
    EXPECT_LT(e.median, 0.3 * e.p99 + 1e-6);
  }
}

TEST_F(TreeGravityVsDirect, RelativeCriterionOnPlummerSphere) {
  const Set& s = *plummer_;
  const Octree t = Octree::build(s.x, s.m, s.h);
  double last_p99 = 0;
  for (double alpha : {0.0025, 0.005, 0.01, 0.02}) {
    const GravityField f = relative_force(t, s, relative(alpha));
    const Errors e = force_errors(f, *plummer_exact_);
    report(("plummer ErrTolForceAcc " + std::to_string(alpha)).c_str(), e, f);
    EXPECT_LT(e.p99, alpha) << "alpha " << alpha;  // Gadget's aim: error ~ alpha
    EXPECT_GT(e.p99, last_p99);  // a looser criterion is less accurate
    last_p99 = e.p99;
  }
}

TEST_F(TreeGravityVsDirect, RelativeCriterionOnClumpyGalacticCentre) {
  const Set& s = *clumpy_;
  const Octree t = Octree::build(s.x, s.m, s.h);
  for (double alpha : {0.0025, 0.005, 0.01, 0.02}) {
    const GravityField f = relative_force(t, s, relative(alpha));
    const Errors e = force_errors(f, *clumpy_exact_);
    report(("clumpy ErrTolForceAcc " + std::to_string(alpha)).c_str(), e, f);
    EXPECT_LT(e.p99, alpha) << "alpha " << alpha;
  }
  // below 1% at the thesis's 0.005, with monopoles alone too
  const Errors mono = force_errors(relative_force(t, s, relative(0.005, false)), *clumpy_exact_);
  EXPECT_LT(mono.p99, 0.01);
}

TEST_F(TreeGravityVsDirect, QuadrupolesAreMoreAccurateThanMonopoles) {
  const Set& s = *clumpy_;
  const Octree t = Octree::build(s.x, s.m, s.h);
  // At theta 0.7 nodes inside the softening, used as softened monopoles (Gadget-2's
  // rule), limit what the quadrupoles of the other nodes gain.
  for (const auto& [theta, ratio] : {std::pair{0.5, 0.4}, std::pair{0.7, 0.9}}) {
    const Errors q = force_errors(tree_gravity(t, {}, s.G, barnes_hut(theta, true)), *clumpy_exact_);
    const Errors m = force_errors(tree_gravity(t, {}, s.G, barnes_hut(theta, false)), *clumpy_exact_);
    std::printf("  theta %.1f: p99 quadrupole %.2e, monopole %.2e; median %.2e, %.2e\n", theta, q.p99, m.p99,
                q.median, m.median);
    EXPECT_LT(q.p99, ratio * m.p99);
    EXPECT_LT(q.median, 0.6 * m.median);
  }
}

TEST_F(TreeGravityVsDirect, PotentialMatchesDirectSum) {
  for (const auto& [set, exact] : {std::pair{plummer_, plummer_exact_}, std::pair{clumpy_, clumpy_exact_}}) {
    const Octree t = Octree::build(set->x, set->m, set->h);
    const GravityField f = relative_force(t, *set, relative(0.005));
    std::vector<double> err(set->x.size());
    for (std::size_t i = 0; i < err.size(); ++i) err[i] = std::abs(f.potential[i] / exact->phi[i] - 1);
    std::printf("  potential: median %.2e p99 %.2e\n", percentile(err, 0.5), percentile(err, 0.99));
    // the opening criteria bound force errors; the potential sums the same nodes
    EXPECT_LT(percentile(err, 0.5), 5e-4);
    EXPECT_LT(percentile(err, 0.99), 5e-3);
  }
}

TEST_F(TreeGravityVsDirect, GroupSizeOneIsAPerParticleWalk) {
  const Set& s = *clumpy_;
  OctreeOptions leaf1;
  leaf1.max_leaf_size = 1;
  const Octree t = Octree::build(s.x, s.m, s.h, leaf1);
  TreeGravityOptions o = relative(0.005, false);
  o.max_group_size = 1;
  const GravityField f = relative_force(t, s, o);
  const Errors e = force_errors(f, *clumpy_exact_);
  report("per-particle walk, monopoles, leaf 1", e, f);
  EXPECT_LT(e.p99, 0.01);
}

TEST_F(TreeGravityVsDirect, MomentumIsNearlyConserved) {
  // The tree is not antisymmetric (Springel 2005 §3.1), so sum m a = 0 holds only to the
  // force error; report it relative to sum m |a|.
  for (const auto& [set, name] : {std::pair{plummer_, "plummer"}, std::pair{clumpy_, "clumpy"}}) {
    const Octree t = Octree::build(set->x, set->m, set->h);
    const GravityField f = relative_force(t, *set, relative(0.005));
    Vec3 p{};
    double scale = 0;
    for (std::size_t i = 0; i < set->x.size(); ++i) {
      p += set->m[i] * f.acceleration[i];
      scale += set->m[i] * norm(f.acceleration[i]);
    }
    std::printf("  %s: |sum m a| / sum m |a| = %.2e\n", name, norm(p) / scale);
    ::testing::Test::RecordProperty(std::string("momentum_") + name, std::to_string(norm(p) / scale));
    EXPECT_LT(norm(p) / scale, 1e-3);
  }
}

TEST_F(TreeGravityVsDirect, ThreadCountDoesNotChangeTheResult) {
  const Set& s = *clumpy_;
  const Octree t = Octree::build(s.x, s.m, s.h);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const GravityField one = relative_force(t, s, relative(0.005));
  omp_set_num_threads(2);
  const GravityField two = relative_force(t, s, relative(0.005));
  omp_set_num_threads(threads);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    ASSERT_EQ(one.acceleration[i], two.acceleration[i]) << i;
    ASSERT_EQ(one.potential[i], two.potential[i]) << i;
    ASSERT_EQ(one.interactions[i], two.interactions[i]) << i;
  }
}

TEST(TreeGravity, SoftenedClosePairsAreExact) {
  // Two particles at a separation inside the softening: the tree sums them directly with
  // the spline kernel, h = max(h_1, h_2), forces antisymmetric; at 1.5 h they are Newtonian.
  for (double r : {0.0, 0.05, 0.2, 0.45, 0.7, 0.99, 1.5}) {
    Set s{{Vec3{1, 2, 3}, Vec3{1 + r, 2, 3}}, {2.0, 3.0}, {0.5, 1.0}, 1.0};
    const Octree t = Octree::build(s.x, s.m, s.h);
    const GravityField f = tree_gravity(t, {}, 1.0, barnes_hut(0.5));
    const double fx = spline_force_factor(r, 1.0) * r;  // acceleration per unit source mass
    EXPECT_NEAR(f.acceleration[0].x, 3.0 * fx, 1e-5 * (3.0 * fx) + 1e-12) << r;
    EXPECT_NEAR(f.acceleration[1].x, -2.0 * fx, 1e-5 * (2.0 * fx) + 1e-12) << r;
    EXPECT_NEAR(2.0 * f.acceleration[0].x + 3.0 * f.acceleration[1].x, 0.0, 1e-6 * fx + 1e-12);
    EXPECT_NEAR(f.potential[0], -3.0 * spline_potential_factor(r, 1.0), 1e-5 * 3.0 * spline_potential_factor(r, 1.0));
    EXPECT_EQ(f.interactions[0], 1u);
  }
}

TEST(TreeGravity, NodesWithLargerSofteningAreOpenedOrSoftened) {
  // A target with tiny softening next to a clump of large-softening particles, a clump far
  // away: the tree matches the direct sum (the node test must not use a clump node
  // unsoftened inside its softening).
  Set s;
  gcturb::bench::Random rng(3);
  for (int k = 0; k < 200; ++k) {
    s.x.push_back(Vec3{0, 0, 0} + 0.3 * rng.in_unit_ball());
    s.m.push_back(1);
    s.h.push_back(2.0);
  }
  for (int k = 0; k < 200; ++k) {
    s.x.push_back(Vec3{20, 0, 0} + 0.3 * rng.in_unit_ball());
    s.m.push_back(1);
    s.h.push_back(0.01);
  }
  s.x.push_back({1.0, 0.2, 0}); s.m.push_back(1); s.h.push_back(0.001);
  const Exact e = direct_sum(s);
  const Octree t = Octree::build(s.x, s.m, s.h);
  for (const auto& o : {barnes_hut(0.7), relative(0.02)}) {
    const GravityField f = o.criterion.type == OpeningCriterion::Type::Relative ? relative_force(t, s, o)
                                                                               : tree_gravity(t, {}, s.G, o);
    const Errors err = force_errors(f, e);
    EXPECT_LT(err.max, 0.02);
    const std::size_t last = s.x.size() - 1;
    EXPECT_LT(norm(f.acceleration[last] - e.a[last]) / norm(e.a[last]), 0.005);
  }
}

TEST(TreeGravity, DegenerateInputsAreFiniteAndFast) {
  const auto start = std::chrono::steady_clock::now();
  // all particles at one point: no force, the softened potential of the others
  {
    Set s{std::vector<Vec3>(2000, Vec3{1, 1, 1}), std::vector<double>(2000, 1.0), std::vector<double>(2000, 0.1)};
    const Octree t = Octree::build(s.x, s.m, s.h);
    for (const auto& o : {barnes_hut(0.5), relative(0.005)}) {
      const GravityField f = tree_gravity(t, std::vector<double>(2000, 1.0), 1.0, o);
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        EXPECT_EQ(f.acceleration[i], Vec3{});
        EXPECT_NEAR(f.potential[i], -1999 * 2.8 / 0.1, 1e-3 * 1999 * 28);
      }
    }
  }
  // two coincident particles with zero softening among others: finite
  {
    Set s = plummer(500);
    s.x[1] = s.x[0];
    s.h[0] = s.h[1] = 0;
    const Octree t = Octree::build(s.x, s.m, s.h);
    const GravityField f = tree_gravity(t, {}, 1.0, barnes_hut(0.5));
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      EXPECT_TRUE(gcturb::is_finite(f.acceleration[i])) << i;
      EXPECT_TRUE(std::isfinite(f.potential[i])) << i;
    }
  }
  // one particle: nothing acts on it; no particle: nothing to do
  {
    Set s{{Vec3{5, 5, 5}}, {1.0}, {0.1}};
    const GravityField f = tree_gravity(Octree::build(s.x, s.m, s.h), {}, 1.0, relative(0.005));
    EXPECT_EQ(f.acceleration[0], Vec3{});
    EXPECT_EQ(f.potential[0], 0.0);
    EXPECT_EQ(f.interactions[0], 0u);
    const GravityField none = tree_gravity(Octree::build({}, {}, {}), {}, 1.0, relative(0.005));
    EXPECT_TRUE(none.acceleration.empty());
  }
  // massless particles feel the others and exert nothing
  {
    Set s = plummer(300);
    for (std::size_t i = 150; i < 300; ++i) s.m[i] = 0;
    const Exact e = direct_sum(s);
    const GravityField f = tree_gravity(Octree::build(s.x, s.m, s.h), {}, 1.0, barnes_hut(0.3));
    EXPECT_LT(force_errors(f, e).p99, 1e-3);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 20.0);
}

TEST(TreeGravity, BadArgumentsThrow) {
  Set s = plummer(100);
  const Octree t = Octree::build(s.x, s.m, s.h);
  EXPECT_THROW(tree_gravity(t, std::vector<double>(5, 1.0), 1.0, relative(0.005)), gcturb::Error);
  EXPECT_THROW(tree_gravity(t, {}, 1.0, barnes_hut(0.0)), gcturb::Error);
  EXPECT_THROW(tree_gravity(t, std::vector<double>(100, 1.0), 1.0, relative(-1)), gcturb::Error);
  TreeGravityOptions o = relative(0.005);
  o.max_group_size = 0;
  EXPECT_THROW(tree_gravity(t, {}, 1.0, o), gcturb::Error);
}

}  // namespace
