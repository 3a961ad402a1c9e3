// SPH forces (src/sph/forces.hpp): the list-based pair sums against an O(N^2) brute force
// of thesis eq. 2.5 (P - P_ext) and Springel 2005 eq. 14; conservation of momentum and of
// energy by the pair forces (d/dt (KE + U [+ P_ext V]) = 0 as an identity of the sums, and
// over a short adiabatic run); the SPH virial identity sum m x.a = 3 sum m (P - P_ext)/rho,
// which holds only when P_ext carries the grad-h factor f (the thesis code's omission
// breaks it); no pressure force inside uniform gas; external pressure balancing a uniform
// isothermal sphere at its surface; viscosity only for approaching pairs; the signal
// velocity and Courant step; isothermal gas; isolated and coincident particles.
//
// Not here: results independent of the MPI rank count need the
// domain layer's ghost import; the kernels are rank-independent by construction (every
// particle gathers from its own neighbour list; imported particles enter as ordinary
// entries of the GasSet), to be tested with the MPI layer.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sph/eos.hpp"
#include "sph/external_pressure.hpp"
#include "sph/kernel.hpp"
#include "test_sph_support.hpp"

using namespace gcturb;
using namespace gcturb::sph;
using namespace sph_test;

namespace {

template <class K>
class ForceKernelTest : public ::testing::Test {};
using Kernels = ::testing::Types<CubicSpline, WendlandC2, WendlandC4>;
TYPED_TEST_SUITE(ForceKernelTest, Kernels);

template <class K> constexpr double kNgb = 64;
template <> constexpr double kNgb<WendlandC2> = 100;
template <> constexpr double kNgb<WendlandC4> = 200;

double max_norm(const std::vector<Vec3>& a, std::size_t n) {
  double m = 0;
  for (std::size_t i = 0; i < n; ++i) m = std::max(m, norm(a[i]));
  return m;
}

// f_i sum_j m_j v_ij . grad_i W_ij(h_i): the Lagrangian d rho_i/dt with h_i(rho_i) (Springel &
// Hernquist 2002), by brute force.
template <class K>
std::vector<double> drho_dt(const GasSet& g, const Box& box) {
  const auto shifts = image_shifts(box);
  std::vector<double> out(g.n_local, 0);
  for (std::size_t i = 0; i < g.n_local; ++i) {
    const double h = g.smoothing_length[i];
    for (std::size_t j = 0; j < g.size(); ++j)
      for (const Vec3& s : shifts) {
        const Vec3 d = g.position[i] - (g.position[j] + s);
        const double r = norm(d);
        if (r == 0 || r >= h) continue;
        out[i] += g.mass[j] * dot(g.velocity[i] - g.velocity[j], (K::dw_dr(r, h) / r) * d);
      }
    out[i] *= g.grad_h_factor[i];
  }
  return out;
}

}  // namespace

TYPED_TEST(ForceKernelTest, MatchesBruteForceOnRandomGas) {
  using K = TypeParam;
  using Eos = Adiabatic;
  for (bool periodic : {false, true}) {
    // Random positions give h varying by factors of a few, so many pairs have h_i < r < h_j.
    GasSet g = random_gas(600, 1.0, 1e-3, 0.5, 0.5, 2.0, periodic ? 31 : 32);
    const Box box = periodic ? periodic_box(1, 1, 1) : open_box();
    NeighbourLists lists;
    DensityConfig dcfg;
    dcfg.des_num_ngb = kNgb<K>;
    solve<K>(g, box, lists, dcfg);
    for (double p_ext : {0.0, 1.3e-3}) {
      ForceConfig fcfg;
      fcfg.art_bulk_visc_const = 0.75;
      const ForceReport rep = forces<K, Eos>(g, box, lists, fcfg, ConstantExternalPressure{p_ext});
      EXPECT_GT(rep.partners, 0u);
      const BruteForces ref = brute_forces<K, Eos>(g, box, 0.75, p_ext);
      const double scale = max_norm(ref.acc, g.n_local);
      double heat_scale = 0;
      for (double d : ref.dadt) heat_scale = std::max(heat_scale, std::abs(d));
      for (std::size_t i = 0; i < g.n_local; ++i) {
        ASSERT_NEAR(norm(g.acceleration[i] - ref.acc[i]), 0.0, 1e-11 * scale) << K::name << " i " << i;
        ASSERT_NEAR(g.entropy_rate[i], ref.dadt[i], 1e-11 * heat_scale) << K::name << " i " << i;
        ASSERT_NEAR(g.max_signal_velocity[i], ref.vsig[i], 1e-12 * ref.vsig[i]) << K::name << " i " << i;
      }
    }
  }
}

TYPED_TEST(ForceKernelTest, MomentumAndEnergyConservedByThePairSums) {
  using K = TypeParam;
  using Eos = Adiabatic;
  constexpr double gamma = Eos::gamma;
  GasSet g = random_gas(500, 1.0, 1e-3, 0.5, 0.5, 2.0, 41);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  DensityConfig dcfg;
  dcfg.des_num_ngb = kNgb<K>;
  solve<K>(g, box, lists, dcfg);
  const auto rho_rate = drho_dt<K>(g, box);
  for (double alpha : {0.0, 0.75})
    for (double p_ext : {0.0, 0.7e-3}) {
      ForceConfig fcfg;
      fcfg.art_bulk_visc_const = alpha;
      forces<K, Eos>(g, box, lists, fcfg, ConstantExternalPressure{p_ext});
      Vec3 momentum{};
      double momentum_scale = 0, dke = 0, du = 0, dke_scale = 0, logged = 0;
      for (std::size_t i = 0; i < g.n_local; ++i) {
        momentum += g.mass[i] * g.acceleration[i];
        momentum_scale += g.mass[i] * norm(g.acceleration[i]);
        dke += g.mass[i] * dot(g.velocity[i], g.acceleration[i]);
        dke_scale += g.mass[i] * std::abs(dot(g.velocity[i], g.acceleration[i]));
        // dU/dt at fixed A (adiabatic compression: P/rho^2 drho/dt per unit mass), plus the
        // viscous heating rho^(gamma-1)/(gamma-1) dA/dt, minus the work P_ext dV/dt done on
        // the external medium (V = sum m/rho).
        const double p = g.pressure[i], rho = g.density[i];
        du += g.mass[i] * ((p - p_ext) / (rho * rho) * rho_rate[i] +
                           std::pow(rho, gamma - 1) / (gamma - 1) * g.entropy_rate[i]);
        // The energy log's rates (docs/physics.md, "Energy budget"): the same power, split.
        logged += g.mass[i] * (g.heating_rate[i] + g.external_work_rate[i]);
      }
      EXPECT_LT(norm(momentum), 1e-14 * momentum_scale) << K::name << " alpha " << alpha;
      EXPECT_LT(std::abs(dke + du), 1e-12 * dke_scale) << K::name << " alpha " << alpha << " p_ext " << p_ext;
      EXPECT_LT(std::abs(dke + logged), 1e-12 * dke_scale) << K::name << " alpha " << alpha << " p_ext " << p_ext;
      if (alpha > 0) {
        double heating = 0;
        for (std::size_t i = 0; i < g.n_local; ++i) {
          EXPECT_GE(g.entropy_rate[i], 0.0);  // viscosity only heats
          heating += g.entropy_rate[i];
        }
        EXPECT_GT(heating, 0.0);
      }
    }
}

TEST(SphForces, VirialIdentityHoldsWithExternalPressureAndTheGradHFactor) {
  // sum_i m_i x_i . a_i = 3 sum_i m_i (P_i - P_ext)/rho_i exactly for the inviscid pair sums
  // (open box), because f_i^-1 = -(1/3 rho_i) sum_j m_j r_ij W'(r_ij, h_i). A P_ext term
  // without f_i (the thesis fork) would leave 3 P_ext sum m_i (1 - 1/f_i)/rho_i over.
  GasSet g = random_gas(400, 1.0, 1e-3, 0.3, 0.5, 2.0, 51);
  NeighbourLists lists;
  solve<CubicSpline>(g, open_box(), lists);
  for (double p_ext : {0.0, 2e-3}) {
    ForceConfig fcfg;
    fcfg.art_bulk_visc_const = 0;
    forces<CubicSpline, Adiabatic>(g, open_box(), lists, fcfg, ConstantExternalPressure{p_ext});
    double virial = 0, expect = 0, scale = 0, missing_f = 0;
    for (std::size_t i = 0; i < g.n_local; ++i) {
      virial += g.mass[i] * dot(g.position[i], g.acceleration[i]);
      scale += g.mass[i] * std::abs(dot(g.position[i], g.acceleration[i]));
      expect += 3 * g.mass[i] * (g.pressure[i] - p_ext) / g.density[i];
      missing_f += 3 * p_ext * g.mass[i] * (1 - 1 / g.grad_h_factor[i]) / g.density[i];
    }
    EXPECT_NEAR(virial, expect, 1e-12 * scale) << p_ext;
    if (p_ext > 0) {
      EXPECT_GT(std::abs(missing_f), 1e3 * 1e-12 * scale);  // the test would see the omission
    }
  }
}

TEST(SphForces, NoPressureForceInsideUniformGas) {
  // Periodic lattice: zero everywhere (symmetry); open lattice cube: zero in the interior.
  // The h are solved tightly so that equivalent particles have equal h: within Gadget-2's
  // +-2 neighbours, h differs between equivalent lattice sites (it depends on the first guess)
  // and the pair sums leave a few per cent of P/(rho h), SPH's E0 error.
  const int n = 14;
  const double a = 1.0 / n;
  DensityConfig tight;
  tight.max_num_ngb_deviation = 1e-8;
  {
    GasSet g = lattice(n, n, n, a, 1.0);
    const Box box = periodic_box(1, 1, 1);
    NeighbourLists lists;
    solve<CubicSpline>(g, box, lists, tight);
    forces<CubicSpline, Adiabatic>(g, box, lists);
    const double scale = Adiabatic::pressure_from_entropy(1.0, 1.0) / (1.0 * g.smoothing_length[0]);
    EXPECT_LT(max_norm(g.acceleration, g.n_local), 1e-11 * scale);
    for (std::size_t i = 0; i < g.n_local; ++i) EXPECT_EQ(g.entropy_rate[i], 0.0);  // at rest: no viscosity
  }
  {
    GasSet g = lattice(n, n, n, a, 1.0);
    NeighbourLists lists;
    solve<CubicSpline>(g, open_box(), lists, tight);
    forces<CubicSpline, Adiabatic>(g, open_box(), lists);
    const double scale = 1.0 / g.smoothing_length[0];
    double interior = 0, surface = 0;
    for (std::size_t i = 0; i < g.n_local; ++i) {
      const Vec3 x = g.position[i];
      const double edge = std::min({x.x, x.y, x.z, 1 - x.x, 1 - x.y, 1 - x.z});
      if (edge > 2.2 * g.smoothing_length[i])
        interior = std::max(interior, norm(g.acceleration[i]));
      else if (edge < a)
        surface = std::max(surface, norm(g.acceleration[i]));
    }
    EXPECT_LT(interior, 1e-10 * scale);
    EXPECT_GT(surface, 0.1 * scale);  // the free surface is pushed outwards
  }
}

TEST(SphForces, ExternalPressureEqualToTheGasPressureHoldsAUniformSphere) {
  // An isothermal uniform sphere (lattice points within R): with P_ext = 0 the surface layer
  // is pushed outwards at ~P/(rho h); with P_ext equal to its pressure the net outward push
  // nearly vanishes (the force-level part of tests/physics/test_external_pressure.py).
  using Eos = Isothermal;
  const double a = 1.0 / 24, radius = 0.5, rho0 = 1.0, cs2 = 0.8;
  GasSet g;
  for (int i = 0; i < 24; ++i)
    for (int j = 0; j < 24; ++j)
      for (int k = 0; k < 24; ++k) {
        const Vec3 x{(i + 0.5) * a - 0.5, (j + 0.5) * a - 0.5, (k + 0.5) * a - 0.5};
        if (norm(x) < radius) add_particle(g, x, rho0 * a * a * a, {}, cs2);
      }
  NeighbourLists lists;
  solve<CubicSpline>(g, open_box(), lists);
  auto radial_push = [&](double p_ext) {
    ForceConfig cfg;
    forces<CubicSpline, Eos>(g, open_box(), lists, cfg, ConstantExternalPressure{p_ext});
    // Mass-weighted mean radial acceleration of the outer layer (within h of the surface),
    // and the virial sum m x.a, which is 3 sum m (P - P_ext)/rho exactly.
    double push = 0, mass = 0;
    for (std::size_t i = 0; i < g.n_local; ++i) {
      const double r = norm(g.position[i]);
      if (r < radius - g.smoothing_length[i]) continue;
      push += g.mass[i] * dot(g.position[i], g.acceleration[i]) / r;
      mass += g.mass[i];
    }
    return push / mass;
  };
  const double free_push = radial_push(0.0), held_push = radial_push(cs2 * rho0);
  const double scale = cs2 / g.smoothing_length[0];
  std::printf("  uniform isothermal sphere, outer layer: mean radial acceleration %.4f (P_ext = 0), %.4f (P_ext = P)"
              " in units of c_s^2/h\n", free_push / scale, held_push / scale);
  EXPECT_GT(free_push, 0.1 * scale);
  EXPECT_LT(std::abs(held_push), 0.15 * std::abs(free_push));
  // And P_ext = 10 P pushes inwards.
  EXPECT_LT(radial_push(10 * cs2 * rho0), -5 * free_push);
}

TEST(SphForces, ViscosityOnlyForApproachingPairs) {
  // A lattice in uniform expansion (every pair recedes) feels no viscosity and no heating;
  // in uniform contraction (every pair approaches) it heats everywhere.
  const int n = 12;
  const double a = 1.0 / n;
  for (double rate : {+0.5, -0.5}) {
    GasSet g = lattice(n, n, n, a, 1.0);
    for (std::size_t i = 0; i < g.size(); ++i) g.velocity[i] = rate * (g.position[i] - Vec3{0.5, 0.5, 0.5});
    NeighbourLists lists;
    solve<CubicSpline>(g, open_box(), lists);
    ForceConfig visc;
    visc.art_bulk_visc_const = 0.75;
    forces<CubicSpline, Adiabatic>(g, open_box(), lists, visc);
    const auto acc_visc = g.acceleration;
    const auto heat = g.entropy_rate;
    ForceConfig none;
    none.art_bulk_visc_const = 0.0;
    forces<CubicSpline, Adiabatic>(g, open_box(), lists, none);
    double diff = 0;
    for (std::size_t i = 0; i < g.n_local; ++i) diff = std::max(diff, norm(acc_visc[i] - g.acceleration[i]));
    if (rate > 0) {
      EXPECT_EQ(diff, 0.0);
      for (double d : heat) EXPECT_EQ(d, 0.0);
    } else {
      EXPECT_GT(diff, 0.0);
      for (std::size_t i = 0; i < g.n_local; ++i) EXPECT_GT(heat[i], 0.0);
    }
  }
}

TEST(SphForces, SignalVelocityAndCourantStep) {
  // Gas at rest: v_sig,max = c_i + c_j = 2c; Gadget-2's dt = 2 CourantFac h / v_sig.
  GasSet g = lattice(10, 10, 10, 0.1, 1.0);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  solve<CubicSpline>(g, box, lists);
  forces<CubicSpline, Adiabatic>(g, box, lists);
  for (std::size_t i = 0; i < g.n_local; ++i) {
    double c_max = 0;  // max over the neighbours (their h, hence rho and c, differ slightly)
    for (std::uint32_t k = 0; k < lists.count[i]; ++k)
      c_max = std::max(c_max, g.sound_speed[neighbour_index(lists.entries[lists.begin[i] + k])]);
    EXPECT_NEAR(g.max_signal_velocity[i], g.sound_speed[i] + c_max, 1e-14 * c_max);
    EXPECT_NEAR(g.sound_speed[i], std::sqrt(Adiabatic::gamma * g.pressure[i] / g.density[i]), 1e-15 * c_max);
  }
  EXPECT_DOUBLE_EQ(courant_timestep(0.15, 0.25, 2.0), 2 * 0.15 * 0.25 / 2.0);
  EXPECT_TRUE(std::isinf(courant_timestep(0.15, 0.25, 0.0)));
  // Two particles approaching at speed u along their separation: c_i + c_j + 3u.
  GasSet two;
  add_particle(two, {0.5, 0.5, 0.5}, 1.0, {0.2, 0, 0});
  add_particle(two, {0.6, 0.5, 0.5}, 1.0, {-0.2, 0, 0});
  DensityConfig cfg;
  cfg.max_smoothing_length = 0.15;  // both isolated at h = 0.15, each within reach of the other
  solve<CubicSpline>(two, open_box(), lists, cfg);
  EXPECT_EQ(two.smoothing_length[0], 0.15);
  forces<CubicSpline, Adiabatic>(two, open_box(), lists);
  const double ci = two.sound_speed[0];
  EXPECT_NEAR(two.max_signal_velocity[0], 2 * ci + 3 * 0.4, 1e-12);
  EXPECT_GT(two.entropy_rate[0], 0.0);
  EXPECT_LT(two.acceleration[0].x, 0.0);  // decelerated
  EXPECT_NEAR(two.acceleration[0].x, -two.acceleration[1].x, 1e-14);
}

TEST(SphForces, IsothermalGasHasFixedEntropy) {
  GasSet g = random_gas(300, 1.0, 1e-3, 0.5, 0.5, 2.0, 61);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  solve<CubicSpline>(g, box, lists);
  forces<CubicSpline, Isothermal>(g, box, lists);
  const BruteForces ref = brute_forces<CubicSpline, Isothermal>(g, box, 0.75, 0.0);
  const double scale = max_norm(ref.acc, g.n_local);
  for (std::size_t i = 0; i < g.n_local; ++i) {
    EXPECT_EQ(g.entropy_rate[i], 0.0);
    EXPECT_DOUBLE_EQ(g.pressure[i], g.entropy[i] * g.density[i]);  // P = c_s^2 rho
    EXPECT_DOUBLE_EQ(g.sound_speed[i], std::sqrt(g.entropy[i]));
    ASSERT_NEAR(norm(g.acceleration[i] - ref.acc[i]), 0.0, 1e-11 * scale);
  }
}

TEST(SphForces, ViscosityLimiterOnlyReducesViscosityAndConserves) {
  GasSet g = random_gas(400, 1.0, 1e-3, 2.0, 0.5, 2.0, 71);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  solve<CubicSpline>(g, box, lists);
  forces<CubicSpline, Adiabatic>(g, box, lists);
  const auto heat_free = g.entropy_rate;
  std::vector<double> dt(g.size(), 0.05);
  ForceConfig cfg;
  cfg.timestep = dt;
  forces<CubicSpline, Adiabatic>(g, box, lists, cfg);
  Vec3 momentum{};
  double scale = 0, reduced = 0;
  for (std::size_t i = 0; i < g.n_local; ++i) {
    EXPECT_LE(g.entropy_rate[i], heat_free[i] * (1 + 1e-12));
    reduced += heat_free[i] - g.entropy_rate[i];
    momentum += g.mass[i] * g.acceleration[i];
    scale += g.mass[i] * norm(g.acceleration[i]);
  }
  EXPECT_GT(reduced, 0.0);  // the limiter acted somewhere
  EXPECT_LT(norm(momentum), 1e-14 * scale);
}

TEST(SphForces, IsolatedAndCoincidentParticlesGiveNoNaN) {
  GasSet g = lattice(8, 8, 8, 0.1, 1.0);
  add_particle(g, {5, 5, 5}, 1e-3, {1, 0, 0});  // isolated (cap below the distance)
  for (int k = 0; k < 3; ++k) add_particle(g, g.position[200], g.mass[0], {0.1 * k, 0, 0});  // coincident
  NeighbourLists lists;
  DensityConfig cfg;
  cfg.max_smoothing_length = 1.0;
  solve<CubicSpline>(g, open_box(), lists, cfg);
  forces<CubicSpline, Adiabatic>(g, open_box(), lists);
  for (std::size_t i = 0; i < g.n_local; ++i) {
    ASSERT_TRUE(is_finite(g.acceleration[i])) << i;
    ASSERT_TRUE(std::isfinite(g.entropy_rate[i]) && std::isfinite(g.max_signal_velocity[i])) << i;
  }
  EXPECT_EQ(norm(g.acceleration[512]), 0.0);  // nothing in reach of the isolated particle
}

TEST(SphForces, EnergyConservedOverAShortAdiabaticRun) {
  // Random subsonic gas in a periodic box, inviscid, leapfrog (KDK) with the h solved tightly
  // every step: total energy KE + U drifts by far less than the energy exchanged.
  using K = CubicSpline;
  using Eos = Adiabatic;
  GasSet g = random_gas(400, 1.0, 1.0 / 400, 0.3, 1.0, 1.0, 81);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  DensityConfig dcfg;
  dcfg.max_num_ngb_deviation = 1e-4;  // the grad-h terms assume h(rho) exactly
  ForceConfig fcfg;
  fcfg.art_bulk_visc_const = 0;
  auto energy = [&](double& ke) {
    double u = 0;
    ke = 0;
    for (std::size_t i = 0; i < g.n_local; ++i) {
      ke += 0.5 * g.mass[i] * norm2(g.velocity[i]);
      u += g.mass[i] * Eos::u_from_entropy(g.entropy[i], g.density[i]);
    }
    return ke + u;
  };
  solve<K>(g, box, lists, dcfg);
  forces<K, Eos>(g, box, lists, fcfg);
  double ke0 = 0, ke = 0, ke_min = 1e300, ke_max = 0;
  const double e0 = energy(ke0);
  const double dt = 2e-3;
  for (int step = 0; step < 40; ++step) {
    for (std::size_t i = 0; i < g.n_local; ++i) g.velocity[i] += 0.5 * dt * g.acceleration[i];
    for (std::size_t i = 0; i < g.n_local; ++i) g.position[i] += dt * g.velocity[i];
    wrap_into_box(g.position, box);
    solve<K>(g, box, lists, dcfg);
    // Kick with the velocities at the half step is what the forces see here; no viscosity, so
    // they enter nothing.
    forces<K, Eos>(g, box, lists, fcfg);
    for (std::size_t i = 0; i < g.n_local; ++i) g.velocity[i] += 0.5 * dt * g.acceleration[i];
    energy(ke);
    ke_min = std::min(ke_min, ke);
    ke_max = std::max(ke_max, ke);
  }
  const double e1 = energy(ke);
  std::printf("  40 steps: |dE|/E = %.2e, kinetic energy range %.4f-%.4f of its start\n", std::abs(e1 - e0) / e0,
              ke_min / ke0, ke_max / ke0);
  EXPECT_GT(ke_max - ke_min, 0.05 * ke0);  // energy was exchanged
  EXPECT_LT(std::abs(e1 - e0), 1e-3 * (ke_max - ke_min));
}

TEST(SphForces, ResultsDoNotDependOnTheThreadCount) {
  // Every particle gathers from its own list, so threads change nothing, bit for bit.
  GasSet ref = random_gas(3000, 1.0, 1e-3, 0.5, 0.5, 2.0, 91);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  solve<CubicSpline>(ref, box, lists);
  forces<CubicSpline, Adiabatic>(ref, box, lists);
  for (int threads : {2, 3}) {
    GasSet g = ref;
    for (auto& h : g.smoothing_length) h *= 1.05;  // make the h solve do work again
    for (auto& h : ref.smoothing_length) h *= 1.05;
    NeighbourLists l1, l2;
    GasSet g1 = ref;
    solve<CubicSpline>(g1, box, l1);
    forces<CubicSpline, Adiabatic>(g1, box, l1);
    DensityConfig dcfg;
    dcfg.threads = threads;
    ForceConfig fcfg;
    fcfg.threads = threads;
    solve<CubicSpline>(g, box, l2, dcfg);
    forces<CubicSpline, Adiabatic>(g, box, l2, fcfg);
    for (std::size_t i = 0; i < g.n_local; ++i) {
      ASSERT_EQ(g.smoothing_length[i], g1.smoothing_length[i]) << threads;
      ASSERT_EQ(g.density[i], g1.density[i]);
      ASSERT_EQ(g.grad_h_factor[i], g1.grad_h_factor[i]);
      ASSERT_EQ(g.div_v[i], g1.div_v[i]);
      ASSERT_EQ(l2.count[i], l1.count[i]);
      ASSERT_EQ(g.acceleration[i], g1.acceleration[i]) << threads << " " << i;
      ASSERT_EQ(g.entropy_rate[i], g1.entropy_rate[i]);
      ASSERT_EQ(g.max_signal_velocity[i], g1.max_signal_velocity[i]);
    }
    for (auto& h : ref.smoothing_length) h /= 1.05;
  }
}

TEST(SphForces, ActiveSubsetGetsTheForcesOfAFullPass) {
  // Block time steps: only active particles are solved; their partners among inactive
  // particles (which have no list this pass) come from the reverse search.
  GasSet full = random_gas(1500, 1.0, 1e-3, 0.5, 0.5, 2.0, 101);
  const Box box = periodic_box(1, 1, 1);
  NeighbourLists lists;
  solve<CubicSpline>(full, box, lists);
  forces<CubicSpline, Adiabatic>(full, box, lists);
  GasSet part = full;
  std::vector<std::uint8_t> active(full.size(), 0);
  for (std::size_t i = 0; i < full.size(); i += 4) active[i] = 1;
  for (std::size_t i = 0; i < full.size(); ++i)
    if (active[i]) part.acceleration[i] = {};
  NeighbourLists part_lists;
  DensityConfig dcfg;
  dcfg.active = active;
  ForceConfig fcfg;
  fcfg.active = active;
  solve<CubicSpline>(part, box, part_lists, dcfg);
  const ForceReport rep = forces<CubicSpline, Adiabatic>(part, box, part_lists, fcfg);
  EXPECT_EQ(rep.particles, (full.size() + 3) / 4);
  const double scale = max_norm(full.acceleration, full.n_local);
  for (std::size_t i = 0; i < full.size(); ++i) {
    if (!active[i]) continue;
    ASSERT_EQ(part.smoothing_length[i], full.smoothing_length[i]);
    ASSERT_NEAR(norm(part.acceleration[i] - full.acceleration[i]), 0.0, 1e-13 * scale) << i;
    ASSERT_NEAR(part.entropy_rate[i], full.entropy_rate[i], 1e-13 * std::abs(full.entropy_rate[i]) + 1e-300);
  }
}

TEST(SphForces, PartnersFoundFromEitherSideAreTheSame) {
  // The partners of active gas among the gas without a density list (h_i <= r_ij < h_j) are
  // found either by each such j's search of the active gas or by each active i's search of
  // the j whose h_j reaches it: the same pairs in the same order, bit for bit, for any
  // thread count. Gas compressed towards the centre gives h varying by a factor ~3, so that
  // many pairs have h_i < r_ij < h_j.
  for (const Box& box : {open_box(), periodic_box(1, 1, 1)}) {
    GasSet g = random_gas(4000, 1.0, 1e-3, 0.5, 0.5, 2.0, 57);
    for (std::size_t i = 0; i < g.size(); i += 2) g.position[i] = Vec3{0.5, 0.5, 0.5} + 0.3 * (g.position[i] - Vec3{0.5, 0.5, 0.5});
    NeighbourLists lists;
    solve<CubicSpline>(g, box, lists);
    for (const std::size_t every : {4, 37}) {
      std::vector<std::uint8_t> active(g.size(), 0);
      for (std::size_t i = 0; i < g.size(); i += every) active[i] = 1;
      DensityConfig dcfg;
      dcfg.active = active;
      solve<CubicSpline>(g, box, lists, dcfg);
      const NeighbourTree tree(g.position, box);
      NeighbourLists inactive_side = lists;
      const std::size_t total = find_force_partners(g, inactive_side, tree, active, 1, PartnerSearch::from_inactive);
      std::size_t from_inactive_j = 0;
      for (std::uint32_t e : inactive_side.partner_entries) from_inactive_j += !active[neighbour_index(e)];
      EXPECT_GT(from_inactive_j, total / 20) << every;  // the case under test is frequent
      for (int threads : {1, 2}) {
        NeighbourLists active_side = lists;
        EXPECT_EQ(find_force_partners(g, active_side, tree, active, threads, PartnerSearch::from_active), total);
        ASSERT_EQ(active_side.partner_begin, inactive_side.partner_begin) << every << " " << threads;
        ASSERT_EQ(active_side.partner_entries, inactive_side.partner_entries) << every << " " << threads;
      }
      // gas imported after the finder was built (MPI halos) is not in the tree: the j side then
      std::vector<Vec3> before_import(g.position.begin(), g.position.end() - 50);
      const NeighbourTree partial(before_import, box);
      NeighbourLists fallback = lists;
      EXPECT_EQ(find_force_partners(g, fallback, partial, active, 2, PartnerSearch::from_active), total);
      ASSERT_EQ(fallback.partner_entries, inactive_side.partner_entries) << every;
    }
  }
}
