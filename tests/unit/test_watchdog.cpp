// The run's watchdog (src/run/watchdog.hpp) on hand-made particle states, on any rank count:
// a quiet state passes; an energy jump the sources do not account for, a particle above the
// speed limit and a NaN each stop the run with a message naming the particle (held by the last
// rank), the same message on every rank; an unbound particle at a physical speed, and energy
// the sources account for, pass. Written for the generic build (no external potential,
// inertial frame, adiabatic gas, self-gravity): the gas has Phi = -1 (escape speed sqrt 2),
// P = rho = 1 (sound speed sqrt(5/3)), so the speed limit is 10 sqrt 2 = 14.14.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "config.hpp"
#include "core/error.hpp"
#include "core/particles.hpp"
#include "run/watchdog.hpp"
#include "mpi_test_support.hpp"

using gcturb::Vec3;
using gcturb::run::Watchdog;
using gcturb::run::WatchdogSettings;
using gcturb::run::WatchdogSources;

namespace {

constexpr bool kGenericBuild = !gcturb::config::Potential::present && !gcturb::config::Frame::present &&
                               !gcturb::config::Eos::isothermal && gcturb::config::self_gravity;
constexpr std::size_t kPerRank = 50;

const gcturb::config::Potential kPotential{};
const gcturb::config::Frame kFrame{};
const gcturb::config::ExternalPressure kExternal{};

WatchdogSettings settings() {
  WatchdogSettings s;
  s.energy_tolerance = 1e-3;
  s.speed_factor = 10;
  return s;
}

// kPerRank gas particles per rank, IDs from 1 in rank order, moving at 0.1.
gcturb::ParticleStore quiet_gas() {
  gcturb::ParticleStore p;
  p.resize(kPerRank);
  const int rank = gcturb::testing::comm_rank();
  for (std::size_t i = 0; i < kPerRank; ++i) {
    p.id[i] = static_cast<std::uint64_t>(rank) * kPerRank + i + 1;
    p.type[i] = 0;
    p.position[i] = {static_cast<double>(i), static_cast<double>(rank), 0.0};
    p.velocity[i] = {0.1, 0.0, 0.0};
    p.mass[i] = 1;
    p.potential[i] = -1;
    p.density[i] = p.pressure[i] = p.entropy[i] = p.grad_h_factor[i] = 1;
    p.internal_energy[i] = 1.5;
    p.smoothing_length[i] = 1;
  }
  return p;
}

bool last_rank() { return gcturb::testing::comm_rank() == gcturb::testing::comm_size() - 1; }
std::uint64_t last_id() { return static_cast<std::uint64_t>(gcturb::testing::comm_size()) * kPerRank; }

// The message of the Error that check() throws (empty: none).
std::string trip_message(Watchdog& w, const gcturb::ParticleStore& p, const WatchdogSources& s, long step) {
  try {
    w.check(p, s, step, 0.01 * static_cast<double>(step), 0.01, MPI_COMM_WORLD);
  } catch (const gcturb::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Watchdog, QuietRunPasses) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  for (long step = 1; step <= 3; ++step) EXPECT_EQ(trip_message(w, p, {}, step), "");
}

TEST(Watchdog, SpeedAboveTheLimitStops) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  ASSERT_EQ(trip_message(w, p, {}, 1), "");
  // Unbound (above sqrt 2) but physical: passes. The energy this puts in is accounted for.
  WatchdogSources s;
  if (last_rank()) p.velocity[kPerRank - 1] = {5.0, 0.0, 0.0};
  s.injected_turbulence = 0.5 * (25 - 0.01);
  ASSERT_EQ(trip_message(w, p, s, 2), "");
  // 10 sqrt 2 x 1.01: stops, naming the particle, its speed and the limit.
  const double speed = 10 * std::sqrt(2.0) * 1.01;
  if (last_rank()) p.velocity[kPerRank - 1] = {0.0, speed, 0.0};
  s.injected_turbulence += 0.5 * (speed * speed - 25);
  const std::string m = trip_message(w, p, s, 3);
  EXPECT_NE(m.find("watchdog: step 3"), std::string::npos) << m;
  EXPECT_NE(m.find("particle ID " + std::to_string(last_id()) + " (gas)"), std::string::npos) << m;
  EXPECT_NE(m.find("speed 14.2836"), std::string::npos) << m;
  EXPECT_NE(m.find("= 14.1421"), std::string::npos) << m;
  EXPECT_NE(m.find("dominant term"), std::string::npos) << m;
}

TEST(Watchdog, SpeedFactorZeroTurnsTheSpeedCheckOff) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  WatchdogSettings off = settings();
  off.speed_factor = 0;
  off.energy_tolerance = 0;
  Watchdog w(off, kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  if (last_rank()) p.velocity[0] = {1e6, 0.0, 0.0};
  EXPECT_EQ(trip_message(w, p, {}, 1), "");
}

TEST(Watchdog, KickRaisesTheLimit) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  if (last_rank()) p.velocity[0] = {100.0, 0.0, 0.0};
  WatchdogSources s;
  s.injected_turbulence = 1;
  s.last_kick_speed = 20;  // the limit becomes 10 x 20
  EXPECT_EQ(trip_message(w, p, s, 1), "");
}

// Where the potential's zero is not at infinity (the NSC's logarithmic potential) |Phi|
// understates the speed gravity can give, and 2 |g| r bounds it: a particle at 20 with
// |g| r = 12.5 (escape speed 5, limit 50) passes, though 20 is above 10 sqrt(2 |Phi|) = 14.1.
TEST(Watchdog, AccelerationTimesRadiusRaisesTheLimit) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  ASSERT_EQ(trip_message(w, p, {}, 1), "");
  if (last_rank()) {
    const std::size_t i = kPerRank - 1;
    p.gravity_acceleration[i] = {-12.5 / norm(p.position[i]), 0.0, 0.0};
    p.velocity[i] = {0.0, 20.0, 0.0};
  }
  WatchdogSources s;
  s.injected_turbulence = 0.5 * (400 - 0.01);
  EXPECT_EQ(trip_message(w, p, s, 2), "");
}

TEST(Watchdog, UnaccountedEnergyJumpStops) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  ASSERT_EQ(trip_message(w, p, {}, 1), "");
  // Every particle from 0.1 to 0.5: E_kin + 0.12 per particle, of a scale of 2.005 per particle
  // (E_kin 0.005, |E_pot| 0.5, E_int 1.5), 6e-2 > 1e-3.
  for (auto& v : p.velocity) v = {0.5, 0.0, 0.0};
  const std::string m = trip_message(w, p, {}, 2);
  EXPECT_NE(m.find("the energy changed by"), std::string::npos) << m;
  EXPECT_NE(m.find("above WatchdogEnergyTolerance 0.001"), std::string::npos) << m;
  EXPECT_NE(m.find("the fastest: particle ID"), std::string::npos) << m;
}

TEST(Watchdog, AccountedEnergyPasses) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  ASSERT_EQ(trip_message(w, p, {}, 1), "");
  for (auto& v : p.velocity) v = {0.5, 0.0, 0.0};
  WatchdogSources s;
  s.injected_turbulence = 0.12 * static_cast<double>(kPerRank * static_cast<std::size_t>(gcturb::testing::comm_size()));
  EXPECT_EQ(trip_message(w, p, s, 2), "");
}

TEST(Watchdog, NanStops) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  ASSERT_EQ(trip_message(w, p, {}, 1), "");
  if (last_rank()) p.entropy[7] = std::numeric_limits<double>::quiet_NaN();
  const std::string m = trip_message(w, p, {}, 2);
  EXPECT_NE(m.find("1 particles have a non-finite position, velocity or entropy"), std::string::npos) << m;
  EXPECT_NE(m.find("particle ID " + std::to_string(last_id() - kPerRank + 8) + " (gas): entropy nan"),
            std::string::npos)
      << m;
}

TEST(Watchdog, InfiniteVelocityStops) {
  if (!kGenericBuild) GTEST_SKIP() << "written for the generic build";
  Watchdog w(settings(), kPotential, kFrame, kExternal);
  gcturb::ParticleStore p = quiet_gas();
  if (last_rank()) p.velocity[3].y = std::numeric_limits<double>::infinity();
  const std::string m = trip_message(w, p, {}, 1);
  EXPECT_NE(m.find("velocity (0.1, inf, 0)"), std::string::npos) << m;
}

}  // namespace
