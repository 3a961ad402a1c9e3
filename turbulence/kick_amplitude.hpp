// The kick amplitude A and the density factor F(rho) of thesis eq. 4.4,
// dv_i = A F(rho_i) I(x_i).
//
// Exact mode (thesis eqs. 2.13-2.16, Mac Low 1999): with u_i = F_i I_i,
//   dE_in = a A^2 + b A,   a = 1/2 sum_i m_i |u_i|^2,   b = sum_i m_i u_i . v_i,
// over all ranks, unequal masses allowed; A is the larger root, which is positive for
// dE_in > 0. The alternating sign is applied to the field before solving (u -> -u flips b),
// not to the root as thesis §2.8 did: multiplying the root by -1 injects a A^2 - b A, which is
// not dE_in whenever b != 0 (the thesis code injected 6e51 erg over 127 injections against
// 1.3e49 intended; turbulence/README.md, "Amplitude modes").
//
// Thesis mode (thesis §2.8, the rule of the thesis's own code, which made its published runs):
// A is the larger root for the unsigned field u_i = F_i I_i, and then A is multiplied by -1 on
// every other injection. With the factor -1 the injection adds a A^2 - b A, not dE_in (b is
// the same sum as above): on a rotating disk, where |b| >> a A, that is 10^2-10^3 dE_in. The
// energy it really adds is measured from the velocities and logged (turb.txt, energy.txt).
//
// Unbiased mode: A = sqrt(dE_in / a), independent of the velocities. The larger root is
// large exactly when the field opposes the flow (b < 0), a systematic drag on a rotating
// disk; this mode injects dE_in on average (the cross term b A averages to zero) instead of
// exactly.
#pragma once

#include <cmath>
#include <string>

namespace gcturb::turbulence {

// DensityDepenTurb (thesis §4.2.3): 0: F = 1 (CND STS), 1: F = sqrt(G rho) (CMZ, thesis
// eq. 2.10: kicks inversely proportional to the free-fall time), 2: F = rho^(-1/4) (CND LTS:
// the density dependence of a snowplough-phase supernova shell, Cioffi et al. 1988).
enum class DensityFactor { One = 0, FreeFall = 1, Snowplough = 2 };

DensityFactor density_factor_from_code(long code);  // throws Error for anything but 0, 1, 2

inline double density_factor(DensityFactor f, double rho, double gravity_constant) {
  switch (f) {
    case DensityFactor::One: return 1.0;
    case DensityFactor::FreeFall: return std::sqrt(gravity_constant * rho);
    case DensityFactor::Snowplough: return 1.0 / std::sqrt(std::sqrt(rho));
  }
  return 1.0;
}

enum class AmplitudeMode { Exact, Thesis, Unbiased };

const char* to_string(AmplitudeMode m);
AmplitudeMode amplitude_mode_from_string(const std::string& s);  // "exact" | "thesis" | "unbiased"

// ok = false (with the reason in `problem`) when there is no usable amplitude: then the
// caller kicks nobody. Never NaN, never an exit.
struct AmplitudeSolution {
  bool ok = false;
  double amplitude = 0;
  std::string problem;
};

// The larger root of energy = a A^2 + b A (thesis eq. 2.16), computed without cancellation.
AmplitudeSolution solve_exact_amplitude(double a, double b, double energy);
// A = sqrt(energy / a).
AmplitudeSolution unbiased_amplitude(double a, double energy);

}  // namespace gcturb::turbulence
