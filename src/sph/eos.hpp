// Equations of state, as compile-time modules (EOS=adiabatic|isothermal).
// The gas state carried per particle is the U block of Gadget files: the specific thermal
// energy u for adiabatic gas, and c_s^2 = P/rho for isothermal gas (Gadget-2's ISOTHERM_EQS
// convention, where the "entropy" A equals the U value read from the ICs and P = A rho).
//
// SPH evolves the entropic function A of P = A rho^gamma (Springel & Hernquist 2002; thesis
// footnote 1 of section 2.2.1). Each EOS maps between u, A, P and the sound speed, and says
// whether A changes (entropy_evolves: the viscous dA/dt of Springel 2005 eq. 15).
#pragma once

#include <cmath>

namespace gcturb::sph {

// Ideal gas of adiabatic index gamma = Num / Den.
template <int Num, int Den>
struct AdiabaticGas {
  static_assert(Num > Den && Den > 0, "an adiabatic index must exceed 1");
  static constexpr const char* name = "adiabatic";
  static constexpr double gamma = static_cast<double>(Num) / Den;
  static constexpr bool isothermal = false;
  static constexpr bool entropy_evolves = true;
  // P = (gamma - 1) rho u
  static double pressure(double u, double rho) { return (gamma - 1.0) * rho * u; }
  // u of gas at temperature T with sound-speed-squared kT/(mu m_p) given as kt_over_mu_mp
  static double u_from_kt(double kt_over_mu_mp) { return kt_over_mu_mp / (gamma - 1.0); }

  // P = A rho^gamma
  static double pressure_from_entropy(double entropy, double rho) { return entropy * std::pow(rho, gamma); }
  // A = (gamma - 1) u / rho^(gamma - 1)
  static double entropy_from_u(double u, double rho) { return (gamma - 1.0) * u / std::pow(rho, gamma - 1.0); }
  // u = A rho^(gamma - 1) / (gamma - 1)
  static double u_from_entropy(double entropy, double rho) {
    return entropy * std::pow(rho, gamma - 1.0) / (gamma - 1.0);
  }
  // c = sqrt(gamma P / rho)
  static double sound_speed(double pressure, double rho) { return std::sqrt(gamma * pressure / rho); }
  // dA/dt = (gamma - 1) / rho^(gamma - 1) x [the viscous heating sum per unit mass]
  // (Springel 2005 eq. 15, written as Gadget-2's hydra.c applies it).
  static double entropy_rate_factor(double rho) { return (gamma - 1.0) / std::pow(rho, gamma - 1.0); }
  // The density at which gas of entropy A has pressure P: rho = (P / A)^(1/gamma)
  static double density_at_pressure(double entropy, double pressure) {
    return std::pow(pressure / entropy, 1.0 / gamma);
  }
};

// gamma = 5/3, the default (monatomic gas; every adiabatic test in tests/physics).
using Adiabatic = AdiabaticGas<5, 3>;

struct Isothermal {
  static constexpr const char* name = "isothermal";
  static constexpr double gamma = 1.0;
  static constexpr bool isothermal = true;
  static constexpr bool entropy_evolves = false;  // A = c_s^2 is fixed: no viscous heating
  // P = c_s^2 rho, with the U value holding c_s^2
  static double pressure(double cs2, double rho) { return cs2 * rho; }
  // Gadget-2 divides by (gamma - 1) = 0 here; the isothermal value is c_s^2 = kT/(mu m_p).
  static double u_from_kt(double kt_over_mu_mp) { return kt_over_mu_mp; }

  // P = A rho, A = c_s^2 (ISOTHERM_EQS: Gadget-2 with GAMMA = 1)
  static double pressure_from_entropy(double entropy, double rho) { return entropy * rho; }
  static double entropy_from_u(double cs2, double /*rho*/) { return cs2; }
  // The U block of an isothermal run holds c_s^2 (docs/formats.md), so u_from_entropy gives
  // it back; the thermal energy of isothermal gas is not a conserved quantity.
  static double u_from_entropy(double entropy, double /*rho*/) { return entropy; }
  static double sound_speed(double pressure, double rho) { return std::sqrt(pressure / rho); }
  static double entropy_rate_factor(double /*rho*/) { return 0.0; }
  // rho = P / c_s^2
  static double density_at_pressure(double entropy, double pressure) { return pressure / entropy; }
};

}  // namespace gcturb::sph
