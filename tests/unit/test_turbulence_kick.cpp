// The turbulence kick over MPI (thesis eqs. 2.10-2.16, 4.4).
// Run on 1, 2 and 4 ranks: `mpirun -np 4 build/generic/tests/test_turbulence_kick`.
//
// Every rank builds the same global particle set (unequal masses, densities over two
// decades, some particles outside the tiled domain) and keeps the particles i with
// i % ranks == rank; it also kicks the whole set alone (MPI_COMM_SELF) as the 1-rank answer,
// so one run compares the rank count in use with one rank.
#include <gtest/gtest.h>
#include <mpi.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "turbulence/cube_kicks.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/kick_injector.hpp"
#include "turbulence/philox.hpp"

using namespace gcturb;
using namespace gcturb::turbulence;

namespace {

int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

struct Gas {
  std::vector<Vec3> x, v;
  std::vector<double> m, rho;
  std::vector<std::uint64_t> id;
  GasParticles view() { return {x, v, m, rho, id}; }
  std::size_t size() const { return x.size(); }
};

// Uniform in [0, 1) from (i, k): a fixed function, the same on every rank.
double u01(std::uint64_t i, std::uint32_t k) {
  const auto w = philox4x32_10({k, static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(i >> 32), 77}, {9, 9});
  return static_cast<double>(CounterRandom::bits64(w) >> 11) * 0x1.0p-53;
}

// N particles in [-2.5, 2.5)^3 around a [-2, 2)^3 domain: about half inside.
Gas global_gas(std::size_t n) {
  Gas g;
  for (std::size_t i = 0; i < n; ++i) {
    g.x.push_back({5 * u01(i, 0) - 2.5, 5 * u01(i, 1) - 2.5, 5 * u01(i, 2) - 2.5});
    g.v.push_back({2 * u01(i, 3) - 1 + 0.5, 2 * u01(i, 4) - 1, 2 * u01(i, 5) - 1});  // a bulk flow along x
    g.m.push_back(0.5 + 1.5 * u01(i, 6));
    g.rho.push_back(std::pow(10.0, 2 * u01(i, 7) - 1));
    g.id.push_back(1000 + i);
  }
  return g;
}

Gas local_part(const Gas& g) {
  Gas l;
  const auto r = static_cast<std::size_t>(world_rank()), s = static_cast<std::size_t>(world_size());
  for (std::size_t i = r; i < g.size(); i += s) {
    l.x.push_back(g.x[i]);
    l.v.push_back(g.v[i]);
    l.m.push_back(g.m[i]);
    l.rho.push_back(g.rho[i]);
    l.id.push_back(g.id[i]);
  }
  return l;
}

// 1/2 sum m (|v1|^2 - |v0|^2) over all ranks, computed here from the two velocity sets.
double energy_added(const Gas& before, const Gas& after, MPI_Comm comm) {
  double e = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    const Vec3 d = after.v[i] - before.v[i];
    e += 0.5 * before.m[i] * (2 * dot(before.v[i], d) + norm2(d));
  }
  MPI_Allreduce(MPI_IN_PLACE, &e, 1, MPI_DOUBLE, MPI_SUM, comm);
  return e;
}

struct Scene {
  CubeLibrary library;
  TilingParams tiling;
  KickParams kick;
};

Scene make_setup(DensityFactor f, AmplitudeMode mode = AmplitudeMode::Exact) {
  CubeLibraryParams lp;
  lp.cube_count = 4;
  lp.points_per_side = 16;
  lp.seed = 99;
  Scene s{generate_cube_library(lp), {}, {}};
  s.tiling.cubes_x = s.tiling.cubes_y = s.tiling.cubes_z = 4;
  s.tiling.cube_size = 1.0;
  s.tiling.seed = 2024;
  s.kick.energy_per_injection = 0.05;
  s.kick.density_factor = f;
  s.kick.gravity_constant = 0.3;
  s.kick.amplitude_mode = mode;
  return s;
}

constexpr std::size_t kParticles = 3000;

// The coefficients of dE = a A^2 + b A (thesis eq. 2.16) for the field u = sign F(rho) I(x),
// F = sqrt(G rho), summed over all ranks from the particles, independently of the injector:
// a = 1/2 sum m |u|^2, b = sum m u.v.
struct Coefficients {
  double a, b;
};

Coefficients free_fall_coefficients(const KickInjector& injector, const Scene& s, const Gas& gas,
                                    std::uint64_t injection, double sign) {
  double ab[2] = {0, 0};
  for (std::size_t k = 0; k < gas.size(); ++k) {
    const auto at = injector.tiling().locate(gas.x[k]);
    if (!at) continue;
    const Vec3 u = interpolate_cube(s.library.view(), injector.tiling().member(at->cell, injection), at->fx, at->fy,
                                    at->fz) *
                   (sign * std::sqrt(s.kick.gravity_constant * gas.rho[k]));
    ab[0] += 0.5 * gas.m[k] * norm2(u);
    ab[1] += gas.m[k] * dot(u, gas.v[k]);
  }
  MPI_Allreduce(MPI_IN_PLACE, ab, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  return {ab[0], ab[1]};
}

}  // namespace

// Every injection adds exactly dE_in (1e-9 relative), for each F and both
// signs, with unequal masses, on this rank count; and the kicks equal the 1-rank kicks.
TEST(TurbulenceKick, ExactModeAddsExactlyDeltaEAndMatchesOneRank) {
  const Gas global = global_gas(kParticles);
  double worst = 0;
  for (auto f : {DensityFactor::One, DensityFactor::FreeFall, DensityFactor::Snowplough}) {
    const Scene s = make_setup(f);
    const KickInjector injector(s.library.view(), s.tiling, s.kick);
    Gas mine = local_part(global);
    Gas alone = global;
    for (std::uint64_t injection = 0; injection < 6; ++injection) {
      const Gas before = mine;
      const InjectionRecord rec = injector.inject(injection, mine.view(), MPI_COMM_WORLD);
      const InjectionRecord ref = injector.inject(injection, alone.view(), MPI_COMM_SELF);
      ASSERT_TRUE(rec.applied) << rec.warning;
      EXPECT_EQ(rec.sign, injection % 2 == 0 ? +1 : -1);
      const double measured = energy_added(before, mine, MPI_COMM_WORLD);
      EXPECT_NEAR(measured, s.kick.energy_per_injection, 1e-9 * s.kick.energy_per_injection)
          << "F " << int(f) << " injection " << injection;
      EXPECT_NEAR(rec.energy_injected, s.kick.energy_per_injection, 1e-9 * s.kick.energy_per_injection);
      worst = std::max(worst, std::abs(measured / s.kick.energy_per_injection - 1));
      // The same kicks as on one rank: same cells, same A to round-off, same dv.
      EXPECT_EQ(rec.particles_kicked, ref.particles_kicked);
      EXPECT_GT(rec.particles_kicked, kParticles / 4);
      EXPECT_NEAR(rec.amplitude, ref.amplitude, 1e-12 * ref.amplitude);
      for (std::size_t k = 0; k < mine.size(); ++k) {
        const std::size_t i = static_cast<std::size_t>(world_rank()) + k * static_cast<std::size_t>(world_size());
        const Vec3 d = mine.v[k] - alone.v[i];
        ASSERT_LT(norm(d), 1e-12) << "particle " << mine.id[k];
      }
    }
  }
  if (world_rank() == 0)
    std::printf("    %d rank(s): largest |dE_measured / dE_in - 1| over F = 0, 1, 2 and both signs: %.2e\n",
                world_size(), worst);
}

// The hard case of the exact mode: dE_in = 1e-8 of the kinetic energy of a rotating flow, so
// a A^2 and b A are each up to ~1e5 dE_in and cancel (the regime of the thesis CMZ). Still
// exact to 1e-9, both signs, on this rank count.
TEST(TurbulenceKick, ExactModeStaysExactWhenDeltaEIsTinyAgainstTheFlow) {
  Gas global = global_gas(kParticles);
  double kinetic = 0;
  for (std::size_t i = 0; i < global.size(); ++i) {
    const Vec3& x = global.x[i];
    const double r = std::hypot(x.x, x.y) + 1e-3;
    global.v[i] = Vec3{-x.y / r, x.x / r, 0} * 100.0;
    kinetic += 0.5 * global.m[i] * norm2(global.v[i]);
  }
  Scene s = make_setup(DensityFactor::FreeFall);
  s.kick.energy_per_injection = 1e-8 * kinetic;
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Gas mine = local_part(global);
  double worst = 0, largest_cross = 0;
  for (std::uint64_t injection = 0; injection < 20; ++injection) {
    const Gas before = mine;
    const InjectionRecord rec = injector.inject(injection, mine.view(), MPI_COMM_WORLD);
    ASSERT_TRUE(rec.applied);
    const double measured = energy_added(before, mine, MPI_COMM_WORLD);
    EXPECT_NEAR(measured, s.kick.energy_per_injection, 1e-9 * s.kick.energy_per_injection) << injection;
    worst = std::max(worst, std::abs(measured / s.kick.energy_per_injection - 1));
    // How large the cancelling terms were: 1/2 sum m |dv|^2 against dE_in.
    double kick_energy = 0;
    for (std::size_t k = 0; k < mine.size(); ++k) kick_energy += 0.5 * mine.m[k] * norm2(mine.v[k] - before.v[k]);
    MPI_Allreduce(MPI_IN_PLACE, &kick_energy, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    largest_cross = std::max(largest_cross, kick_energy / s.kick.energy_per_injection);
  }
  EXPECT_GT(largest_cross, 100);  // the test does exercise the cancellation
  if (world_rank() == 0)
    std::printf("    dE_in = 1e-8 KE: largest |dE_measured / dE_in - 1| = %.2e with a A^2 up to %.1e dE_in\n", worst,
                largest_cross);
}

// Eq. 4.4 particle by particle: dv_i = sign A F(rho_i) I(x_i) with I from the tiling's draw
// and trilinear lookup, and exactly zero outside the domain and in inactive cells.
TEST(TurbulenceKick, KickIsSignTimesAFTimesIAndZeroElsewhere) {
  const Gas global = global_gas(kParticles);
  Scene s = make_setup(DensityFactor::Snowplough);
  s.tiling.active_cubes = 9;  // of 64
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  for (std::uint64_t injection : {4u, 7u}) {
    Gas mine = local_part(global);
    const Gas before = mine;
    const InjectionRecord rec = injector.inject(injection, mine.view(), MPI_COMM_WORLD);
    ASSERT_TRUE(rec.applied);
    EXPECT_EQ(rec.sign, injection % 2 == 0 ? +1 : -1);
    const ActiveCells active = injector.tiling().active_cells(injection);
    double kicked = 0, outside = 0;
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const auto at = injector.tiling().locate(mine.x[k]);
      if (!at || !active.contains(at->cell)) {
        // Bitwise unchanged: no stale or round-off kick.
        EXPECT_EQ(mine.v[k], before.v[k]) << "particle " << mine.id[k];
        outside += !at;
        continue;
      }
      ++kicked;
      const Vec3 field = interpolate_cube(s.library.view(), injector.tiling().member(at->cell, injection), at->fx,
                                          at->fy, at->fz);
      const Vec3 expected = field * (rec.sign * rec.amplitude * std::pow(mine.rho[k], -0.25));
      EXPECT_LT(norm(mine.v[k] - before.v[k] - expected), 1e-12 * (1 + norm(expected)));
    }
    double counts[2] = {kicked, outside};
    MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    EXPECT_EQ(rec.particles_kicked, static_cast<std::uint64_t>(counts[0]));
    EXPECT_GT(counts[1], kParticles / 4);  // the test does exercise outside particles
    EXPECT_GT(counts[0], 20);
    EXPECT_LT(counts[0], kParticles / 4);  // and inactive cells
  }
}

// Unbiased mode: A = sqrt(dE / a), a = 1/2 sum m F^2 |I|^2, whatever the velocities; the
// injected energy is dE + b A, not dE.
TEST(TurbulenceKick, UnbiasedModeAmplitude) {
  const Gas global = global_gas(kParticles);
  const Scene s = make_setup(DensityFactor::FreeFall, AmplitudeMode::Unbiased);
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Gas mine = local_part(global);
  const Gas before = mine;
  const InjectionRecord rec = injector.inject(3, mine.view(), MPI_COMM_WORLD);
  ASSERT_TRUE(rec.applied);
  const Coefficients c = free_fall_coefficients(injector, s, before, 3, -1.0);  // injection 3: sign -1
  EXPECT_NEAR(rec.amplitude, std::sqrt(s.kick.energy_per_injection / c.a), 1e-12 * rec.amplitude);
  const double expected = s.kick.energy_per_injection + c.b * rec.amplitude;
  EXPECT_NEAR(energy_added(before, mine, MPI_COMM_WORLD), expected, 1e-9 * std::abs(expected));
}

// Thesis mode (thesis §2.8): A is the larger root of dE = a A^2 + b A for the unsigned field
// u = F I, then multiplied by the injection's sign. On a sign +1 injection that adds dE
// exactly; on a sign -1 injection it adds a A^2 - b A = dE - 2 b A, which the record and the
// velocities both show. a and b are summed here from the particles, independently of the
// injector; b != 0 (the bulk flow along x), so the two energies differ.
TEST(TurbulenceKick, ThesisModeFlipsTheRootAndAddsAA2MinusBA) {
  const Gas global = global_gas(kParticles);
  const Scene s = make_setup(DensityFactor::FreeFall, AmplitudeMode::Thesis);
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  for (std::uint64_t injection : {2u, 3u}) {
    Gas mine = local_part(global);
    const Gas before = mine;
    const InjectionRecord rec = injector.inject(injection, mine.view(), MPI_COMM_WORLD);
    ASSERT_TRUE(rec.applied);
    const Coefficients c = free_fall_coefficients(injector, s, before, injection, +1.0);  // the unsigned field
    const double a = c.a, b = c.b, e = s.kick.energy_per_injection;
    const double larger_root = (-b + std::sqrt(b * b + 4 * a * e)) / (2 * a);
    EXPECT_NEAR(rec.amplitude, larger_root, 1e-10 * larger_root);
    EXPECT_GT(std::abs(b * larger_root), 0.1 * e);  // the test does tell the two energies apart
    const double signed_root = rec.sign * larger_root;
    const double expected = a * signed_root * signed_root + b * signed_root;  // a A^2 - b A for sign -1
    EXPECT_NEAR(energy_added(before, mine, MPI_COMM_WORLD), expected, 1e-9 * std::abs(expected)) << injection;
    EXPECT_NEAR(rec.energy_injected, expected, 1e-9 * std::abs(expected));
    EXPECT_EQ(rec.sign, injection % 2 == 0 ? +1 : -1);
  }
}

// Bulk-motion removal: the kick's momentum vanishes in every cell, the energy stays exact.
TEST(TurbulenceKick, CubeMeanRemovalZeroesEachCellsMomentum) {
  const Gas global = global_gas(kParticles);
  Scene s = make_setup(DensityFactor::FreeFall);
  s.kick.remove_cube_mean = true;
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Scene plain = make_setup(DensityFactor::FreeFall);
  const KickInjector without(plain.library.view(), plain.tiling, plain.kick);
  for (std::uint64_t injection : {0u, 1u}) {
    Gas mine = local_part(global);
    const Gas before = mine;
    const InjectionRecord rec = injector.inject(injection, mine.view(), MPI_COMM_WORLD);
    ASSERT_TRUE(rec.applied);
    EXPECT_NEAR(energy_added(before, mine, MPI_COMM_WORLD), s.kick.energy_per_injection,
                1e-9 * s.kick.energy_per_injection);
    std::vector<double> p(3 * 64, 0.0);
    double scale = 0;
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const auto at = injector.tiling().locate(mine.x[k]);
      if (!at) continue;
      const Vec3 dp = (mine.v[k] - before.v[k]) * mine.m[k];
      for (int c = 0; c < 3; ++c) p[3 * at->cell + c] += dp[c];
      scale += norm(dp);
    }
    MPI_Allreduce(MPI_IN_PLACE, p.data(), 3 * 64, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
    for (double pc : p) EXPECT_LT(std::abs(pc), 1e-12 * scale);
    EXPECT_LT(norm(rec.momentum_added), 1e-12 * scale);
    // Without removal, F = sqrt(G rho) kicks do carry net momentum.
    Gas other = local_part(global);
    const InjectionRecord r2 = without.inject(injection, other.view(), MPI_COMM_WORLD);
    EXPECT_GT(norm(r2.momentum_added), 1e-3 * scale);
  }
}

// The injector's threads (OMP_NUM_THREADS) split the particles into ranges and join what they
// kick in order: the kicks, the amplitude and the energy are bit for bit those of one thread,
// with and without the cube mean removal, and a bad density is reported for the first such
// particle whatever thread holds it.
TEST(TurbulenceKick, ResultsDoNotDependOnTheThreadCount) {
  // The thread count this test sets is given back at its end, however it ends, so that the
  // tests after it run with the binary's own.
  struct RestoreThreads {
    int count = omp_get_max_threads();
    ~RestoreThreads() { omp_set_num_threads(count); }
  } restore;
  const Gas global = global_gas(30000);  // several threads' ranges of 4096
  for (bool remove_mean : {false, true}) {
    Scene s = make_setup(DensityFactor::FreeFall);
    s.kick.remove_cube_mean = remove_mean;
    const KickInjector injector(s.library.view(), s.tiling, s.kick);
    std::vector<Gas> kicked;
    std::vector<InjectionRecord> records;
    for (int threads : {1, 2, 3}) {
      omp_set_num_threads(threads);
      Gas mine = local_part(global);
      records.push_back(injector.inject(3, mine.view(), MPI_COMM_WORLD));
      kicked.push_back(mine);
    }
    for (std::size_t r = 1; r < kicked.size(); ++r) {
      EXPECT_EQ(records[r].amplitude, records[0].amplitude) << "remove_mean " << remove_mean;
      EXPECT_EQ(records[r].energy_injected, records[0].energy_injected);
      EXPECT_EQ(records[r].particles_kicked, records[0].particles_kicked);
      for (std::size_t k = 0; k < kicked[0].size(); ++k)
        ASSERT_TRUE(kicked[r].v[k] == kicked[0].v[k]) << "particle " << kicked[0].id[k] << ", " << r + 1 << " threads";
    }
  }
  Scene s = make_setup(DensityFactor::FreeFall);
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Gas bad = global_gas(30000);
  // Two particles inside the domain, in the second and in the third of three threads' ranges.
  const auto inside_from = [&](std::size_t i) {
    while (!injector.tiling().locate(bad.x[i])) ++i;
    return i;
  };
  const std::size_t first = inside_from(15000), second = inside_from(25000);
  bad.rho[first] = bad.rho[second] = -1;
  omp_set_num_threads(3);
  try {
    injector.inject(0, bad.view(), MPI_COMM_SELF);
    ADD_FAILURE() << "no error for negative densities";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ID " + std::to_string(bad.id[first]) + " "), std::string::npos) << e.what();
  }
}

// No particle in the domain: a = 0, a warning, no kick, no NaN, no exit.
TEST(TurbulenceKick, NoRootGivesAWarningAndNoKick) {
  Gas global = global_gas(200);
  for (auto& x : global.x) x += Vec3{10, 0, 0};  // all outside
  const Scene s = make_setup(DensityFactor::One);
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Gas mine = local_part(global);
  const Gas before = mine;
  const InjectionRecord rec = injector.inject(0, mine.view(), MPI_COMM_WORLD);
  EXPECT_FALSE(rec.applied);
  EXPECT_NE(rec.warning.find("no kick"), std::string::npos);
  EXPECT_EQ(rec.amplitude, 0.0);
  EXPECT_EQ(rec.particles_kicked, 0u);
  for (std::size_t k = 0; k < mine.size(); ++k) EXPECT_EQ(mine.v[k], before.v[k]);
}

// A density F cannot use stops every rank with an Error naming the particle's rank.
TEST(TurbulenceKick, BadDensityIsAnErrorOnEveryRank) {
  Gas global = global_gas(400);
  std::size_t inside = 0;
  while (std::abs(global.x[inside].x) >= 2 || std::abs(global.x[inside].y) >= 2 || std::abs(global.x[inside].z) >= 2)
    ++inside;
  global.rho[inside] = 0;
  const Scene s = make_setup(DensityFactor::Snowplough);
  const KickInjector injector(s.library.view(), s.tiling, s.kick);
  Gas mine = local_part(global);
  try {
    injector.inject(0, mine.view(), MPI_COMM_WORLD);
    FAIL() << "no Error";
  } catch (const Error& e) {
    const bool holder = inside % static_cast<std::size_t>(world_size()) == static_cast<std::size_t>(world_rank());
    if (holder) {
      EXPECT_NE(std::string(e.what()).find("particle ID " + std::to_string(1000 + inside)), std::string::npos);
    }
  }
}

// The driver: cadence, alternating signs, one injection index per injection, and a restart
// from the saved state (and velocities) that repeats the same injections bit for bit.
TEST(CubeKicksDriver, InjectsOnCadenceWithAlternatingSignsAndRestarts) {
  const Gas global = global_gas(1000);
  const Scene s = make_setup(DensityFactor::FreeFall);
  auto library = std::make_shared<CubeLibrary>(s.library);
  CubeKicks driver(library, library->view(), s.tiling, s.kick, CadenceParams{2, 0});
  Gas mine = local_part(global);
  std::vector<InjectionRecord> records;
  CadenceState state_at_5;
  Gas gas_at_5;
  for (long step = 0; step <= 10; ++step) {
    if (step == 5) {
      state_at_5 = driver.state();
      gas_at_5 = mine;
    }
    if (driver.due(step, 0)) records.push_back(driver.inject(step, 0, mine.view(), MPI_COMM_WORLD));
  }
  ASSERT_EQ(records.size(), 5u);  // steps 2, 4, 6, 8, 10
  for (std::size_t j = 0; j < records.size(); ++j) {
    EXPECT_EQ(records[j].injection, j);
    EXPECT_EQ(records[j].sign, j % 2 == 0 ? +1 : -1);
    EXPECT_NEAR(records[j].energy_injected, s.kick.energy_per_injection, 1e-9 * s.kick.energy_per_injection);
    EXPECT_TRUE(records[j].warning.empty());
  }
  CubeKicks resumed(library, library->view(), s.tiling, s.kick, CadenceParams{2, 0}, 5);
  resumed.restore(state_at_5);
  std::vector<InjectionRecord> tail;
  for (long step = 5; step <= 10; ++step)
    if (resumed.due(step, 0)) tail.push_back(resumed.inject(step, 0, gas_at_5.view(), MPI_COMM_WORLD));
  ASSERT_EQ(tail.size(), 3u);
  for (std::size_t j = 0; j < tail.size(); ++j) {
    EXPECT_EQ(tail[j].injection, records[j + 2].injection);
    EXPECT_EQ(tail[j].sign, records[j + 2].sign);
    EXPECT_EQ(tail[j].amplitude, records[j + 2].amplitude);
    EXPECT_EQ(tail[j].particles_kicked, records[j + 2].particles_kicked);
  }
  EXPECT_EQ(gas_at_5.v, mine.v);
  EXPECT_EQ(resumed.state(), driver.state());
}
