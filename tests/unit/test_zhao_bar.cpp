// The Zhao bar (thesis §2.2.3): forces against finite differences of the potential, the
// density against the Laplacian and against eq. 2.6, the thesis's enclosed masses and axis
// ratios from the module's own density, and from_params in two unit systems.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "potentials/zhao_bar.hpp"

using gcturb::Vec3;
using gcturb::potentials::ZhaoBar;
using gcturb::potentials::ZhaoBarParameters;

namespace {

constexpr double kPi = std::numbers::pi;

// Code units: pc, Msun, km/s (G = 4.3009e-3 pc (km/s)^2 / Msun).
gcturb::Units units(double length_cm, double mass_g, double velocity_cm_per_s) {
  return gcturb::Units::from_cgs(length_cm, mass_g, velocity_cm_per_s, 2.35);
}
gcturb::Units pc_units() { return units(gcturb::cgs::parsec, gcturb::cgs::solar_mass, gcturb::cgs::km); }

ZhaoBarParameters thesis_bar(bool black_hole) {
  ZhaoBarParameters p = ZhaoBar::thesis_parameters(pc_units());
  if (!black_hole) p.black_hole_mass = 0;
  return p;
}

Vec3 random_point(std::mt19937_64& rng, double r_min, double r_max) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double r = r_min * std::pow(r_max / r_min, u01(rng));  // log-uniform in r
  const double mu = 2.0 * u01(rng) - 1.0, phi = 2.0 * kPi * u01(rng);
  const double s = std::sqrt(1.0 - mu * mu);
  return {r * s * std::cos(phi), r * s * std::sin(phi), r * mu};
}

// Central differences with one Richardson step: O(h^4).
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
template <class F>
double second_derivative(F&& f, const Vec3& x, int axis, double h) {
  const double f0 = f(x);
  const auto d2 = [&](double step) {
    Vec3 xp = x, xm = x;
    xp[axis] += step;
    xm[axis] -= step;
    return (f(xp) - 2.0 * f0 + f(xm)) / (step * step);
  };
  return (4.0 * d2(0.5 * h) - d2(h)) / 3.0;
}

// Eq. 2.6 written in spherical angles, independently of the module's Cartesian form.
double eq_2_6_density(const ZhaoBarParameters& p, const Vec3& x) {
  const double r = norm(x), u = x.z / r, phi = std::atan2(x.y, x.x);
  const double P20 = 0.5 * (3.0 * u * u - 1.0), P22 = 3.0 * (1.0 - u * u);
  const double Y = -p.b20 * P20 + p.b22 * P22 * std::cos(2.0 * phi);  // eq. 2.9
  return p.rho0 * std::pow(r / p.r0, p.alpha - 2.0) * (1.0 + Y);
}
// Eqs. 2.7-2.8, likewise.
double eq_2_7_potential(const ZhaoBarParameters& p, const Vec3& x) {
  const double r = norm(x), u = x.z / r, phi = std::atan2(x.y, x.x), a = p.alpha;
  const double P20 = 0.5 * (3.0 * u * u - 1.0), P22 = 3.0 * (1.0 - u * u);
  const double Y = -p.b20 * P20 + p.b22 * P22 * std::cos(2.0 * phi);
  const double P = 1.0 / (a * (1.0 + a)) - Y / ((2.0 - a) * (3.0 + a));
  return 4.0 * kPi * p.gravitational_constant * p.rho0 * p.r0 * p.r0 * std::pow(r / p.r0, a) * P;
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n).
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
  nodes.assign(n, 0.0);
  weights.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double pk = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = pk;
      }
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    nodes[i] = z;
    weights[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

// Mass inside radius R from the module's density: Gauss-Legendre in ln r on 80 panels from
// 1e-8 pc, in cos(theta) (24 points), trapezoid in phi (24 points, exact for cos 2phi).
double enclosed_mass(const ZhaoBar& bar, double R) {
  std::vector<double> gx, gw, mx, mw;
  gauss_legendre(12, gx, gw);
  gauss_legendre(24, mx, mw);
  const int panels = 80, nphi = 24;
  const double t0 = std::log(1e-8), t1 = std::log(R), dt = (t1 - t0) / panels;
  double mass = 0.0;
  for (int k = 0; k < panels; ++k)
    for (std::size_t i = 0; i < gx.size(); ++i) {
      const double t = t0 + dt * (k + 0.5 * (gx[i] + 1.0)), r = std::exp(t);
      double shell = 0.0;
      for (std::size_t j = 0; j < mx.size(); ++j) {
        const double mu = mx[j], s = std::sqrt(1.0 - mu * mu);
        for (int l = 0; l < nphi; ++l) {
          const double phi = 2.0 * kPi * (l + 0.5) / nphi;
          shell += mw[j] * (2.0 * kPi / nphi) * bar.density({r * s * std::cos(phi), r * s * std::sin(phi), r * mu});
        }
      }
      mass += 0.5 * dt * gw[i] * r * r * r * shell;  // dV = r^3 dln r dOmega
    }
  return mass;
}

// -(1/4 pi G) times the flux of the acceleration through the sphere of radius R (Gauss).
double gauss_mass(const ZhaoBar& bar, double R) {
  std::vector<double> mx, mw;
  gauss_legendre(24, mx, mw);
  const int nphi = 24;
  double flux = 0.0;
  for (std::size_t j = 0; j < mx.size(); ++j) {
    const double mu = mx[j], s = std::sqrt(1.0 - mu * mu);
    for (int l = 0; l < nphi; ++l) {
      const double phi = 2.0 * kPi * (l + 0.5) / nphi;
      const Vec3 n{s * std::cos(phi), s * std::sin(phi), mu};
      flux += mw[j] * (2.0 * kPi / nphi) * R * R * dot(bar.acceleration(n * R), n);
    }
  }
  return -flux / (4.0 * kPi * bar.parameters().gravitational_constant);
}

// Where f(s) = target on [lo, hi] (f monotonic), by bisection.
template <class F>
double solve(F&& f, double target, double lo, double hi) {
  const bool increasing = f(hi) > f(lo);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if ((f(mid) < target) == increasing) lo = mid; else hi = mid;
  }
  return 0.5 * (lo + hi);
}

// The smallest stand-in for params::ParameterSet that from_params needs.
struct FakeParameters {
  std::map<std::string, double, std::less<>> values;
  double real(std::string_view key) const {
    const auto it = values.find(key);
    if (it == values.end()) throw gcturb::Error("FakeParameters: no key " + std::string(key));
    return it->second;
  }
  std::string where(std::string_view) const { return "test.param:7"; }
};
FakeParameters thesis_keys() {
  return {{{"BarAlpha", 0.25}, {"BarB20", 0.3}, {"BarB22", 0.1}, {"BarRho0", 40.0}, {"BarR0", 100.0},
           {"BarCoreRadius", 0.05}, {"BarBlackHoleMass", 4e6}, {"BarBlackHoleSoftening", 0.05},
           {"BarTimestepFactor", 0.02}}};
}

}  // namespace

// a = -grad Phi to 1e-6 (relative to |a|) at 1000 random points, 1 pc < r < 2 kpc.
TEST(ZhaoBar, AccelerationIsMinusGradientOfPotential) {
  for (bool black_hole : {false, true}) {
    const ZhaoBar bar(thesis_bar(black_hole));
    std::mt19937_64 rng(20240611 + black_hole);
    double worst = 0.0;
    for (int i = 0; i < 1000; ++i) {
      const Vec3 x = random_point(rng, 1.0, 2000.0);
      const double h = 1e-3 * norm(x);
      const auto phi = [&](const Vec3& y) { return bar.potential(y); };
      const Vec3 grad{derivative(phi, x, 0, h), derivative(phi, x, 1, h), derivative(phi, x, 2, h)};
      const Vec3 a = bar.acceleration(x);
      worst = std::max(worst, norm(a + grad) / norm(a));
    }
    std::printf("[ZhaoBar] black hole %s: max |a + grad Phi| / |a| over 1000 points = %.2e\n",
                black_hole ? "on " : "off", worst);
    EXPECT_LT(worst, 1e-6);
  }
}

// The density is lap Phi / (4 pi G), also inside the core, and finite at the centre.
TEST(ZhaoBar, DensityIsLaplacianOfPotential) {
  const ZhaoBar bar(thesis_bar(false));
  const double four_pi_G = 4.0 * kPi * bar.parameters().gravitational_constant;
  std::mt19937_64 rng(7);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 x = random_point(rng, 0.005, 2000.0);
    const double h = 2e-3 * std::sqrt(norm2(x) + 0.05 * 0.05);
    const auto phi = [&](const Vec3& y) { return bar.potential(y); };
    const double lap = second_derivative(phi, x, 0, h) + second_derivative(phi, x, 1, h) + second_derivative(phi, x, 2, h);
    worst = std::max(worst, std::abs(lap / four_pi_G - bar.density(x)) / bar.density(x));
  }
  std::printf("[ZhaoBar] max |lap Phi/(4 pi G) - rho| / rho over 1000 points (0.005 pc - 2 kpc) = %.2e\n", worst);
  EXPECT_LT(worst, 1e-6);
  const auto& p = bar.parameters();
  const double centre = 3.0 / (1.0 + p.alpha) * p.rho0 * std::pow(p.core_radius / p.r0, p.alpha - 2.0);
  std::printf("[ZhaoBar] central density %.4e Msun/pc^3 (uncored eq. 2.6 at r = rc: %.4e)\n", bar.density({}),
              p.rho0 * std::pow(p.core_radius / p.r0, p.alpha - 2.0));
  EXPECT_NEAR(bar.density({}) / centre, 1.0, 1e-14);
}

// The sign convention (footnote 3): away from the core the module's potential and density are
// eqs. 2.7-2.8 and 2.6 as printed in the thesis, with the long axis along x (footnote 2).
TEST(ZhaoBar, MatchesThesisEquationsAwayFromTheCore) {
  const ZhaoBarParameters p = thesis_bar(false);
  const ZhaoBar bar(p);
  std::mt19937_64 rng(11);
  double worst_rho = 0.0, worst_phi = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 x = random_point(rng, 10.0, 2000.0);
    // the core changes both by O(rc^2 / r^2) = 2.5e-5 at 10 pc: compare scaled by that
    const double core = p.core_radius * p.core_radius / norm2(x);
    worst_rho = std::max(worst_rho, std::abs(bar.density(x) / eq_2_6_density(p, x) - 1.0) / core);
    worst_phi = std::max(worst_phi, std::abs(bar.potential(x) / eq_2_7_potential(p, x) - 1.0) / core);
  }
  std::printf("[ZhaoBar] max relative difference to eq. 2.6 / eq. 2.7, in units of rc^2/r^2: %.2f / %.2f\n",
              worst_rho, worst_phi);
  EXPECT_LT(worst_rho, 10.0);
  EXPECT_LT(worst_phi, 10.0);
  for (double r : {20.0, 200.0, 1500.0}) {
    EXPECT_GT(bar.density({r, 0, 0}), bar.density({0, r, 0})) << "the long axis must be x, r = " << r;
    EXPECT_GT(bar.density({0, r, 0}), bar.density({0, 0, r})) << "the short axis must be z, r = " << r;
  }
}

// M(<200 pc) ~ 1e9 Msun and M(<1 kpc) ~ 7e9 Msun within 5%, from the density.
TEST(ZhaoBar, EnclosedMassesOfThesis) {
  const ZhaoBar bar(thesis_bar(false));
  const auto& p = bar.parameters();
  for (auto [R, thesis] : {std::pair{200.0, 1e9}, std::pair{1000.0, 7e9}}) {
    const double m = enclosed_mass(bar, R);
    // the uncored power law: 4 pi rho0 r0^(2-alpha) R^(1+alpha) / (1+alpha)
    const double power_law = 4.0 * kPi * p.rho0 * std::pow(p.r0, 2.0 - p.alpha) * std::pow(R, 1.0 + p.alpha) / (1.0 + p.alpha);
    const double gauss = gauss_mass(bar, R);
    std::printf("[ZhaoBar] M(<%g pc) = %.4e Msun from the density (thesis %.0e: %+.1f%%), "
                "Gauss's law %.6e, uncored power law %.6e\n",
                R, m, thesis, 100.0 * (m / thesis - 1.0), gauss, power_law);
    EXPECT_NEAR(m / thesis, 1.0, 0.05);
    EXPECT_NEAR(m / gauss, 1.0, 1e-8);
    EXPECT_NEAR(m / power_law, 1.0, 1e-5);
  }
}

// The isodensity surface through (0, +-200 pc, 0) has axis ratios 1 : 0.74 : 0.65.
TEST(ZhaoBar, IsodensityAxisRatios) {
  const ZhaoBar bar(thesis_bar(false));
  const double target = bar.density({0, 200, 0});
  EXPECT_NEAR(bar.density({0, -200, 0}) / target, 1.0, 1e-14);
  const double x = solve([&](double s) { return bar.density({s, 0, 0}); }, target, 200.0, 2000.0);
  const double z = solve([&](double s) { return bar.density({0, 0, s}); }, target, 10.0, 200.0);
  std::printf("[ZhaoBar] isodensity through y = 200 pc: x = %.2f pc, z = %.2f pc; "
              "long axis x; ratios 1 : %.4f : %.4f (thesis 1 : 0.74 : 0.65)\n",
              x, z, 200.0 / x, z / x);
  EXPECT_GT(x, 200.0);
  EXPECT_LT(z, 200.0);
  EXPECT_NEAR(200.0 / x, 0.74, 0.02);
  EXPECT_NEAR(z / x, 0.65, 0.02);
}

TEST(ZhaoBar, TimestepIsAFractionOfTheOrbitalTime) {
  const ZhaoBar bar(thesis_bar(true));
  for (double r : {0.0, 0.01, 1.0, 100.0, 1000.0}) {
    const Vec3 x{r, 0, 0};
    const double dt = bar.timestep(x, {});
    EXPECT_TRUE(std::isfinite(dt) && dt > 0) << r;
    EXPECT_NEAR(dt * bar.circular_frequency(x), 0.02, 1e-15);
  }
  // at 100 pc the spherical circular speed is sqrt(r dPhi/dr): compare with the force
  const Vec3 x{0, 0, 100.0};  // on the z axis the b20 term adds a radial force: use the monopole
  ZhaoBarParameters round = thesis_bar(false);
  round.b20 = round.b22 = 0;
  const ZhaoBar sphere(round);
  EXPECT_NEAR(sphere.circular_frequency(x), std::sqrt(norm(sphere.acceleration(x)) / 100.0), 1e-12);
}

TEST(ZhaoBar, FromParamsConvertsUnits) {
  const FakeParameters keys = thesis_keys();
  const gcturb::Units a = pc_units();
  // Gadget's usual units: kpc, 1e10 Msun, km/s
  const gcturb::Units b = units(gcturb::cgs::kiloparsec, 1e10 * gcturb::cgs::solar_mass, gcturb::cgs::km);
  const ZhaoBar in_pc = ZhaoBar::from_params(keys, a);
  const ZhaoBar in_kpc = ZhaoBar::from_params(keys, b);
  const ZhaoBar direct(ZhaoBar::thesis_parameters(a));
  for (const Vec3 x_pc : {Vec3{100, 50, 20}, Vec3{0.3, -0.1, 0.02}, Vec3{-1500, 300, -200}}) {
    const Vec3 x_kpc = x_pc * 1e-3;
    const Vec3 acc_a = in_pc.acceleration(x_pc), acc_b = in_kpc.acceleration(x_kpc);
    const double to_cgs_a = a.velocity_cm_per_s * a.velocity_cm_per_s / a.length_cm;
    const double to_cgs_b = b.velocity_cm_per_s * b.velocity_cm_per_s / b.length_cm;
    EXPECT_LT(norm(acc_a * to_cgs_a - acc_b * to_cgs_b) / norm(acc_a * to_cgs_a), 1e-12);
    EXPECT_NEAR(in_pc.potential(x_pc) / in_kpc.potential(x_kpc), 1.0, 1e-12);  // both in (km/s)^2
    EXPECT_LT(norm(direct.acceleration(x_pc) - acc_a) / norm(acc_a), 1e-14);
    EXPECT_NEAR(in_pc.timestep(x_pc, {}) * a.time_s / (in_kpc.timestep(x_kpc, {}) * b.time_s), 1.0, 1e-12);
  }
  // density in Msun/pc^3 at r0 on the y axis: rho0 (1 + Y), Y = -b20 P20(0) + b22 P22(0) cos(pi)
  EXPECT_NEAR(in_pc.density({0, 100, 0}), 40.0 * (1 + 0.15 - 0.3), 40.0 * 1e-6);

  for (auto [key, value] : {std::pair{"BarAlpha", 2.5}, std::pair{"BarRho0", -1.0}, std::pair{"BarR0", 0.0},
                            std::pair{"BarCoreRadius", -0.1}, std::pair{"BarTimestepFactor", 0.0}}) {
    FakeParameters bad = keys;
    bad.values[key] = value;
    try {
      (void)ZhaoBar::from_params(bad, a);
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const gcturb::Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(key), std::string::npos) << what;
      EXPECT_NE(what.find("test.param:7"), std::string::npos) << what;
    }
  }
  FakeParameters no_softening = keys;
  no_softening.values["BarBlackHoleSoftening"] = 0.0;
  EXPECT_THROW((void)ZhaoBar::from_params(no_softening, a), gcturb::Error);
  no_softening.values["BarBlackHoleMass"] = 0.0;  // no black hole: no softening needed
  EXPECT_NO_THROW((void)ZhaoBar::from_params(no_softening, a));
}
