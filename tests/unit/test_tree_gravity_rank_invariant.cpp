// TreeGravityOptions::rank_invariant (tree_gravity_replicated.hpp): on 1, 2, 3 and 4 ranks
// (sub-communicators of one mpirun -np 4 job) the forces, potentials and interaction counts
// of a clumpy set are bit for bit those of one rank, however the particles are placed
// (decomposed, or dealt at random), on the first step (Barnes-Hut) and after it (relative
// criterion), for all targets and for a subset; the forces still meet the accuracy bounds
// of test_tree_gravity_mpi.cpp against direct summation; remove_net_force with exact sums
// is rank-count invariant too. And the exact accumulator (domain/exact_sum.hpp): exact
// cancellation, any term order, any split over ranks.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "domain/decomposition.hpp"
#include "domain/exact_sum.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/net_force.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"
#include "mpi_test_support.hpp"

namespace {

using gcturb::ParticleStore;
using gcturb::Vec3;
using namespace gcturb::gravity;

using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;

// 10 clouds of 500 in the galactic-centre annulus, softening tied to a 32-neighbour radius
// with a floor (adaptive gas softening); IDs scrambled so that ID order is not input order.
// coincident: 300 more particles, each at the position of another with half its mass (equal
// Morton keys: their order in a leaf, so the leaf's moments, then follows the IDs).
ParticleStore clumpy(double& G, bool coincident = false) {
  auto p = gcturb::bench::clumpy_galactic_centre(10, 500, 4);
  G = p.G;
  if (coincident)
    for (std::size_t i = 0; i < 300; ++i) {
      p.position.push_back(p.position[i * 13]);
      p.mass.push_back(0.5 * p.mass[i * 13]);
    }
  std::vector<double> h = gcturb::bench::neighbour_radii(p.position, 32);
  ParticleStore s;
  const std::size_t n = p.position.size();
  s.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.position[i] = p.position[i];
    s.mass[i] = p.mass[i];
    s.id[i] = (static_cast<std::uint64_t>(i) * 2654435761u) % 4294967296u + 1;
    s.type[i] = 0;
    s.smoothing_length[i] = std::max(h[i], kSplineSupportPerPlummer * 0.001);
  }
  return s;
}

struct Result {
  double a[3], phi;
  std::uint32_t interactions;
  bool operator==(const Result& o) const { return std::memcmp(this, &o, sizeof(Result)) == 0; }
};
using Field = std::map<std::uint64_t, Result>;

Field gather(const ParticleStore& local, const std::vector<std::uint32_t>& interactions, MPI_Comm comm) {
  struct Row { std::uint64_t id; Result r; };
  std::vector<Row> mine(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) {
    mine[i] = Row{};  // padding bytes zero: rows are compared as bytes
    mine[i].id = local.id[i];
    const Vec3& a = local.gravity_acceleration[i];
    mine[i].r.a[0] = a.x; mine[i].r.a[1] = a.y; mine[i].r.a[2] = a.z;
    mine[i].r.phi = local.potential[i];
    mine[i].r.interactions = interactions.empty() ? 0u : interactions[i];
  }
  const int ranks = comm_size(comm), bytes = static_cast<int>(mine.size() * sizeof(Row));
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<Row> all(static_cast<std::size_t>(offsets[ranks - 1] + counts[ranks - 1]) / sizeof(Row));
  MPI_Allgatherv(mine.data(), bytes, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, comm);
  Field out;
  for (const Row& r : all) out[r.id] = r.r;
  return out;
}

enum class Placement { Decomposed, Scrambled };
enum class Step { First, Relative, RelativeSubset, NetForceRemoved };

bool in_subset(std::uint64_t id) { return id % 7 == 0; }

struct Outcome {
  Field tree, exact;
};

// The set on the first `ranks` world ranks, placed as asked; rank-invariant tree forces
// (and direct ones), gathered on every world rank.
Outcome run(const ParticleStore& all, double G, int ranks, Placement placement, Step step) {
  const int world_rank = comm_rank(MPI_COMM_WORLD);
  MPI_Comm comm;
  MPI_Comm_split(MPI_COMM_WORLD, world_rank < ranks ? 0 : MPI_UNDEFINED, world_rank, &comm);
  ParticleStore local, exact_local;
  std::vector<std::uint32_t> interactions;
  if (comm != MPI_COMM_NULL) {
    const int rank = comm_rank(comm);
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < all.size(); ++i) {
      const int owner = placement == Placement::Scrambled ? static_cast<int>((i * 7919 + 5) % 97) % ranks : 0;
      if (owner == rank) mine.push_back(i);
    }
    local = all;
    local.permute(mine);
    if (placement == Placement::Decomposed) gcturb::domain::decompose(local, {}, comm);
    const std::vector<double> h = local.smoothing_length;
    direct_summation(local, h, G, comm);
    exact_local = local;
    std::vector<double> old;
    if (step != Step::First)
      for (const Vec3& a : local.gravity_acceleration) old.push_back(norm(a));
    std::vector<std::uint8_t> active;
    if (step == Step::RelativeSubset)
      for (std::uint64_t id : local.id) active.push_back(in_subset(id) ? 1 : 0);
    TreeGravityOptions options;
    options.rank_invariant = true;
    interactions = tree_gravity_mpi(local, h, old, G, options, comm, nullptr, nullptr, active);
    if (step == Step::NetForceRemoved) remove_net_force(local.mass, local.gravity_acceleration, comm, true);
    MPI_Comm_free(&comm);
  }
  return {gather(local, interactions, MPI_COMM_WORLD), gather(exact_local, {}, MPI_COMM_WORLD)};
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

double relative_error(const Result& x, const Result& e) {
  const double d[3] = {x.a[0] - e.a[0], x.a[1] - e.a[1], x.a[2] - e.a[2]};
  return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) /
         std::sqrt(e.a[0] * e.a[0] + e.a[1] * e.a[1] + e.a[2] * e.a[2]);
}

void check(Placement placement, Step step, const char* name, bool coincident = false) {
  double G = 1;
  const ParticleStore all = clumpy(G, coincident);
  const Outcome one = run(all, G, 1, Placement::Decomposed, step);
  std::vector<double> err;
  for (const auto& [id, e] : one.exact)
    if (step != Step::RelativeSubset || in_subset(id)) err.push_back(relative_error(one.tree.at(id), e));
  const double median = percentile(err, 0.5), p99 = percentile(err, 0.99);
  if (comm_rank(MPI_COMM_WORLD) == 0) std::printf("%-34s 1 rank: median %.2e  p99 %.2e\n", name, median, p99);
  // the accuracy bounds of test_tree_gravity_mpi.cpp (ErrTolForceAcc 0.005, ErrTolTheta 0.5)
  EXPECT_LT(p99, 0.01) << name;
  EXPECT_LT(median, 0.003) << name;
  for (int k = 2; k <= std::min(4, comm_size(MPI_COMM_WORLD)); ++k) {
    const Outcome r = run(all, G, k, placement, step);
    std::size_t differ = 0;
    for (const auto& [id, x] : one.tree) differ += !(r.tree.at(id) == x);
    if (comm_rank(MPI_COMM_WORLD) == 0)
      std::printf("%-34s %d ranks: %zu of %zu particles differ from 1 rank\n", name, k, differ, one.tree.size());
    EXPECT_EQ(differ, 0u) << name << " on " << k << " ranks";
  }
}

TEST(TreeGravityRankInvariant, FirstStepDecomposed) { check(Placement::Decomposed, Step::First, "first step, decomposed"); }
TEST(TreeGravityRankInvariant, RelativeDecomposed) { check(Placement::Decomposed, Step::Relative, "relative, decomposed"); }
TEST(TreeGravityRankInvariant, RelativeScrambled) { check(Placement::Scrambled, Step::Relative, "relative, scrambled"); }
TEST(TreeGravityRankInvariant, CoincidentParticlesScrambled) {
  check(Placement::Scrambled, Step::Relative, "relative, scrambled, coincident", true);
}
TEST(TreeGravityRankInvariant, ActiveSubset) { check(Placement::Decomposed, Step::RelativeSubset, "relative, 1 in 7 active"); }
TEST(TreeGravityRankInvariant, NetForceRemovedExactly) {
  check(Placement::Scrambled, Step::NetForceRemoved, "relative, net force removed");
}

// The subset's forces are those of the full computation, bit for bit.
TEST(TreeGravityRankInvariant, SubsetEqualsFullComputation) {
  double G = 1;
  const ParticleStore all = clumpy(G);
  const int k = std::min(3, comm_size(MPI_COMM_WORLD));
  const Outcome full = run(all, G, k, Placement::Decomposed, Step::Relative);
  const Outcome part = run(all, G, k, Placement::Decomposed, Step::RelativeSubset);
  std::size_t differ = 0, active = 0;
  for (const auto& [id, x] : part.tree) {
    if (!in_subset(id)) {
      EXPECT_EQ(x.phi, 0.0);
      continue;
    }
    ++active;
    differ += !(x == full.tree.at(id));
  }
  EXPECT_GT(active, 600u);
  EXPECT_EQ(differ, 0u);
}

// Exact: 1e300 + 1 - 1e300 is 1; a shuffled order and any split over ranks give the same bits;
// the value agrees with a long-double sum of well-conditioned terms to double precision.
TEST(ExactSum, ExactOrderFreeAndSplitFree) {
  gcturb::domain::ExactSum s;
  s.add(1e300);
  s.add(1.0);
  s.add(-1e300);
  s.add(std::ldexp(1.0, -1074));
  EXPECT_EQ(s.value(), 1.0);
  gcturb::domain::ExactSum tiny;
  tiny.add(std::ldexp(1.0, -1074));
  tiny.add(std::ldexp(1.0, -1074));
  EXPECT_EQ(tiny.value(), std::ldexp(1.0, -1073));
  gcturb::domain::ExactSum negative;
  negative.add(-3.5);
  negative.add(1.25);
  EXPECT_EQ(negative.value(), -2.25);

  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  std::vector<double> x(5000);
  for (auto& v : x) v = normal(rng) * std::exp(3 * normal(rng));
  gcturb::domain::ExactSum a, b;
  long double reference = 0;
  for (double v : x) { a.add(v); reference += v; }
  std::shuffle(x.begin(), x.end(), rng);
  for (double v : x) b.add(v);
  EXPECT_EQ(a.value(), b.value());
  EXPECT_NEAR(a.value(), static_cast<double>(reference), 1e-12 * std::abs(static_cast<double>(reference)) + 1e-12);

  // the terms dealt to the ranks of MPI_COMM_WORLD in a rank-dependent way
  const int rank = comm_rank(MPI_COMM_WORLD), ranks = comm_size(MPI_COMM_WORLD);
  gcturb::domain::ExactSum mine[2];
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (static_cast<int>((i * 31) % 7) % ranks == rank) mine[0].add(x[i]);
    if (static_cast<int>(i % static_cast<std::size_t>(ranks)) == rank) mine[1].add(-x[i]);
  }
  const std::vector<double> total = gcturb::domain::exact_global_sums(mine, MPI_COMM_WORLD);
  EXPECT_EQ(total[0], a.value());
  EXPECT_EQ(total[1], -a.value());
}

}  // namespace
