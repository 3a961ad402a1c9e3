// The Sod shock tube on the SPH kernels with a KDK loop of their
// own (bench/hydro/sod_problem.hpp): rho 1 / 0.125, P 1 / 0.1, gamma 5/3, periodic
// 2 x 0.125 x 0.125 box, lattices of spacing 1/64 and 2/64, t = 0.2. Gadget-2 (cubic spline,
// 64 +- 2 neighbours, alpha 0.75) gives a per-particle density L1 of 0.016 over 0.6 < x < 1.4
// here; gcturb's Gadget-2 scheme must match it, and the shock and contact must lie within two
// smoothing lengths of the exact positions. The exact Riemann solver is checked first against
// Toro's (2009) table 4.3. The second resolution (1/128) is in bench/hydro/sod (seconds, not a
// unit test).
#include <gtest/gtest.h>

#include <cmath>

#include "bench/hydro/sod_problem.hpp"
#include "sph/kernel.hpp"

TEST(SodExactSolution, MatchesToroTest1) {
  // Toro 2009, test 1 (gamma 1.4): p* = 0.30313, u* = 0.92745, rho*L = 0.42632, rho*R = 0.26557.
  const sod::ExactRiemann ex({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 1.4);
  EXPECT_NEAR(ex.p_star(), 0.30313, 1e-5);
  EXPECT_NEAR(ex.u_star(), 0.92745, 1e-5);
  EXPECT_NEAR(ex.rho_star_left(), 0.42632, 1e-5);
  EXPECT_NEAR(ex.rho_star_right(), 0.26557, 1e-5);
  // Far states and continuity of p and u across the contact.
  EXPECT_EQ(ex.sample(-5).rho, 1.0);
  EXPECT_EQ(ex.sample(5).rho, 0.125);
  EXPECT_NEAR(ex.sample(ex.u_star() - 1e-9).p, ex.sample(ex.u_star() + 1e-9).p, 1e-12);
  // Inside the fan, the left Riemann invariant u + 2c/(gamma-1) is that of the left state.
  const sod::State fan = ex.sample(-0.5);
  EXPECT_NEAR(fan.u + 2 * std::sqrt(1.4 * fan.p / fan.rho) / 0.4, 2 * std::sqrt(1.4) / 0.4, 1e-12);
}

TEST(SphSod, GadgetSchemeMatchesGadget2AtSpacing1Over64) {
  sod::Settings s;  // cubic spline, 64 +- 2, alpha 0.75, CourantFac 0.15, Gadget-2's limiter
  const sod::Result r = sod::run<gcturb::sph::CubicSpline>(s);
  std::printf("  cubic, 64 neighbours: L1 rho %.5f, v %.5f, P %.5f over %zu particles; shock %.4f (exact %.4f, "
              "h %.4f), contact %.4f (exact %.4f, h %.4f); plateau rho %.4f P %.4f A %.4f (exact 0.4797, 0.2939, 1); "
              "%d steps, %.2f s\n",
              r.l1_rho, r.l1_v, r.l1_p, r.n_measured, r.shock_x, r.shock_exact, r.h_at_shock, r.contact_x,
              r.contact_exact, r.h_at_contact, r.plateau_rho, r.plateau_p, r.plateau_entropy, r.steps, r.cpu_seconds);
  EXPECT_LT(r.l1_rho, 0.0175);  // Gadget-2: 0.016
  EXPECT_GT(r.l1_rho, 0.010);   // (a much smaller value would mean the test measures something else)
  EXPECT_LT(std::abs(r.shock_x - r.shock_exact), 2 * r.h_at_shock);
  EXPECT_LT(std::abs(r.contact_x - r.contact_exact), 2 * r.h_at_contact);
  // The post-rarefaction plateau: on the left isentrope (A = 1, no spurious heating) but at
  // the pressure that SPH's contact holds (the "pressure blip"), about 15% above p*.
  EXPECT_NEAR(r.plateau_entropy, 1.0, 1e-3);
  EXPECT_GT(r.plateau_rho, 0.48);
  EXPECT_LT(r.plateau_rho, 0.54);
  // Energy: the viscosity turns kinetic into thermal energy; the total is conserved to the
  // accuracy of the leapfrog with Courant steps.
  EXPECT_LT(std::abs(r.energy_end - r.energy_start), 2e-3 * r.energy_start)
      << r.energy_start << " -> " << r.energy_end;
  EXPECT_LT(std::abs(r.momentum_end.x), 1e-12 * r.momentum_end.scale + 1e-15);
}

TEST(SphSod, WendlandC4With200NeighboursBeatsIt) {
  sod::Settings s;
  s.des_num_ngb = 200;
  const sod::Result r = sod::run<gcturb::sph::WendlandC4>(s);
  std::printf("  Wendland C4, 200 neighbours: L1 rho %.5f, v %.5f, P %.5f; plateau rho %.4f; %d steps, %.2f s\n",
              r.l1_rho, r.l1_v, r.l1_p, r.plateau_rho, r.steps, r.cpu_seconds);
  EXPECT_LT(r.l1_rho, 0.013);
  EXPECT_LT(std::abs(r.shock_x - r.shock_exact), 2 * r.h_at_shock);
  EXPECT_LT(std::abs(r.contact_x - r.contact_exact), 2 * r.h_at_contact);
}
