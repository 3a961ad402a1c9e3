// Sgr A* + nuclear star cluster (thesis §4.2.1): forces against finite differences, the
// circular speed against eqs. 4.2-4.3 by hand, the enclosed mass against Gauss's law,
// circular orbits over 100 periods, the step limit, from_params in two unit systems.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "potentials/inertial_frame.hpp"
#include "potentials/smbh_nsc.hpp"

using gcturb::Vec3;
using gcturb::potentials::SmbhNsc;
using gcturb::potentials::SmbhNscParameters;

namespace {

constexpr double kPi = std::numbers::pi;

gcturb::Units units(double length_cm, double mass_g, double velocity_cm_per_s) {
  return gcturb::Units::from_cgs(length_cm, mass_g, velocity_cm_per_s, 2.35);
}
const gcturb::Units kUnits = units(gcturb::cgs::parsec, gcturb::cgs::solar_mass, gcturb::cgs::km);  // pc, Msun, km/s

// Eqs. 4.2-4.3 by hand, in pc, Msun, km/s (G from the same CGS constants).
constexpr double kG = 0.004300917549715533;
constexpr double kMbh = 4e6, kEps = 0.01, kVc = 98.6, kRc = 2.0;
double hand_circular_speed(double r, bool softened) {
  const double bh = softened ? kG * kMbh * r * r / std::pow(r * r + kEps * kEps, 1.5) : kG * kMbh / r;
  return std::sqrt(bh + kVc * kVc * r * r / (kRc * kRc + r * r));
}

template <class F>
double derivative(F&& f, const Vec3& x, int axis, double h) {
  const auto d = [&](double step) {
    Vec3 xp = x, xm = x;
    xp[axis] += step;
    xm[axis] -= step;
    return (f(xp) - f(xm)) / (2.0 * step);
  };
  return (4.0 * d(0.5 * h) - d(h)) / 3.0;
}

struct FakeParameters {
  std::map<std::string, double, std::less<>> values;
  double real(std::string_view key) const { return values.at(std::string(key)); }
  std::string where(std::string_view) const { return "cnd.param:12"; }
};
FakeParameters thesis_keys() {
  return {{{"BlackHoleMass", 4e6}, {"BlackHoleSoftening", 0.01}, {"NscCircularSpeed", 98.6},
           {"NscCoreRadius", 2.0}, {"BlackHoleTimestepFactor", 0.02}}};
}

}  // namespace

// a = -grad Phi to 1e-6 at 1000 random points, 0.05 pc < r < 20 pc.
TEST(SmbhNsc, AccelerationIsMinusGradientOfPotential) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const double r = 0.05 * std::pow(20.0 / 0.05, u01(rng)), mu = 2 * u01(rng) - 1, phi = 2 * kPi * u01(rng);
    const double s = std::sqrt(1 - mu * mu);
    const Vec3 x{r * s * std::cos(phi), r * s * std::sin(phi), r * mu};
    const auto pot = [&](const Vec3& y) { return model.potential(y); };
    const double h = 1e-3 * r;
    const Vec3 grad{derivative(pot, x, 0, h), derivative(pot, x, 1, h), derivative(pot, x, 2, h)};
    const Vec3 a = model.acceleration(x);
    worst = std::max(worst, norm(a + grad) / norm(a));
  }
  std::printf("[SmbhNsc] max |a + grad Phi| / |a| over 1000 points = %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
}

// The circular speed at 1.5, 3, 4.5 pc, from the module's force and from
// circular_speed(), equals eqs. 4.2-4.3 with the documented softening, to 1e-6.
TEST(SmbhNsc, CircularSpeedIsAnalytic) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  // hand values (python, same constants): 122.34481803827937, 111.64698316857296, 109.27647155405526
  const double literal[3] = {122.34481803827937, 111.64698316857296, 109.27647155405526};
  int k = 0;
  for (double r : {1.5, 3.0, 4.5}) {
    const double from_force = std::sqrt(r * norm(model.acceleration({0, r, 0})));
    const double hand = hand_circular_speed(r, true), unsoftened = hand_circular_speed(r, false);
    std::printf("[SmbhNsc] v_circ(%.1f pc) = %.10f km/s (force), %.10f (circular_speed), %.10f (by hand); "
                "unsoftened eq. 4.2: %.6f (softening changes it by %.1e)\n",
                r, from_force, model.circular_speed(r), hand, unsoftened, hand / unsoftened - 1.0);
    EXPECT_NEAR(from_force / hand, 1.0, 1e-6);
    EXPECT_NEAR(model.circular_speed(r) / hand, 1.0, 1e-6);
    EXPECT_NEAR(hand / literal[k++], 1.0, 1e-12);
    EXPECT_NEAR(hand / unsoftened, 1.0, 3e-5);  // what the 0.01 pc softening costs at r >= 1.5 pc
  }
}

// M(<r) is the mass Gauss's law gives for the module's force field, and the mass the thesis
// formula implies: BH + v_c^2 r^3 / (G (R_c^2 + r^2)).
TEST(SmbhNsc, EnclosedMass) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  for (double r : {0.1, 1.5, 3.0, 10.0}) {
    // flux through a sphere: the field is radial, so one point suffices; check a few anyway
    double flux = 0;
    for (const Vec3 n : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}, Vec3{0.6, 0, 0.8}})
      flux += 0.25 * 4 * kPi * r * r * dot(model.acceleration(n * r), n);
    const double gauss = -flux / (4 * kPi * kG);
    const double hand = kMbh * std::pow(r * r / (r * r + kEps * kEps), 1.5) + kVc * kVc * r * r * r / (kG * (kRc * kRc + r * r));
    EXPECT_NEAR(model.enclosed_mass(r) / gauss, 1.0, 1e-12) << r;
    EXPECT_NEAR(model.enclosed_mass(r) / hand, 1.0, 1e-12) << r;
  }
  std::printf("[SmbhNsc] M(<1.5 pc) = %.4e Msun (BH 4e6 + NSC %.4e)\n", model.enclosed_mass(1.5),
              model.enclosed_mass(1.5) - 4e6 * std::pow(2.25 / (2.25 + 1e-4), 1.5));
  EXPECT_NEAR(model.enclosed_mass(1.5) / 5220370.186523235, 1.0, 1e-12);
}

TEST(SmbhNsc, PotentialZeroPointAndSoftening) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  EXPECT_NEAR(model.potential({}), -kG * kMbh / kEps, 1e-9 * kG * kMbh / kEps);  // Phi_NSC(0) = 0
  // Eqs. 4.2 + 4.3 as printed, minus the constant v_c^2/2 ln(R_c^2) (units pc). The two terms
  // nearly cancel at 3 pc, so compare on the scale G M_bh / r.
  for (double r : {0.5, 3.0, 10.0}) {
    const double printed = -kG * kMbh / r + 0.5 * kVc * kVc * std::log(kRc * kRc + r * r);
    const double shifted = printed - 0.5 * kVc * kVc * std::log(kRc * kRc);
    const double softened = shifted + kG * kMbh / r - kG * kMbh / std::sqrt(r * r + kEps * kEps);
    const double scale = kG * kMbh / r;
    EXPECT_NEAR(model.potential({0, 0, r}), softened, 1e-12 * scale) << r;
    // the softening raises Phi by G M eps^2 / (2 r^3) = (eps/r)^2 / 2 of the scale
    EXPECT_NEAR(model.potential({0, 0, r}), shifted, 0.501 * kEps * kEps / (r * r) * scale) << r;
  }
  EXPECT_TRUE(is_finite(model.acceleration({})));
  EXPECT_EQ(norm(model.acceleration({})), 0.0);
}

// Circular orbits at 1.5, 3 and 4.5 pc stay circular for 100 orbits,
// integrated with the engine's KDK: once with 1000 steps per orbit, once with the module's
// own step limit.
TEST(SmbhNsc, CircularOrbitsStayCircular) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  const gcturb::potentials::Inertial frame;
  for (double r : {1.5, 3.0, 4.5}) {
    const double vc = model.circular_speed(r), period = 2 * kPi * r / vc;
    for (bool own_step : {false, true}) {
      const double dt = own_step ? model.timestep({r, 0, 0}, {0, vc, 0}) : period / 1000;
      const long steps = std::lround(100 * period / dt);
      Vec3 x{r, 0, 0}, v{0, vc, 0};
      double worst = 0, worst_speed = 0;
      for (long k = 0; k < steps; ++k) {
        frame.kick(v, x, model.acceleration(x), 0.5 * dt);
        x += v * dt;
        frame.kick(v, x, model.acceleration(x), 0.5 * dt);
        worst = std::max(worst, std::abs(norm(x) / r - 1));
        worst_speed = std::max(worst_speed, std::abs(norm(v) / vc - 1));
      }
      std::printf("[SmbhNsc] r = %.1f pc, period %.1f kyr, dt = %.1f yr (%s, %.0f steps/orbit): 100 orbits, "
                  "max |r/r0 - 1| = %.2e, max |v/v_c - 1| = %.2e\n",
                  r, period * kUnits.time_s / (1e3 * gcturb::cgs::year), dt * kUnits.time_s / gcturb::cgs::year,
                  own_step ? "module limit" : "period/1000", period / dt, worst, worst_speed);
      EXPECT_LT(worst, own_step ? 1e-3 : 1e-4);
      EXPECT_LT(worst_speed, own_step ? 1e-3 : 1e-4);
    }
  }
}

TEST(SmbhNsc, TimestepResolvesTheOrbitEverywhere) {
  const SmbhNsc model(SmbhNsc::thesis_parameters(kUnits));
  double previous = 0;
  for (double r : {0.0, 0.001, 0.01, 0.1, 1.5, 10.0}) {
    const double dt = model.timestep({0, 0, r}, {});
    EXPECT_TRUE(std::isfinite(dt) && dt > 0) << r;
    EXPECT_GE(dt, previous) << "the limit grows outwards";
    previous = dt;
    if (r > 0) {
      EXPECT_NEAR(dt, 0.02 * r / model.circular_speed(r), 1e-12 * dt);
    }
  }
  const double centre = model.timestep({}, {});
  EXPECT_NEAR(centre, 0.02 / std::sqrt(kG * kMbh / (kEps * kEps * kEps) + kVc * kVc / (kRc * kRc)), 1e-12 * centre);
}

TEST(SmbhNsc, FromParamsConvertsUnits) {
  const FakeParameters keys = thesis_keys();
  const gcturb::Units b = units(gcturb::cgs::kiloparsec, 1e10 * gcturb::cgs::solar_mass, gcturb::cgs::km);
  const SmbhNsc in_pc = SmbhNsc::from_params(keys, kUnits), in_kpc = SmbhNsc::from_params(keys, b);
  for (const Vec3 x : {Vec3{1.5, 0.2, -0.1}, Vec3{0.01, 0.02, 0.0}, Vec3{-8, 3, 2}}) {
    const double to_cgs_a = kUnits.velocity_cm_per_s * kUnits.velocity_cm_per_s / kUnits.length_cm;
    const double to_cgs_b = b.velocity_cm_per_s * b.velocity_cm_per_s / b.length_cm;
    const Vec3 a1 = in_pc.acceleration(x) * to_cgs_a, a2 = in_kpc.acceleration(x * 1e-3) * to_cgs_b;
    EXPECT_LT(norm(a1 - a2) / norm(a1), 1e-12);
    // potentials agree in (km/s)^2 because Phi_NSC has no unit-dependent constant
    EXPECT_NEAR(in_pc.potential(x) / in_kpc.potential(x * 1e-3), 1.0, 1e-12);
    EXPECT_NEAR(in_pc.enclosed_mass(norm(x)) * kUnits.mass_g / (in_kpc.enclosed_mass(norm(x) * 1e-3) * b.mass_g), 1.0, 1e-12);
  }
  for (auto [key, value] : {std::pair{"BlackHoleMass", -1.0}, std::pair{"BlackHoleSoftening", 0.0},
                            std::pair{"NscCoreRadius", 0.0}, std::pair{"NscCircularSpeed", -5.0},
                            std::pair{"BlackHoleTimestepFactor", -0.1}}) {
    FakeParameters bad = keys;
    bad.values[key] = value;
    try {
      (void)SmbhNsc::from_params(bad, kUnits);
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const gcturb::Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("cnd.param:12: ") + key), std::string::npos) << e.what();
    }
  }
}
