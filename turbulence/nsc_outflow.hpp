// The artificial outflow of the nuclear star cluster, thesis §4.2.3 (eq. 4.5) and §4.6
// (eq. 4.7). OUTFLOW=1; it needs POTENTIAL=smbh_nsc, whose mass model gives the escape speed.
//
// Every step, each gas particle i with r_i < R_out and n_i >= n_0 gains a radially outward
// speed
//   v_i = f sqrt(n_0 / n_i) v_esc(r_i),   v_esc(r) = sqrt(2 G M(<r) / r)         (eq. 4.7)
// with M(<r) the black hole plus the cluster mass inside r, i.e. the mass that the radial
// force of the SMBH + NSC potential implies (potentials::SmbhNsc::enclosed_mass: the Plummer-
// softened black hole's mass inside r plus v_c^2 r^3 / (G (R_c^2 + r^2))). With this choice
// (docs/physics.md, "The artificial NSC outflow") v_esc = sqrt(2) v_circ, not the escape speed
// to infinity of the potential (which is infinite for the logarithmic cluster). Particles with
// n_i < n_0, at r >= R_out or at r = 0 (no outward direction) get nothing. n_i is the
// particle's number density rho / (mu m_p).
//
// The speed is added once per particle step, at the synchronisation point (after the closing
// half-kick, before the next opening half-kick), as in the thesis code: the push per unit time
// therefore scales with 1/dt. apply() returns the kinetic energy added, for the energy log.
#pragma once

#include <cmath>
#include <span>
#include <string>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "potentials/smbh_nsc.hpp"

namespace gcturb::io {
class RestartWriter;
class RestartReader;
}  // namespace gcturb::io

namespace gcturb::turbulence {

struct NscOutflowParameters {
  double radius = 0;                  // R_out, code units; thesis 1.5 pc
  double threshold_density_cm3 = 10;  // n_0 in cm^-3 (thesis)
  double fraction = 0.15;             // f (thesis)
};

class NscOutflow {
 public:
  static constexpr bool present = true;
  static constexpr const char* name = "nsc_outflow";

  NscOutflow(const NscOutflowParameters& p, const potentials::SmbhNsc& mass_model);

  // The thesis values (R_out 1.5 pc, n_0 10 cm^-3, f 0.15) in the code units u.
  static NscOutflowParameters thesis_parameters(const Units& u);

  // From the parameter file (keys in docs/physics.md); the mass model from the SMBH + NSC keys.
  // A template so that it is compiled only where used (params::ParameterSet).
  template <class ParameterSet>
  static NscOutflow from_params(const ParameterSet& p, const Units& u);

  // sqrt(2 G M(<r) / r), code units.
  double escape_speed(double r) const {
    return r > 0 ? std::sqrt(2.0 * G_ * mass_model_.enclosed_mass(r) / r) : 0.0;
  }

  // Eq. 4.7 for a particle at radius r with number density n (cm^-3); 0 where it does not act.
  double speed(double r, double number_density_cm3) const {
    if (!(r > 0 && r < p_.radius && number_density_cm3 >= p_.threshold_density_cm3)) return 0.0;
    return p_.fraction * std::sqrt(p_.threshold_density_cm3 / number_density_cm3) * escape_speed(r);
  }

  // One particle: adds the outward speed to v; returns the kinetic energy added,
  // m (v.dv + |dv|^2 / 2).
  double apply(const Vec3& x, Vec3& v, double mass, double number_density_cm3) const {
    const double r = norm(x);
    const double s = speed(r, number_density_cm3);
    if (s == 0.0) return 0.0;
    const Vec3 dv = x * (s / r);
    const double added = mass * (dot(v, dv) + 0.5 * norm2(dv));
    v += dv;
    return added;
  }

  // A set of particles (equal lengths, else gcturb::Error); returns the total energy added.
  double apply(std::span<const Vec3> x, std::span<Vec3> v, std::span<const double> mass,
               std::span<const double> number_density_cm3) const;

  // Every gas particle of the store (type 0, indices [0, count_gas())), with n = rho/(mu m_p)
  // from units; returns the energy added on this rank (the caller reduces over ranks).
  double apply(ParticleStore& particles, const Units& units) const;

  // Restarts: the outflow has no state of its own (its energy total is in the RunState).
  void save(io::RestartWriter&) const {}
  void load(io::RestartReader&) {}

  const NscOutflowParameters& parameters() const { return p_; }
  const potentials::SmbhNsc& mass_model() const { return mass_model_; }

 private:
  NscOutflowParameters p_;
  potentials::SmbhNsc mass_model_;
  double G_;
};

template <class ParameterSet>
NscOutflow NscOutflow::from_params(const ParameterSet& p, const Units& u) {
  const auto positive = [&](const char* key) {
    if (!(p.real(key) > 0))
      throw Error(p.where(key) + ": " + key + ": must be positive (it is " + std::to_string(p.real(key)) + ")");
    return p.real(key);
  };
  NscOutflowParameters q;
  q.radius = u.from_pc(positive("OutflowRadius"));
  q.threshold_density_cm3 = positive("OutflowThresholdDensity");
  q.fraction = positive("OutflowFraction");
  return NscOutflow(q, potentials::SmbhNsc::from_params(p, u));
}

}  // namespace gcturb::turbulence
