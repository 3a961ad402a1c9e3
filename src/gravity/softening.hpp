// Gadget-2's spline-softened gravity (Springel 2005, eq. 4 and its force; the kernel of
// thesis eq. 2.3 with compact support h). Softening lengths in the parameter file are
// Plummer-equivalent: the kernel's support is h = 2.8 epsilon, beyond which the force is
// exactly Newtonian, and the potential at r = 0 is -G m / epsilon as for a Plummer sphere.
//
// The polynomials are those of Gadget-2's forcetree.c (force_treeevaluate and
// force_treeevaluate_potential), with u = r / h:
//   force      g h^3 = 32/3 + u^2 (32 u - 38.4)                                 u < 1/2
//                    = 64/3 - 48 u + 38.4 u^2 - 32/3 u^3 - 1/(15 u^3)           1/2 <= u < 1
//   potential  w h   = 2.8 - u^2 (16/3 + u^2 (6.4 u - 9.6))                     u < 1/2
//                    = 3.2 - 1/(15 u) - u^2 (32/3 + u (-16 + u (9.6 - 32/15 u))) 1/2 <= u < 1
// Gadget-2 writes the constants as 12-digit decimals (21.333333333333, 0.066666666667, ...);
// here they are the exact fractions, so that g and w are continuous at u = 1/2 and u = 1 to
// round-off (the decimals leave a jump of ~3e-13 relative).
#pragma once

#include <cmath>

namespace gcturb::gravity {

inline constexpr double kSplineSupportPerPlummer = 2.8;

namespace spline {
// g h^3 for u < 1/2
constexpr double force_inner(double u) { return (32.0 / 3.0) + u * u * (32.0 * u - 38.4); }
// g h^3 for 1/2 <= u < 1; u3inv = 1/u^3
constexpr double force_outer(double u, double u3inv) {
  return (64.0 / 3.0) - 48.0 * u + 38.4 * u * u - (32.0 / 3.0) * u * u * u - (1.0 / 15.0) * u3inv;
}
// w h for u < 1/2
constexpr double potential_inner(double u) { return 2.8 - u * u * ((16.0 / 3.0) + u * u * (6.4 * u - 9.6)); }
// w h for 1/2 <= u < 1; uinv = 1/u
constexpr double potential_outer(double u, double uinv) {
  return 3.2 - (1.0 / 15.0) * uinv - u * u * ((32.0 / 3.0) + u * (-16.0 + u * (9.6 - (32.0 / 15.0) * u)));
}
}  // namespace spline

// ADAPTIVE_GRAVSOFT_FORGAS (Gadget-2; thesis §2.2.1): a gas particle's spline support follows
// its SPH smoothing length h, with the fixed softening as a floor. Pairs use max(h_i, h_j)
// (interaction_kernels.hpp), so the pair force stays antisymmetric and momentum is conserved.
inline double adaptive_gas_support(double smoothing_length, double softening_gas) {
  const double floor = kSplineSupportPerPlummer * softening_gas;
  return smoothing_length > floor ? smoothing_length : floor;
}

// Returns g(r, h) such that the acceleration on i from j is -G m_j g (x_i - x_j):
// g = 1/r^3 for r >= h.
inline double spline_force_factor(double r, double h) {
  if (r >= h) return 1.0 / (r * r * r);
  const double hinv = 1.0 / h, u = r * hinv, h3inv = hinv * hinv * hinv;
  if (u < 0.5) return h3inv * spline::force_inner(u);
  return h3inv * spline::force_outer(u, 1.0 / (u * u * u));
}

// Returns w(r, h) such that the potential at i from j is -G m_j w: w = 1/r for r >= h.
inline double spline_potential_factor(double r, double h) {
  if (r >= h) return 1.0 / r;
  const double hinv = 1.0 / h, u = r * hinv;
  if (u < 0.5) return hinv * spline::potential_inner(u);
  return hinv * spline::potential_outer(u, 1.0 / u);
}

// Both factors without branches, for loops over many pairs that the compiler vectorises:
// every case is computed and the right one selected. The caller passes r, 1/r, h and 1/h
// (so that 1/h can come from per-particle tables: 1/max(h_i, h_j) = min(1/h_i, 1/h_j)
// exactly). At r = 0 pass rinv = inf: the result is then the finite inner value (or inf if
// h = 0). Agrees with spline_force_factor / spline_potential_factor to round-off (they
// differ only in how 1/u is formed).
struct SplineFactors {
  double force;      // g
  double potential;  // w
};
inline SplineFactors spline_factors(double r, double rinv, double h, double hinv) {
  const double u = r * hinv, uinv = h * rinv;
  const double force_inner = spline::force_inner(u);
  const double force_outer = spline::force_outer(u, uinv * uinv * uinv);
  const double potential_inner = spline::potential_inner(u);
  const double potential_outer = spline::potential_outer(u, uinv);
  const bool newtonian = r >= h, inner = u < 0.5;
  const double h3inv = hinv * hinv * hinv;
  SplineFactors f;
  f.force = newtonian ? rinv * rinv * rinv : h3inv * (inner ? force_inner : force_outer);
  f.potential = newtonian ? rinv : hinv * (inner ? potential_inner : potential_outer);
  return f;
}

}  // namespace gcturb::gravity
