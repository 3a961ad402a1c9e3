// run::ForcePipeline::compute with individual time steps (docs/architecture.md, "One step
// with individual time steps", step 3): the active particles get what a computation for all
// gives them, bit for bit, and the inactive keep what they had: the acceleration, the
// potential, the |a_old| of Gadget-2's relative criterion and the tree's cost. A Plummer
// sphere of collisionless particles with the tree (the generic build: self-gravity, no
// external potential), 1 and 2 threads. And the cost the decomposition balances.
#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "config.hpp"
#include "core/build_info.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "core/units.hpp"
#include "run/force_pipeline.hpp"

namespace gcturb {
namespace {

// n particles over all ranks, each rank starting with every ranks-th.
ParticleStore plummer_sphere(std::size_t n) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  ParticleStore p;
  std::mt19937_64 random(17);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 1.0 / std::sqrt(std::pow(0.02 + 0.96 * uniform(random), -2.0 / 3.0) - 1.0);
    const double z = 2 * uniform(random) - 1, phi = 2 * M_PI * uniform(random), s = std::sqrt(1 - z * z);
    if (static_cast<int>(i % static_cast<std::size_t>(ranks)) != rank) continue;
    const std::size_t k = p.size();
    p.resize(k + 1);
    p.id[k] = i + 1;
    p.type[k] = 1;
    p.position[k] = Vec3{r * s * std::cos(phi), r * s * std::sin(phi), r * z};
    p.mass[k] = 1.0 / static_cast<double>(n);
  }
  return p;
}

const std::string kParameters =
    "InitCondFile ics\nOutputDir out\nTimeBegin 0\nTimeMax 1\nTimeBetSnapshot 1\nTimeOfFirstSnapshot 0\n"
    "UnitLength_in_cm 1\nUnitMass_in_g 1\nUnitVelocity_in_cm_per_s 1\nGravityConstantInternal 1\n"
    "MaxSizeTimestep 0.01\nMinSizeTimestep 0.01\nGravitySolver tree\nTypeOfOpeningCriterion 1\n"
    "ErrTolForceAcc 0.005\nTreeRemoveNetForce 0\nSofteningHalo 0.01\n";

void expect_same(const ParticleStore& got, const ParticleStore& want, std::size_t i, const char* which) {
  EXPECT_EQ(got.gravity_acceleration[i].x, want.gravity_acceleration[i].x) << which << " particle " << i;
  EXPECT_EQ(got.gravity_acceleration[i].y, want.gravity_acceleration[i].y) << which << " particle " << i;
  EXPECT_EQ(got.gravity_acceleration[i].z, want.gravity_acceleration[i].z) << which << " particle " << i;
  EXPECT_EQ(got.potential[i], want.potential[i]) << which << " particle " << i;
  EXPECT_EQ(got.old_self_gravity[i], want.old_self_gravity[i]) << which << " particle " << i;
  EXPECT_EQ(got.force_cost[i], want.force_cost[i]) << which << " particle " << i;
}

TEST(ForcePipeline, ActiveGetTheFullComputationsForcesAndInactiveKeepTheirs) {
  const params::ParameterSet params = params::parse_parameter_text(kParameters, "pipeline.param", current_build());
  const Units units = Units::from_params(params);
  const config::Potential potential = config::Potential::from_params(params, units);
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    StepTimers timers;
    run::ForcePipeline pipeline(params, units, potential, MPI_COMM_WORLD, timers);
    const std::size_t n = 20000;  // above kThreadedLoopFrom on one rank: the pipeline's loops on the threads
    ParticleStore p = plummer_sphere(n);
    pipeline.count_gas(p);
    pipeline.decompose_at_next_update();
    pipeline.update_domain(p, n);
    const auto everyone = run::ActiveSet::everyone(static_cast<long long>(n));
    pipeline.compute(p, everyone, 0);  // Barnes-Hut: no |a_old| yet
    const ParticleStore before = p;
    ParticleStore all = before;
    pipeline.compute(all, everyone, 0);  // the relative criterion with every |a_old|
    const std::size_t local = p.size();
    std::vector<std::uint8_t> flags(local);
    long long active = 0;
    for (std::size_t i = 0; i < local; ++i) {
      flags[i] = p.id[i] % 7 == 4;
      active += flags[i];
    }
    MPI_Allreduce(MPI_IN_PLACE, &active, 1, MPI_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
    ParticleStore some = before;
    pipeline.compute(some, run::ActiveSet{flags, false, active}, 0);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < local; ++i) {
      changed += all.gravity_acceleration[i].x != before.gravity_acceleration[i].x;
      if (flags[i])
        expect_same(some, all, i, "active");
      else
        expect_same(some, before, i, "inactive");
      if (HasFailure()) return;
    }
    // The two criteria's forces differ, so the comparisons above tell the two apart.
    EXPECT_GT(changed, local / 2) << threads << " threads";
  }
}

// The decomposition's work per particle (ParticleStore::force_cost): a gas particle's is its tree
// interactions, those of a collisionless twin at the same place, plus kSphPairCost per SPH pair
// (its density list and force partners); with direct summation N interactions. A uniform cube
// whose gas softening exceeds every h, so that the twins' softenings agree with
// ADAPTIVE_GRAVSOFT too.
TEST(ForcePipeline, CostIsTheTreesInteractionsPlusTheSphPairs) {
  std::string text = kParameters;
  text.replace(text.find("SofteningHalo 0.01"), 18, "SofteningHalo 0.2\nSofteningGas 0.2");
  const params::ParameterSet params = params::parse_parameter_text(text, "pipeline.param", current_build());
  const Units units = Units::from_params(params);
  const config::Potential potential = config::Potential::from_params(params, units);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  const std::size_t n = 4000;  // over all ranks, each starting with every ranks-th
  std::mt19937_64 random(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  ParticleStore gas;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x{uniform(random), uniform(random), uniform(random)};
    if (static_cast<int>(i % static_cast<std::size_t>(ranks)) != rank) continue;
    const std::size_t k = gas.size();
    gas.resize(k + 1);
    gas.id[k] = i + 1;
    gas.type[k] = kGasType;
    gas.position[k] = x;
    gas.mass[k] = 1.0 / static_cast<double>(n);
    gas.internal_energy[k] = 1e-3;
  }
  ParticleStore twin = gas;
  std::fill(twin.type.begin(), twin.type.end(), std::uint8_t{1});
  const auto everyone = run::ActiveSet::everyone(static_cast<long long>(n));
  StepTimers timers;
  run::ForcePipeline with_gas(params, units, potential, MPI_COMM_WORLD, timers);
  run::ForcePipeline collisionless(params, units, potential, MPI_COMM_WORLD, timers);
  for (auto [pipeline, p] : {std::pair{&with_gas, &gas}, std::pair{&collisionless, &twin}}) {
    pipeline->count_gas(*p);
    pipeline->decompose_at_next_update();
    pipeline->update_domain(*p, n);
    pipeline->compute(*p, everyone, 0);
    pipeline->compute(*p, everyone, 0);  // the relative criterion, as in a run
  }
  const std::size_t local = gas.size();
  ASSERT_EQ(gas.count_gas(), local);
  ASSERT_EQ(twin.size(), local);
  const sph::NeighbourLists& lists = with_gas.hydro().lists;
  ASSERT_EQ(lists.partner_begin.size(), local + 1);
  for (std::size_t i = 0; i < local; ++i) {
    ASSERT_EQ(gas.id[i], twin.id[i]);
    ASSERT_LT(gas.smoothing_length[i], 2.8 * 0.2) << "gas particle " << i;
    const double pairs = lists.count[i] + static_cast<double>(lists.partner_begin[i + 1] - lists.partner_begin[i]);
    EXPECT_GT(pairs, 0) << "gas particle " << i;
    EXPECT_GT(twin.force_cost[i], 0) << "particle " << i;
    EXPECT_EQ(gas.force_cost[i], twin.force_cost[i] + run::kSphPairCost * pairs) << "gas particle " << i;
    if (HasFailure()) return;
  }
  // Direct summation: every particle of every rank is each target's source.
  text.replace(text.find("GravitySolver tree"), 18, "GravitySolver direct");
  const params::ParameterSet direct_params = params::parse_parameter_text(text, "pipeline.param", current_build());
  run::ForcePipeline direct(direct_params, units, potential, MPI_COMM_WORLD, timers);
  ParticleStore summed = gas;
  direct.count_gas(summed);
  direct.decompose_at_next_update();
  direct.update_domain(summed, n);
  direct.compute(summed, everyone, 0);
  const sph::NeighbourLists& direct_lists = direct.hydro().lists;
  ASSERT_EQ(direct_lists.partner_begin.size(), summed.size() + 1);
  for (std::size_t i = 0; i < summed.size(); ++i) {
    const double pairs =
        direct_lists.count[i] + static_cast<double>(direct_lists.partner_begin[i + 1] - direct_lists.partner_begin[i]);
    EXPECT_EQ(summed.force_cost[i], static_cast<double>(n) + run::kSphPairCost * pairs) << "gas particle " << i;
    if (HasFailure()) return;
  }
}

}  // namespace
}  // namespace gcturb
