// Direct-summation gravity with spline softening. Run on 1 rank and under `mpirun -np 2|4`:
// the forces are bit-for-bit those of a serial sum over the gathered set, whatever the rank
// count; two bodies follow Newton beyond h and the spline inside; momentum is conserved;
// 1/2 sum m phi is the pair sum; a uniform shell attracts like a point outside and not inside.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/softening.hpp"
#include "mpi_test_support.hpp"

using gcturb::ParticleStore;
using gcturb::Vec3;
using gcturb::gravity::direct_summation;

namespace {

using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

// A Plummer-like cluster (scale 1) with scrambled unique IDs; softening lengths vary per
// particle (gas-like, 0.02 .. 0.2) so that max(h_i, h_j) is exercised; two particles share
// one position (r = 0 between them).
struct Cluster {
  ParticleStore particles;
  std::vector<double> softening;
};
Cluster make_cluster(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Cluster c;
  c.particles.resize(n);
  c.softening.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 1.0 / std::sqrt(std::pow(0.01 + 0.98 * uniform(rng), -2.0 / 3.0) - 1.0);
    const double mu = 2 * uniform(rng) - 1, phi = 6.283185307179586 * uniform(rng), s = std::sqrt(1 - mu * mu);
    c.particles.position[i] = {r * s * std::cos(phi), r * s * std::sin(phi), r * mu};
    c.particles.mass[i] = (0.5 + uniform(rng)) / static_cast<double>(n);
    c.particles.id[i] = (static_cast<std::uint64_t>(i) * 2654435761u) % 4294967296u + 1;
    c.particles.type[i] = static_cast<std::uint8_t>(i % 4 == 0 ? 0 : 1);
    c.softening[i] = 0.02 + 0.18 * uniform(rng);
  }
  if (n > 10) c.particles.position[7] = c.particles.position[3];
  return c;
}

// This rank's share: a scrambled assignment.
Cluster share(const Cluster& all, MPI_Comm comm) {
  const int ranks = comm_size(comm), rank = comm_rank(comm);
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < all.particles.size(); ++i)
    if (static_cast<int>((i * 7919 + 5) % 97) % ranks == rank) mine.push_back(i);
  Cluster part{all.particles, {}};
  part.particles.permute(mine);
  for (std::size_t i : mine) part.softening.push_back(all.softening[i]);
  return part;
}

struct Result {
  Vec3 acceleration;
  double potential;
};
// Every rank's (ID -> acceleration, potential), on every rank.
std::map<std::uint64_t, Result> gather_results(const ParticleStore& local, MPI_Comm comm) {
  struct Row { std::uint64_t id; double a[3], phi; };
  std::vector<Row> mine(local.size());
  for (std::size_t i = 0; i < local.size(); ++i)
    mine[i] = {local.id[i], {local.gravity_acceleration[i].x, local.gravity_acceleration[i].y,
                             local.gravity_acceleration[i].z}, local.potential[i]};
  const int ranks = comm_size(comm), bytes = static_cast<int>(mine.size() * sizeof(Row));
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&bytes, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<Row> all((offsets[ranks - 1] + counts[ranks - 1]) / sizeof(Row));
  MPI_Allgatherv(mine.data(), bytes, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, comm);
  std::map<std::uint64_t, Result> out;
  for (const Row& row : all) out[row.id] = {{row.a[0], row.a[1], row.a[2]}, row.phi};
  return out;
}

// An independent, plain serial sum with the branching softening functions, in ID order.
std::map<std::uint64_t, Result> plain_sum(const Cluster& c, double G) {
  const ParticleStore& p = c.particles;
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::map<std::uint64_t, Result> out;
  for (std::size_t i : order) {
    Vec3 a{};
    double phi = 0;
    for (std::size_t j : order) {
      if (j == i) continue;
      const Vec3 d = p.position[i] - p.position[j];
      const double r = gcturb::norm(d), h = std::max(c.softening[i], c.softening[j]);
      a -= (G * p.mass[j] * gcturb::gravity::spline_force_factor(r, h)) * d;
      phi -= G * p.mass[j] * gcturb::gravity::spline_potential_factor(r, h);
    }
    out[p.id[i]] = {a, phi};
  }
  return out;
}

ParticleStore two_bodies(double separation) {
  ParticleStore p;
  p.resize(2);
  p.position[0] = {0.1, -0.2, 0.3};
  p.position[1] = p.position[0] + Vec3{separation * 0.6, separation * 0.8, 0.0};
  p.mass = {2.0, 3.0};
  p.id = {10, 20};
  return p;
}

double relative_error(double value, double expected) { return std::abs(value - expected) / std::abs(expected); }

}  // namespace

// Individual time steps: with an active set (here one particle in 3, by ID) each active
// particle's result is, bit for bit, the one of the full sum on one rank (every lane of a
// block sums its own terms in ID order, whichever targets share the block); the others get
// zeros.
TEST(DirectSummation, ActiveTargetsGetTheFullResult) {
  const double G = 1.7;
  const Cluster all = make_cluster(1500, 42);
  Cluster local = share(all, MPI_COMM_WORLD);
  std::vector<std::uint8_t> active;
  for (std::uint64_t id : local.particles.id) active.push_back(id % 3 == 0 ? 1 : 0);
  direct_summation(local.particles, local.softening, G, MPI_COMM_WORLD, active);
  const auto part = gather_results(local.particles, MPI_COMM_WORLD);
  Cluster serial = all;
  direct_summation(serial.particles, serial.softening, G, MPI_COMM_SELF);
  const auto reference = gather_results(serial.particles, MPI_COMM_SELF);
  std::size_t differing = 0, nonzero_inactive = 0, targets = 0;
  for (const auto& [id, expected] : reference) {
    const Result& got = part.at(id);
    if (id % 3 != 0) {
      nonzero_inactive += gcturb::norm(got.acceleration) != 0.0 || got.potential != 0.0;
      continue;
    }
    ++targets;
    if (std::memcmp(&got.acceleration, &expected.acceleration, sizeof(Vec3)) != 0 ||
        std::memcmp(&got.potential, &expected.potential, sizeof(double)) != 0)
      ++differing;
  }
  EXPECT_GT(targets, 400u);
  EXPECT_EQ(differing, 0u) << comm_size(MPI_COMM_WORLD) << " ranks";
  EXPECT_EQ(nonzero_inactive, 0u);
}

// The result on this run's ranks equals, bit for bit, direct_summation over the whole
// gathered set on one rank; and agrees with an independent plain double loop to round-off.
TEST(DirectSummation, BitForBitIndependentOfRankCount) {
  const double G = 1.7;
  const Cluster all = make_cluster(1500, 42);
  Cluster local = share(all, MPI_COMM_WORLD);
  direct_summation(local.particles, local.softening, G, MPI_COMM_WORLD);
  const auto parallel = gather_results(local.particles, MPI_COMM_WORLD);

  Cluster serial = all;
  direct_summation(serial.particles, serial.softening, G, MPI_COMM_SELF);
  const auto reference = gather_results(serial.particles, MPI_COMM_SELF);

  ASSERT_EQ(parallel.size(), all.particles.size());
  std::size_t differing = 0;
  for (const auto& [id, expected] : reference) {
    const Result& got = parallel.at(id);
    if (std::memcmp(&got.acceleration, &expected.acceleration, sizeof(Vec3)) != 0 ||
        std::memcmp(&got.potential, &expected.potential, sizeof(double)) != 0)
      ++differing;
  }
  EXPECT_EQ(differing, 0u) << "particles whose force is not bit-for-bit the serial one on "
                           << comm_size(MPI_COMM_WORLD) << " ranks";

  // Correct as well as reproducible: against the plain loop, to round-off.
  const auto plain = plain_sum(all, G);
  double worst_a = 0, worst_phi = 0;
  for (const auto& [id, expected] : plain) {
    const Result& got = parallel.at(id);
    worst_a = std::max(worst_a, gcturb::norm(got.acceleration - expected.acceleration) / gcturb::norm(expected.acceleration));
    worst_phi = std::max(worst_phi, relative_error(got.potential, expected.potential));
  }
  EXPECT_LT(worst_a, 1e-11);
  EXPECT_LT(worst_phi, 1e-12);
}

TEST(DirectSummation, TwoBodiesNewtonianBeyondSoftening) {
  const double G = 0.7, h = 0.5;
  for (double d : {0.5, 0.50001, 1.0, 3.0, 1e3}) {
    ParticleStore p = two_bodies(d);
    direct_summation(p, {h, h}, G, MPI_COMM_SELF);
    const Vec3 unit = (p.position[1] - p.position[0]) * (1.0 / gcturb::norm(p.position[1] - p.position[0]));
    const double r = gcturb::norm(p.position[1] - p.position[0]);
    // a_0 = G m_1 / r^2 towards 1, a_1 = G m_0 / r^2 towards 0: to a few ulp.
    EXPECT_LT(gcturb::norm(p.gravity_acceleration[0] - (G * 3.0 / (r * r)) * unit), 1e-15 * G * 3.0 / (r * r)) << d;
    EXPECT_LT(gcturb::norm(p.gravity_acceleration[1] + (G * 2.0 / (r * r)) * unit), 1e-15 * G * 2.0 / (r * r)) << d;
    EXPECT_LT(relative_error(p.potential[0], -G * 3.0 / r), 1e-15) << d;
    EXPECT_LT(relative_error(p.potential[1], -G * 2.0 / r), 1e-15) << d;
  }
}

TEST(DirectSummation, TwoBodiesFollowTheSplineInside) {
  const double G = 1.3;
  for (double d : {0.05, 0.2, 0.3, 0.49, 0.51, 0.8, 0.99}) {
    // Unequal softening: the pair uses the larger one.
    ParticleStore p = two_bodies(d);
    const double h = 1.0;
    direct_summation(p, {0.1, h}, G, MPI_COMM_SELF);
    const double r = gcturb::norm(p.position[1] - p.position[0]);
    const Vec3 expected = (G * 3.0 * gcturb::gravity::spline_force_factor(r, h)) * (p.position[1] - p.position[0]);
    EXPECT_LT(gcturb::norm(p.gravity_acceleration[0] - expected), 1e-14 * gcturb::norm(expected)) << d;
    EXPECT_LT(relative_error(p.potential[0], -G * 3.0 * gcturb::gravity::spline_potential_factor(r, h)), 1e-14) << d;
    // Softer than Newton inside h.
    EXPECT_LT(gcturb::norm(p.gravity_acceleration[0]), G * 3.0 / (r * r)) << d;
  }
  // Coincident particles: no force, and the Plummer-equivalent potential -G m / epsilon.
  ParticleStore p = two_bodies(0.0);
  direct_summation(p, {0.28, 0.28}, G, MPI_COMM_SELF);
  EXPECT_EQ(gcturb::norm(p.gravity_acceleration[0]), 0.0);
  EXPECT_LT(relative_error(p.potential[0], -G * 3.0 / 0.1), 1e-14);
}

TEST(DirectSummation, NewtonsThirdLawAndPairSumPotentialEnergy) {
  const double G = 1.0;
  const Cluster all = make_cluster(1200, 7);
  Cluster local = share(all, MPI_COMM_WORLD);
  direct_summation(local.particles, local.softening, G, MPI_COMM_WORLD);
  const ParticleStore& p = local.particles;
  double sums[5] = {0, 0, 0, 0, 0};  // sum m a (3), sum m |a|, sum m phi / 2
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int k = 0; k < 3; ++k) sums[k] += p.mass[i] * p.gravity_acceleration[i][k];
    sums[3] += p.mass[i] * gcturb::norm(p.gravity_acceleration[i]);
    sums[4] += 0.5 * p.mass[i] * p.potential[i];
  }
  MPI_Allreduce(MPI_IN_PLACE, sums, 5, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_LT(gcturb::norm({sums[0], sums[1], sums[2]}), 1e-14 * sums[3]) << "total force is not zero";

  double pair_sum = 0;
  const ParticleStore& q = all.particles;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (std::size_t j = i + 1; j < q.size(); ++j)
      pair_sum -= G * q.mass[i] * q.mass[j] *
                  gcturb::gravity::spline_potential_factor(gcturb::norm(q.position[i] - q.position[j]),
                                                           std::max(all.softening[i], all.softening[j]));
  EXPECT_LT(relative_error(sums[4], pair_sum), 1e-12) << "1/2 sum m phi = " << sums[4] << ", pair sum " << pair_sum;
}

// Newton's shell theorem: N points of a Fibonacci lattice on a sphere of radius R and total
// mass M pull an outside point with G M / r^2 towards the centre, an inside point with ~0.
TEST(DirectSummation, UniformShellActsAsPointMassOutsideAndCancelsInside) {
  const std::size_t n_shell = 4000;
  const double R = 2.0, M = 5.0, G = 1.0, golden = 3.883222077450933;  // pi (3 - sqrt 5)
  ParticleStore p;
  p.resize(n_shell);
  for (std::size_t i = 0; i < n_shell; ++i) {
    const double z = 1 - (2 * static_cast<double>(i) + 1) / static_cast<double>(n_shell), s = std::sqrt(1 - z * z);
    p.position[i] = {R * s * std::cos(golden * i), R * s * std::sin(golden * i), R * z};
    p.mass[i] = M / n_shell;
    p.id[i] = i;
  }
  const std::vector<Vec3> probes = {{3.0, 0.0, 0.0}, {0.0, -4.0, 1.0}, {10.0, 10.0, -10.0}, {0.3, 0.2, -0.5}, {0.0, 0.0, 0.0}};
  for (std::size_t k = 0; k < probes.size(); ++k) {
    p.position.push_back(probes[k]);
    p.mass.push_back(1e-30);
    p.id.push_back(n_shell + k);
    p.type.push_back(1);
  }
  p.resize(p.id.size());
  // Give the probes to the last rank and the shell to the others, to exercise the exchange.
  const int ranks = comm_size(MPI_COMM_WORLD), rank = comm_rank(MPI_COMM_WORLD);
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((i >= n_shell ? ranks - 1 : static_cast<int>(i % ranks)) == rank) mine.push_back(i);
  p.permute(mine);
  direct_summation(p, std::vector<double>(p.size(), 0.01), G, MPI_COMM_WORLD);
  const auto result = gather_results(p, MPI_COMM_WORLD);
  for (std::size_t k = 0; k < probes.size(); ++k) {
    const Vec3& a = result.at(n_shell + k).acceleration;
    const double r = gcturb::norm(probes[k]);
    if (r > R) {
      const Vec3 expected = probes[k] * (-G * M / (r * r * r));
      EXPECT_LT(gcturb::norm(a - expected), 1e-4 * gcturb::norm(expected)) << "probe at r = " << r;
      EXPECT_LT(relative_error(result.at(n_shell + k).potential, -G * M / r), 1e-4) << "probe at r = " << r;
    } else {
      EXPECT_LT(gcturb::norm(a), 1e-4 * G * M / (R * R)) << "probe inside at r = " << r;
      EXPECT_LT(relative_error(result.at(n_shell + k).potential, -G * M / R), 1e-4) << "probe inside at r = " << r;
    }
  }
}

TEST(DirectSummation, BadSofteningIsRefusedOnEveryRank) {
  Cluster local = share(make_cluster(100, 3), MPI_COMM_WORLD);
  std::vector<double> too_few = local.softening;
  if (comm_rank(MPI_COMM_WORLD) == 0) too_few.push_back(0.1);
  EXPECT_THROW(direct_summation(local.particles, too_few, 1.0, MPI_COMM_WORLD), gcturb::Error);
  std::vector<double> negative = local.softening;
  if (comm_rank(MPI_COMM_WORLD) == comm_size(MPI_COMM_WORLD) - 1 && !negative.empty()) negative[0] = -1;
  EXPECT_THROW(direct_summation(local.particles, negative, 1.0, MPI_COMM_WORLD), gcturb::Error);
}
