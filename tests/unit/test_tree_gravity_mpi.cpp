// The MPI tree against MPI direct summation, on 1, 2 and 4 ranks (run under mpirun -np 4;
// the smaller rank counts run on sub-communicators of the same job, so one run compares
// them): median and 99th-percentile relative force errors as small as the single-rank
// tree's (p99 < 1% at ErrTolForceAcc 0.005), the forces of different rank counts closer to
// each other than to the exact ones, momentum
// conservation, and the degenerate placements: all particles on one rank (the others
// empty), and particles scattered over ranks at random (every domain overlaps every other).
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "core/error.hpp"
#include "domain/decomposition.hpp"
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

// The whole set; the spline support travels with each particle as its smoothing_length.
struct Set {
  ParticleStore all;
  double G = 1;
};

Set make_set(const gcturb::bench::ParticleSet& p, const std::vector<double>& h) {
  Set s;
  s.G = p.G;
  const std::size_t n = p.position.size();
  s.all.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.all.position[i] = p.position[i];
    s.all.mass[i] = p.mass[i];
    s.all.id[i] = (static_cast<std::uint64_t>(i) * 2654435761u) % 4294967296u + 1;  // scrambled, unique
    s.all.type[i] = 0;
    s.all.smoothing_length[i] = h[i];
  }
  return s;
}

Set plummer(std::size_t n) {
  const auto p = gcturb::bench::plummer_sphere(n, 3);
  return make_set(p, std::vector<double>(n, kSplineSupportPerPlummer * 0.01));
}

// 10 clouds of 800 in the galactic-centre annulus, softening tied to a 32-neighbour radius
// with a floor (adaptive gas softening)
Set clumpy() {
  const auto p = gcturb::bench::clumpy_galactic_centre(10, 800, 4);
  std::vector<double> h = gcturb::bench::neighbour_radii(p.position, 32);
  for (auto& x : h) x = std::max(x, kSplineSupportPerPlummer * 0.001);
  return make_set(p, h);
}

enum class Placement { Decomposed, OnLastRank, Scrambled };

struct Result {
  Vec3 a;
  double phi, mass;
  std::uint32_t interactions;
};
using Field = std::map<std::uint64_t, Result>;

// Every rank's (ID -> result) of `comm`, on every rank.
Field gather(const ParticleStore& local, const std::vector<std::uint32_t>& interactions, MPI_Comm comm) {
  struct Row { std::uint64_t id; double a[3], phi, mass; std::uint32_t n, pad; };
  std::vector<Row> mine(local.size());
  for (std::size_t i = 0; i < local.size(); ++i)
    mine[i] = {local.id[i], {local.gravity_acceleration[i].x, local.gravity_acceleration[i].y, local.gravity_acceleration[i].z},
               local.potential[i], local.mass[i], interactions.empty() ? 0u : interactions[i], 0u};
  const int ranks = comm_size(comm), bytes = static_cast<int>(mine.size() * sizeof(Row));
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<Row> all(static_cast<std::size_t>(offsets[ranks - 1] + counts[ranks - 1]) / sizeof(Row));
  MPI_Allgatherv(mine.data(), bytes, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, comm);
  Field out;
  for (const Row& r : all) out[r.id] = {{r.a[0], r.a[1], r.a[2]}, r.phi, r.mass, r.n};
  return out;
}

struct Outcome {
  Field tree, exact;
  EssentialTreeStats exchange;  // summed over ranks
};

// The set on the first `ranks` ranks of MPI_COMM_WORLD, placed as asked; tree and direct
// forces, gathered on every world rank. first_step: no old accelerations (Barnes-Hut).
// is_active (null: all): the tree's targets, by ID; the direct sum is for all.
Outcome run(const Set& s, int ranks, Placement placement, const TreeGravityOptions& options, bool first_step,
            bool (*is_active)(std::uint64_t) = nullptr) {
  const int world_rank = comm_rank(MPI_COMM_WORLD);
  MPI_Comm comm;
  MPI_Comm_split(MPI_COMM_WORLD, world_rank < ranks ? 0 : MPI_UNDEFINED, world_rank, &comm);
  ParticleStore local;
  std::vector<std::uint32_t> interactions;
  ParticleStore exact_local;
  EssentialTreeStats ex;
  if (comm != MPI_COMM_NULL) {
    const int rank = comm_rank(comm);
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < s.all.size(); ++i) {
      const int owner = placement == Placement::Scrambled ? static_cast<int>((i * 7919 + 5) % 97) % ranks
                        : placement == Placement::OnLastRank ? ranks - 1
                                                             : 0;
      if (owner == rank) mine.push_back(i);
    }
    local = s.all;
    local.permute(mine);
    if (placement == Placement::Decomposed) gcturb::domain::decompose(local, {}, comm);
    const std::vector<double> h = local.smoothing_length;
    direct_summation(local, h, s.G, comm);
    exact_local = local;
    std::vector<double> old;
    if (!first_step)
      for (const Vec3& a : local.gravity_acceleration) old.push_back(norm(a));
    std::fill(local.gravity_acceleration.begin(), local.gravity_acceleration.end(), Vec3{});
    std::vector<std::uint8_t> active;
    if (is_active)
      for (std::uint64_t id : local.id) active.push_back(is_active(id) ? 1 : 0);
    interactions = tree_gravity_mpi(local, h, old, s.G, options, comm, nullptr, &ex, active);
    MPI_Comm_free(&comm);
  }
  Outcome r;
  r.tree = gather(local, interactions, MPI_COMM_WORLD);
  r.exact = gather(exact_local, {}, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &ex.nodes_received, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &ex.particles_received, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD);
  r.exchange = ex;
  return r;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Errors {
  double median, p99, potential_p99, momentum, interactions;
};
// |a - b| / |exact| per particle, and (for a against exact) the net force.
Errors compare(const Field& a, const Field& b, const Field& exact) {
  std::vector<double> err, perr;
  Vec3 net{};
  double scale = 0, inter = 0;
  for (const auto& [id, e] : exact) {
    const Result& x = a.at(id);
    const Result& y = b.at(id);
    err.push_back(norm(x.a - y.a) / norm(e.a));
    perr.push_back(std::abs(x.phi - y.phi) / std::abs(e.phi));
    net += x.mass * x.a;
    scale += x.mass * norm(x.a);
    inter += x.interactions;
  }
  return {percentile(err, 0.5), percentile(err, 0.99), percentile(perr, 0.99), norm(net) / scale,
          inter / static_cast<double>(exact.size())};
}

void print(const char* what, int ranks, const Errors& e, const Outcome& r) {
  if (comm_rank(MPI_COMM_WORLD) == 0)
    std::printf("%-24s %d ranks: median %.2e  p99 %.2e  potential p99 %.2e  |sum m a|/sum m|a| %.1e  "
                "%.0f interactions/particle  imported %llu nodes %llu particles\n",
                what, ranks, e.median, e.p99, e.potential_p99, e.momentum, e.interactions,
                static_cast<unsigned long long>(r.exchange.nodes_received),
                static_cast<unsigned long long>(r.exchange.particles_received));
}

std::vector<int> rank_counts() {
  std::vector<int> k;
  for (int r : {1, 2, 4})
    if (r <= comm_size(MPI_COMM_WORLD)) k.push_back(r);
  return k;
}

// Both bounds (the error, and the forces across rank counts) on one set at the thesis's
// ErrTolForceAcc 0.005.
void check_set(const char* name, const Set& s) {
  TreeGravityOptions options;  // relative criterion, alpha 0.005, quadrupoles
  std::vector<Outcome> runs;
  std::vector<Errors> errs;
  for (int k : rank_counts()) {
    runs.push_back(run(s, k, Placement::Decomposed, options, false));
    errs.push_back(compare(runs.back().tree, runs.back().exact, runs.back().exact));
    print(name, k, errs.back(), runs.back());
    const Errors& e = errs.back();
    EXPECT_LT(e.p99, 0.01) << name << " on " << k << " ranks";  // p99 < 1%
    EXPECT_LT(e.median, 0.003) << name << " on " << k << " ranks";
    EXPECT_LT(e.potential_p99, 0.01) << name << " on " << k << " ranks";
    EXPECT_LT(e.potential_p99, 1.1 * errs.front().potential_p99) << name << " on " << k << " ranks";
    // several ranks walk at least as conservatively as one: no worse than 1.1 x its error
    EXPECT_LT(e.p99, 1.1 * errs.front().p99) << name << " on " << k << " ranks";
    EXPECT_LT(e.median, 1.1 * errs.front().median) << name << " on " << k << " ranks";
    EXPECT_LT(e.momentum, 2e-3) << name << " on " << k << " ranks";
  }
  // between rank counts, the forces differ by less than their error
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (std::size_t j = i + 1; j < runs.size(); ++j) {
      const Errors d = compare(runs[i].tree, runs[j].tree, runs[0].exact);
      if (comm_rank(MPI_COMM_WORLD) == 0)
        std::printf("%-24s %d vs %d ranks: median %.2e  p99 %.2e\n", name, rank_counts()[i], rank_counts()[j],
                    d.median, d.p99);
      EXPECT_LT(d.p99, std::max(errs[i].p99, errs[j].p99)) << name;
      EXPECT_LT(d.median, std::max(errs[i].median, errs[j].median)) << name;
    }
}

TEST(TreeGravityMpi, PlummerSphereAgreesWithDirectSummationOnEveryRankCount) { check_set("Plummer 8000", plummer(8000)); }

TEST(TreeGravityMpi, ClumpyDistributionAgreesWithDirectSummationOnEveryRankCount) { check_set("clumpy 10x800", clumpy()); }

// The first step (no old accelerations): Barnes-Hut with ErrTolTheta 0.5.
TEST(TreeGravityMpi, FirstStepBarnesHut) {
  const Set s = clumpy();
  TreeGravityOptions options;
  for (int k : rank_counts()) {
    const Outcome r = run(s, k, Placement::Decomposed, options, true);
    const Errors e = compare(r.tree, r.exact, r.exact);
    print("clumpy, first step", k, e, r);
    EXPECT_LT(e.p99, 0.01);
    EXPECT_LT(e.momentum, 2e-3);
  }
}

// All particles on the last rank (the others hold none), and particles dealt to ranks at
// random: every rank's domain is the whole set, so the essential trees are almost all of it.
TEST(TreeGravityMpi, DegeneratePlacements) {
  const Set s = plummer(3000);
  TreeGravityOptions options;
  const Outcome one = run(s, 1, Placement::Decomposed, options, false);
  const Errors e1 = compare(one.tree, one.exact, one.exact);
  for (int k : rank_counts()) {
    for (Placement p : {Placement::OnLastRank, Placement::Scrambled}) {
      const Outcome r = run(s, k, p, options, false);
      const Errors e = compare(r.tree, r.exact, r.exact);
      print(p == Placement::OnLastRank ? "Plummer 3000, one rank" : "Plummer 3000, scrambled", k, e, r);
      // scattered particles: each rank's tree is a sparse subset and the errors of the
      // rank count's partial forces add up, so 1.5 x (measured: 1.3 x on 2 and 4 ranks)
      EXPECT_LT(e.p99, (p == Placement::Scrambled ? 1.5 : 1.1) * e1.p99);
      EXPECT_LT(e.p99, 0.01);
      EXPECT_LT(e.momentum, 2e-3);
    }
  }
}

// TreeRemoveNetForce: the tree's net force |sum m a| / sum m |a| is its error (> 1e-7 on a
// clumpy set, where quadrupole errors do not cancel); removing the uniform part leaves only
// round-off (< 1e-13: long-double sums over 8000 particles, and one rounding of each a_i).
TEST(TreeGravityMpi, RemovingTheNetForceConservesMomentumToRoundOff) {
  const Set s = clumpy();
  for (int k : rank_counts()) {
    const int world_rank = comm_rank(MPI_COMM_WORLD);
    MPI_Comm comm;
    MPI_Comm_split(MPI_COMM_WORLD, world_rank < k ? 0 : MPI_UNDEFINED, world_rank, &comm);
    if (comm == MPI_COMM_NULL) continue;
    ParticleStore local = s.all;
    std::vector<std::size_t> mine;
    for (std::size_t i = 0; i < s.all.size(); ++i)
      if (comm_rank(comm) == 0) mine.push_back(i);
    local.permute(mine);
    gcturb::domain::decompose(local, {}, comm);
    const std::vector<double> h = local.smoothing_length;
    tree_gravity_mpi(local, h, {}, s.G, TreeGravityOptions{}, comm);  // first step: Barnes-Hut
    std::vector<double> old;
    for (const Vec3& a : local.gravity_acceleration) old.push_back(norm(a));
    tree_gravity_mpi(local, h, old, s.G, TreeGravityOptions{}, comm);  // relative criterion
    double scale = 0;
    for (std::size_t i = 0; i < local.size(); ++i) scale += local.mass[i] * norm(local.gravity_acceleration[i]);
    MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_SUM, comm);
    const double before = norm(net_force(local.mass, local.gravity_acceleration, comm)) / scale;
    const std::vector<Vec3> kept = local.gravity_acceleration;
    const Vec3 removed = remove_net_force(local.mass, local.gravity_acceleration, comm);
    const double after = norm(net_force(local.mass, local.gravity_acceleration, comm)) / scale;
    // each force changes by far less than its own error (p99 ~ 1e-3 of |a|)
    double largest_change = 0;
    for (std::size_t i = 0; i < local.size(); ++i)
      largest_change = std::max(largest_change, norm(local.gravity_acceleration[i] - kept[i]) / norm(kept[i]));
    MPI_Allreduce(MPI_IN_PLACE, &largest_change, 1, MPI_DOUBLE, MPI_MAX, comm);
    if (comm_rank(comm) == 0)
      std::printf("clumpy 10x800, %d ranks: |sum m a|/sum m|a| %.2e without, %.2e with TreeRemoveNetForce; "
                  "largest relative change of a force %.2e\n",
                  k, before, after, largest_change);
    EXPECT_GT(before, 1e-7) << k << " ranks";
    EXPECT_LT(after, 1e-13) << k << " ranks";
    EXPECT_GT(norm(removed), 0.0);
    EXPECT_LT(largest_change, 1e-3) << k << " ranks";
    MPI_Comm_free(&comm);
  }
}

// Individual time steps: the active particles alone are targets (here one in 97 scattered,
// and every particle of one cloud, as the bins of a collapsing clump). On one rank each
// active particle's force and potential equal the full computation's bit for bit (the same
// walk with the inactive groups skipped); on several, fewer pieces ask for essential trees,
// so the imported nodes differ and the forces agree to within their error (p99 below the
// full tree's bound); inactive particles get zeros, and no interactions.
bool every_seventh_or_one_cloud(std::uint64_t id) {
  const std::uint64_t i = (id - 1) * 244002641u % 4294967296u;  // make_set's index (inverse multiplier)
  return i % 97 == 0 || i / 800 == 3;
}

TEST(TreeGravityMpi, ActiveTargetsOnly) {
  const Set s = clumpy();
  TreeGravityOptions options;
  for (int k : rank_counts()) {
    const Outcome full = run(s, k, Placement::Decomposed, options, false);
    const Outcome part = run(s, k, Placement::Decomposed, options, false, every_seventh_or_one_cloud);
    std::vector<double> err, err_full;
    std::size_t active = 0, differ = 0, nonzero_inactive = 0;
    for (const auto& [id, e] : full.exact) {
      const Result& x = part.tree.at(id);
      if (!every_seventh_or_one_cloud(id)) {
        nonzero_inactive += norm(x.a) != 0.0 || x.phi != 0.0 || x.interactions != 0;
        continue;
      }
      ++active;
      const Result& y = full.tree.at(id);
      differ += !(x.a.x == y.a.x && x.a.y == y.a.y && x.a.z == y.a.z && x.phi == y.phi);
      err.push_back(norm(x.a - e.a) / norm(e.a));
      err_full.push_back(norm(y.a - e.a) / norm(e.a));
    }
    const double p99 = percentile(err, 0.99), p99_full = percentile(err_full, 0.99);
    if (comm_rank(MPI_COMM_WORLD) == 0)
      std::printf("clumpy 10x800, %zu active, %d ranks: p99 %.2e (all targets: %.2e); %zu differ from the full "
                  "walk; imported %llu nodes (all targets: %llu)\n",
                  active, k, p99, p99_full, differ, static_cast<unsigned long long>(part.exchange.nodes_received),
                  static_cast<unsigned long long>(full.exchange.nodes_received));
    EXPECT_GT(active, 800u);
    EXPECT_LT(active, 1000u);
    EXPECT_EQ(nonzero_inactive, 0u) << k << " ranks";
    if (k == 1) {
      EXPECT_EQ(differ, 0u);
    }
    EXPECT_LT(p99, 0.01) << k << " ranks";
    EXPECT_LT(p99, 1.1 * p99_full) << k << " ranks";
  }
}

// Empty everywhere, and one particle in all: zero force, no hang.
TEST(TreeGravityMpi, EmptyAndSingleParticle) {
  TreeGravityOptions options;
  Set s = plummer(1);
  for (int k : rank_counts()) {
    const Outcome r = run(s, k, Placement::OnLastRank, options, true);
    for (const auto& [id, x] : r.tree) {
      EXPECT_EQ(norm(x.a), 0.0);
      EXPECT_EQ(x.phi, 0.0);
    }
    Set empty;
    const Outcome r0 = run(empty, k, Placement::Decomposed, options, true);
    EXPECT_TRUE(r0.tree.empty());
  }
}

// Bad input on one rank: every rank throws (no rank hangs in a collective).
TEST(TreeGravityMpi, BadSofteningThrowsOnEveryRank) {
  if (comm_size(MPI_COMM_WORLD) < 2) GTEST_SKIP() << "needs 2 ranks";
  Set s = plummer(200);
  ParticleStore local = s.all;
  std::vector<std::size_t> mine;
  for (std::size_t i = static_cast<std::size_t>(comm_rank(MPI_COMM_WORLD)); i < local.size();
       i += static_cast<std::size_t>(comm_size(MPI_COMM_WORLD)))
    mine.push_back(i);
  local.permute(mine);
  std::vector<double> h = local.smoothing_length;
  if (comm_rank(MPI_COMM_WORLD) == 1) h[0] = -1;
  EXPECT_THROW(tree_gravity_mpi(local, h, {}, 1.0, TreeGravityOptions{}, MPI_COMM_WORLD), gcturb::Error);
}

}  // namespace
