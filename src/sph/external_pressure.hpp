// External pressure as a compile-time module (EXTERNALPRESSURE=0|1; thesis section 2.2.2,
// after Clark et al. 2011): the momentum equation uses P - P_ext in place of P for both
// particles of a pair, with the same grad-h factors f_i, f_j that multiply P (thesis
// eq. 2.5). The thesis's Gadget-2 fork subtracted P_ext without the f factors; here P_ext
// enters the one per-particle factor f_i (P_i / rho_i^2 - P_ext / rhot_i^2) that the pair loop
// uses, so the two cannot differ. Absent (NoExternalPressure) it is a constant zero the
// compiler folds away: no cost in the pair loop.
//
// The bound (docs/physics.md, "External pressure"): in the P_ext part rho_i is replaced by
// rhot_i = max(rho_i, ExternalPressureDensityFloor x rho_ext,i), rho_ext,i the density at which
// particle i's own pressure would equal P_ext. Inside the gas (rho_i above the floor) this is
// the thesis's term, which cancels pairwise for a uniform P_ext and acts at the boundary; an
// isolated particle, whose rho_i falls as h_i^-3, is no longer flung with ~P_ext h_i^2 / M.
// A per-particle factor keeps the pair term antisymmetric (momentum conserved), and the work
// against P_ext (energy.txt column 34) uses the same factor.
#pragma once

#include <algorithm>

#include "core/params.hpp"
#include "core/units.hpp"

namespace gcturb::sph {

struct NoExternalPressure {
  static constexpr bool enabled = false;
  static constexpr const char* name = "none";
  static constexpr double pressure() { return 0.0; }
  static constexpr double density_floor() { return 0.0; }
  static NoExternalPressure from_params(const params::ParameterSet&, const Units&) { return {}; }
};

struct ConstantExternalPressure {
  static constexpr bool enabled = true;
  static constexpr const char* name = "constant";
  double value = 0;           // P_ext in code units
  double floor_fraction = 0;  // ExternalPressureDensityFloor: the floor on rho in units of rho_ext
  constexpr double pressure() const { return value; }
  constexpr double density_floor() const { return floor_fraction; }
  // ExternalPressure is given in erg/cm^3 (the thesis's parameter; 1e-10 for the Galactic
  // Centre, thesis section 2.2.2).
  static ConstantExternalPressure from_params(const params::ParameterSet& p, const Units& units) {
    return {units.from_erg_per_cm3(p.real("ExternalPressure")), p.real("ExternalPressureDensityFloor")};
  }
};

// f_i P_ext / rhot_i^2, the P_ext part of particle i's pressure factor in the pair force
// (thesis eq. 2.5 with the floor above); entropy is A_i of P = A rho^gamma.
template <class Eos, class ExternalPressure>
inline double external_pressure_factor(const ExternalPressure& external, double grad_h_factor, double rho,
                                       double entropy) {
  const double p_ext = external.pressure();
  if (!(p_ext > 0)) return 0.0;
  const double rho_floor = external.density_floor() > 0 && entropy > 0
                               ? external.density_floor() * Eos::density_at_pressure(entropy, p_ext)
                               : 0.0;
  const double rhot = std::max(rho, rho_floor);
  return grad_h_factor * p_ext / (rhot * rhot);
}

}  // namespace gcturb::sph
