// TreePM across ranks and threads (the forces independent of the rank count, with the
// mesh): the periodic
// clustered set of test_pm and an isolated clumpy set, on this job's ranks (1, 2, 4) with the
// particles decomposed and scattered, and on one rank with 1 and 2 OpenMP threads. The forces
// of different rank and thread counts must differ from the single-rank ones by less than the
// single-rank error against the exact force (Ewald summation / direct summation).
#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/gravity/distributions.hpp"
#include "core/error.hpp"
#include "domain/decomposition.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/ewald.hpp"
#include "gravity/softening.hpp"
#include "gravity/treepm.hpp"
#include "mpi_test_support.hpp"

namespace {

using gcturb::ParticleStore;
using gcturb::Vec3;
using namespace gcturb::gravity;
using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;
using gcturb::testing::point_masses;
using gcturb::testing::sorted_by_id;

double p99(std::vector<double> e) {
  std::sort(e.begin(), e.end());
  return e[static_cast<std::size_t>(0.99 * static_cast<double>(e.size() - 1))];
}

// TreePM of `all` on `comm` (particles scattered over its ranks, or decomposed): this rank's.
ParticleStore run(const ParticleStore& all, double h, const PmOptions& pmo, MPI_Comm comm, bool scatter) {
  ParticleStore local;
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (static_cast<int>((i * 7919 + 5) % 97) % ranks == rank) mine.push_back(i);
  local = all;
  local.permute(mine);
  if (!scatter) gcturb::domain::decompose(local, {}, comm);
  PmLongRange pm(pmo);
  TreeGravityOptions o;
  o.criterion.type = OpeningCriterion::Type::BarnesHut;
  o.criterion.error_tol_theta = 0.5;
  treepm_gravity_mpi(local, std::vector<double>(local.size(), h), {}, 1.0, o, pm, comm);
  return local;
}

struct Spread {
  double vs_exact, vs_single;
};

void check(const char* name, const ParticleStore& all, const std::vector<Vec3>& exact, double h, const PmOptions& pmo) {
  // the single-rank, single-thread reference, on every rank
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const ParticleStore one = sorted_by_id(run(all, h, pmo, MPI_COMM_SELF, false));
  omp_set_num_threads(2);
  const ParticleStore two_threads = sorted_by_id(run(all, h, pmo, MPI_COMM_SELF, false));
  omp_set_num_threads(threads);
  std::vector<double> err, thread_diff;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const double a = norm(exact[i]);
    err.push_back(norm(one.gravity_acceleration[i] - exact[i]) / a);
    thread_diff.push_back(norm(two_threads.gravity_acceleration[i] - one.gravity_acceleration[i]) / a);
  }
  const double e1 = p99(err);
  EXPECT_LT(p99(thread_diff), e1) << name;
  if (comm_rank() == 0) std::printf("%s: 1 rank p99 vs exact %.2e; 2 threads vs 1: p99 %.2e\n", name, e1, p99(thread_diff));
  for (bool scatter : {false, true}) {
    const ParticleStore many = gcturb::testing::gather_sorted(run(all, h, pmo, MPI_COMM_WORLD, scatter));
    ASSERT_EQ(many.size(), all.size());
    std::vector<double> diff, err_many;
    for (std::size_t i = 0; i < all.size(); ++i) {
      diff.push_back(norm(many.gravity_acceleration[i] - one.gravity_acceleration[i]) / norm(exact[i]));
      err_many.push_back(norm(many.gravity_acceleration[i] - exact[i]) / norm(exact[i]));
    }
    const double e_many = p99(err_many);
    if (comm_rank() == 0)
      std::printf("  %d ranks (%s): p99 vs exact %.2e, vs 1 rank %.2e\n", comm_size(),
                  scatter ? "scattered" : "decomposed", e_many, p99(diff));
    // "less than their error": the larger of the two runs' errors (independent tree
    // truncations of equal size differ by ~sqrt(2) of either; the multi-rank walk is
    // more accurate, its sender being conservative)
    EXPECT_LT(p99(diff), std::max(e1, e_many)) << name << (scatter ? " scattered" : " decomposed");
  }
}

TEST(TreePmMpi, PeriodicSameForcesOnEveryRankAndThreadCount) {
  const Vec3 L{1, 1, 1};
  const std::vector<Vec3> x = gcturb::bench::clustered_periodic_box(L, 4, 200, 400, 7);
  const std::vector<double> m(x.size(), 1.0 / static_cast<double>(x.size()));
  const double h = kSplineSupportPerPlummer * 0.001;
  PmOptions pmo;
  pmo.grid = 32;
  pmo.period = L;
  // the reference once, on rank 0
  std::vector<Vec3> exact(x.size());
  if (comm_rank() == 0) exact = ewald_summation(x, m, std::vector<double>(x.size(), h), L, 1.0).acceleration;
  MPI_Bcast(exact.data(), static_cast<int>(3 * exact.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  check("periodic 1200", point_masses(x, m), exact, h, pmo);
}

TEST(TreePmMpi, IsolatedSameForcesOnEveryRankAndThreadCount) {
  const auto p = gcturb::bench::clumpy_galactic_centre(8, 300, 4);
  std::vector<double> m(p.mass);
  for (double& v : m) v *= p.G;  // G = 1 in the runs
  const double h = kSplineSupportPerPlummer * 0.002;
  ParticleStore d = point_masses(p.position, m);
  direct_summation(d, std::vector<double>(d.size(), h), 1.0, MPI_COMM_SELF);
  PmOptions pmo;
  pmo.grid = 32;
  check("isolated clumpy 2400", point_masses(p.position, m), d.gravity_acceleration, h, pmo);
}

// A particle outside the mesh on the last rank only: every rank throws the same error, naming
// its ID and position (before the fix the other ranks waited in the mesh's Allreduce).
TEST(TreePmMpi, ParticleOutsideTheMeshThrowsOnEveryRank) {
  const int rank = comm_rank(), last = comm_size() - 1;
  for (const bool periodic : {false, true}) {
    PmOptions pmo;
    pmo.grid = 16;
    if (periodic) pmo.period = {1, 1, 1};
    std::vector<Vec3> x;
    for (int k = 0; k < 20; ++k) x.push_back({0.3 + 0.02 * k, 0.5, 0.4 + 0.01 * rank});
    ParticleStore local = point_masses(x, std::vector<double>(x.size(), 0.05));
    for (std::size_t i = 0; i < local.size(); ++i) local.id[i] = 1000 * static_cast<std::uint64_t>(rank) + i + 1;
    PmLongRange pm(pmo);
    pm.prepare(local.position, MPI_COMM_WORLD);
    if (rank == last) local.position[7] = {periodic ? 1.25 : 40.0, 0.5, 0.5};
    std::string message;
    try {
      pm.add_long_range(local.position, local.mass, 1.0, local.gravity_acceleration, local.potential, MPI_COMM_WORLD,
                        local.id);
    } catch (const gcturb::Error& e) {
      message = e.what();
    }
    const std::string id = "ID " + std::to_string(1000 * last + 8);
    EXPECT_NE(message.find(id), std::string::npos) << "rank " << rank << ": '" << message << "'";
    EXPECT_NE(message.find(periodic ? "(1.25, 0.5, 0.5)" : "(40, 0.5, 0.5)"), std::string::npos) << message;
    EXPECT_NE(message.find(periodic ? "periodic box" : "mesh region"), std::string::npos) << message;
  }
}

}  // namespace
