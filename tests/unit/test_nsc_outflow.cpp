// The artificial NSC outflow (thesis eq. 4.7): speeds for hand-computed cases, nothing outside
// R_out or below n_0, the direction, the energy it reports, the particle-store overload and
// from_params.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "potentials/smbh_nsc.hpp"
#include "turbulence/nsc_outflow.hpp"

using gcturb::Vec3;
using gcturb::potentials::SmbhNsc;
using gcturb::turbulence::NscOutflow;

namespace {

gcturb::Units pc_units() {  // pc, Msun, km/s
  return gcturb::Units::from_cgs(gcturb::cgs::parsec, gcturb::cgs::solar_mass, gcturb::cgs::km, 2.0);
}
const gcturb::Units kUnits = pc_units();

NscOutflow thesis_outflow() {
  return NscOutflow(NscOutflow::thesis_parameters(kUnits), SmbhNsc(SmbhNsc::thesis_parameters(kUnits)));
}

struct FakeParameters {
  std::map<std::string, double, std::less<>> values;
  double real(std::string_view key) const { return values.at(std::string(key)); }
  std::string where(std::string_view) const { return "cnd.param:20"; }
};

}  // namespace

// Eq. 4.7 at given (r, n), against values computed by hand (python, the same
// CGS constants: G = 4.300917549715533e-3 pc (km/s)^2/Msun, M(<r) = 4e6 (r^2/(r^2+eps^2))^1.5
// + 98.6^2 r^3 / (G (4 + r^2)), v = 0.15 sqrt(10/n) sqrt(2 G M(<r) / r)).
TEST(NscOutflow, SpeedForHandComputedCases) {
  const NscOutflow outflow = thesis_outflow();
  struct Case { double r, n, speed; };
  for (const Case c : {Case{1.0, 40.0, 14.676057787165265}, Case{0.5, 10.0, 39.66278336160084},
                       Case{1.4, 1e5, 0.2639705959191117}, Case{0.1, 250.0, 17.467744699207454}}) {
    const double got = outflow.speed(c.r, c.n);
    std::printf("[NscOutflow] r = %.2f pc, n = %g cm^-3: %.12f km/s (by hand %.12f)\n", c.r, c.n, got, c.speed);
    EXPECT_NEAR(got / c.speed, 1.0, 1e-12);
  }
  // v_esc = sqrt(2 G M(<r) / r) = sqrt(2) v_circ for this choice of M(<r)
  EXPECT_NEAR(outflow.escape_speed(1.0), std::sqrt(2.0) * outflow.mass_model().circular_speed(1.0), 1e-12);
}

TEST(NscOutflow, NothingOutsideTheRadiusOrBelowTheThreshold) {
  const NscOutflow outflow = thesis_outflow();
  EXPECT_EQ(outflow.speed(1.5, 100.0), 0.0);   // r = R_out: outside (r < R_out acts)
  EXPECT_EQ(outflow.speed(1.6, 100.0), 0.0);
  EXPECT_EQ(outflow.speed(20.0, 1e6), 0.0);
  EXPECT_EQ(outflow.speed(1.0, 9.999), 0.0);   // n < n_0
  EXPECT_EQ(outflow.speed(1.0, 0.0), 0.0);
  EXPECT_EQ(outflow.speed(0.0, 100.0), 0.0);   // r = 0: no outward direction
  EXPECT_GT(outflow.speed(1.4999, 10.0), 0.0);
  // n = n_0 exactly: the largest speed, f v_esc
  EXPECT_NEAR(outflow.speed(1.0, 10.0), 0.15 * outflow.escape_speed(1.0), 1e-14);
  Vec3 v{3, -2, 1};
  const Vec3 v0 = v;
  EXPECT_EQ(outflow.apply({2.0, 0.0, 0.0}, v, 1.0, 1e3), 0.0);
  EXPECT_EQ(outflow.apply({0.5, 0.5, 0.0}, v, 1.0, 5.0), 0.0);
  EXPECT_EQ(outflow.apply({0.0, 0.0, 0.0}, v, 1.0, 1e3), 0.0);
  EXPECT_EQ(v, v0);
}

TEST(NscOutflow, PushIsRadialAndItsEnergyIsCounted) {
  const NscOutflow outflow = thesis_outflow();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int n = 2000;
  std::vector<Vec3> x(n), v(n), v_before;
  std::vector<double> m(n), density(n);
  for (int i = 0; i < n; ++i) {
    x[i] = Vec3{u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5} * 5.0;  // |x| up to 4.3 pc
    v[i] = Vec3{u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5} * 200.0;
    m[i] = 0.01 + 0.1 * u01(rng);
    density[i] = std::pow(10.0, 5.0 * u01(rng));  // 1 to 1e5 cm^-3
  }
  v_before = v;
  const double added = outflow.apply(x, v, m, density);
  double expected = 0, pushed = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 dv = v[i] - v_before[i];
    const double r = norm(x[i]);
    const double s = (r < 1.5 && density[i] >= 10.0) ? 0.15 * std::sqrt(10.0 / density[i]) * outflow.escape_speed(r) : 0.0;
    EXPECT_NEAR(norm(dv), s, 1e-12 * (1 + s)) << i;
    if (s > 0) {
      ++pushed;
      EXPECT_NEAR(dot(dv, x[i]) / (norm(dv) * r), 1.0, 1e-14) << "outward, radial: " << i;
    }
    expected += 0.5 * m[i] * (norm2(v[i]) - norm2(v_before[i]));
  }
  std::printf("[NscOutflow] %g of %d particles pushed; energy added %.6e (recomputed %.6e) Msun (km/s)^2\n",
              pushed, n, added, expected);
  EXPECT_GT(pushed, 50);
  EXPECT_NEAR(added / expected, 1.0, 1e-10);
  std::vector<double> short_list(n - 1);
  EXPECT_THROW((void)outflow.apply(x, v, short_list, density), gcturb::Error);
}

// The particle-store overload: gas only, n = rho / (mu m_p) from the units.
TEST(NscOutflow, ParticleStore) {
  const NscOutflow outflow = thesis_outflow();
  gcturb::ParticleStore p;
  p.resize(3);
  p.type = {0, 0, 1};  // two gas particles, then a collisionless one
  p.position = {{1.0, 0, 0}, {0, 0.5, 0}, {0.5, 0, 0}};
  p.velocity = {{0, 100, 0}, {0, 0, 0}, {0, 0, 0}};
  p.mass = {0.05, 0.05, 1.0};
  const double n0 = 40.0, code_density = n0 * kUnits.mean_molecular_weight * gcturb::cgs::proton_mass / kUnits.density_g_per_cm3;
  p.density = {code_density, 1e-30, code_density};  // the second is below n_0
  const double added = outflow.apply(p, kUnits);
  EXPECT_NEAR(p.velocity[0].x / 14.676057787165265, 1.0, 1e-12);  // the (1 pc, 40 cm^-3) case
  EXPECT_EQ(p.velocity[0].y, 100.0);
  EXPECT_EQ(p.velocity[1], Vec3{});
  EXPECT_EQ(p.velocity[2], Vec3{}) << "collisionless particles feel no outflow";
  EXPECT_NEAR(added, 0.5 * 0.05 * 14.676057787165265 * 14.676057787165265, 1e-10);
}

TEST(NscOutflow, FromParams) {
  const FakeParameters keys{{{"OutflowRadius", 1.5}, {"OutflowThresholdDensity", 10.0}, {"OutflowFraction", 0.15},
                             {"BlackHoleMass", 4e6}, {"BlackHoleSoftening", 0.01}, {"NscCircularSpeed", 98.6},
                             {"NscCoreRadius", 2.0}, {"BlackHoleTimestepFactor", 0.02}}};
  const NscOutflow outflow = NscOutflow::from_params(keys, kUnits);
  EXPECT_NEAR(outflow.speed(1.0, 40.0) / 14.676057787165265, 1.0, 1e-12);
  for (const char* key : {"OutflowRadius", "OutflowThresholdDensity", "OutflowFraction"}) {
    FakeParameters bad = keys;
    bad.values[key] = 0.0;
    try {
      (void)NscOutflow::from_params(bad, kUnits);
      ADD_FAILURE() << key << " = 0 was accepted";
    } catch (const gcturb::Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("cnd.param:20: ") + key), std::string::npos) << e.what();
    }
  }
}
