// The bar's rotating frame (thesis §2.2.3, §3.2): Omega = OmegaBar along +z (40 km/s/kpc
// "slow", 63 "fast"). FRAME=rotating. Equation of motion in this frame:
//   dv/dt = a(x) + Omega^2 (x, y, 0) - 2 Omega x v      (centrifugal, Coriolis)
// whose integral is the Jacobi energy E_J = v^2/2 + Phi(x) + potential(x),
// potential(x) = -|Omega x x|^2 / 2.
//
// The kick. For a half-step h at fixed x, with F = a + Omega^2 (x, y, 0),
//   v' = v + h F - h Omega x (v + v')        (implicit midpoint in the Coriolis term)
// solved exactly (it is linear): v' = (I + hJ)^-1 [(I - hJ) v + h F], J = Omega x.
// Equivalently v + (h/2)F, then a rotation about z by -2 atan(Omega h) (the Cayley rotation),
// then + (h/2)F: the "half-kick, rotate, half-kick" of Boris (1970) with the tangent angle.
// Each half-kick is self-adjoint (kick(-h) undoes kick(h)), so kick-drift-kick is time
// reversible; and two consecutive half-kicks equal the merged kick of the generalised
// Stormer-Verlet method (Hairer, Lubich & Wanner 2006, GNI §VI.3, eq. 3.4; the same approach
// as Quinn et al. 2010, AJ 139, 803, for Hill's equations) applied to the canonical
// Hamiltonian H = |p|^2/2 - Omega.(x x p) + Phi(x), p = v + Omega x x. The positions are
// therefore exactly those of a symplectic method, E_J has no secular drift, and the velocity
// at synchronisation points differs from that method's by a near-identity change of variables
// of O((Omega dt)^2) (derivation, and the test that checks the symplectic condition: docs/
// physics.md and tests/unit/test_rotating_frame.cpp). Omega = 0 gives exactly v += a h.
//
// How the engine must call it, per particle and per step dt (KDK leapfrog; docs/physics.md,
// "The rotating frame"):
//   kick(v, x_n, a(x_n), dt/2);          opening half-kick
//   x_{n+1} = x_n + v dt;                drift with the velocity in the rotating frame
//   compute a(x_{n+1});                  gravity (self + external) + hydro, no frame terms
//   kick(v, x_{n+1}, a(x_{n+1}), dt/2);  closing half-kick -> synchronised v_{n+1}
// The closing half-kick of one step and the opening half-kick of the next are two calls
// (with dt_old/2 and dt_new/2); never merge them into one kick(dt): for Omega != 0 two
// half-kicks are not one kick of twice the length. A velocity predicted for the SPH forces
// at x_{n+1} is kick(v, x_{n+1}, a(x_n), dt/2) on a copy of v.
#pragma once

#include <cmath>

#include "core/error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"

namespace gcturb::potentials {

class Rotating {
 public:
  static constexpr bool present = true;
  static constexpr const char* name = "rotating";

  // omega: pattern speed in code units (1/time), about +z; negative rotates clockwise.
  explicit Rotating(double omega) : omega_(omega), omega2_(omega * omega) {}

  // OmegaBar in km/s/kpc (the thesis code's key and unit). A template so that it is compiled
  // only where used: any type with real(key) (params::ParameterSet).
  template <class ParameterSet>
  static Rotating from_params(const ParameterSet& p, const Units& u) {
    const double omega = p.real("OmegaBar");
    if (!std::isfinite(omega))
      throw Error(p.where("OmegaBar") + ": OmegaBar: must be a finite number (km/s/kpc)");
    return Rotating(u.from_km_per_s_per_kpc(omega));
  }

  // Half or full kick by the non-frame acceleration a, with the frame's centrifugal and
  // Coriolis terms (see above); v is updated in place.
  void kick(Vec3& v, const Vec3& x, const Vec3& a, double dt) const {
    const double w = omega_ * dt;
    const double fx = a.x + omega2_ * x.x, fy = a.y + omega2_ * x.y;
    // u = (I - hJ) v + h F, with J v = Omega (-v_y, v_x, 0)
    const double ux = v.x + dt * fx + w * v.y;
    const double uy = v.y + dt * fy - w * v.x;
    const double inv = 1.0 / (1.0 + w * w);
    v.x = (ux + w * uy) * inv;  // v' = (I + hJ)^-1 u
    v.y = (uy - w * ux) * inv;
    v.z += dt * a.z;
  }

  // Centrifugal potential per unit mass, -|Omega x x|^2 / 2: its part of E_J.
  double potential(const Vec3& x) const { return -0.5 * omega2_ * (x.x * x.x + x.y * x.y); }

  Vec3 centrifugal_acceleration(const Vec3& x) const { return {omega2_ * x.x, omega2_ * x.y, 0.0}; }
  Vec3 coriolis_acceleration(const Vec3& v) const { return {2.0 * omega_ * v.y, -2.0 * omega_ * v.x, 0.0}; }
  double omega() const { return omega_; }
  // v + Omega x x: the velocity in the inertial frame of a particle at x moving at v in this one
  Vec3 inertial_velocity(const Vec3& v, const Vec3& x) const { return {v.x - omega_ * x.y, v.y + omega_ * x.x, v.z}; }

 private:
  double omega_, omega2_;
};

}  // namespace gcturb::potentials
