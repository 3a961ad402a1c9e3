// The amplitude solve of the turbulence kick (kick_amplitude.hpp).
#include "turbulence/kick_amplitude.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"

namespace gcturb::turbulence {

DensityFactor density_factor_from_code(long code) {
  switch (code) {
    case 0: return DensityFactor::One;
    case 1: return DensityFactor::FreeFall;
    case 2: return DensityFactor::Snowplough;
    default:
      throw Error("DensityDepenTurb " + std::to_string(code) +
                  ": expected 0 (F = 1), 1 (F = sqrt(G rho)) or 2 (F = rho^-1/4)");
  }
}

const char* to_string(AmplitudeMode m) {
  switch (m) {
    case AmplitudeMode::Exact: return "exact";
    case AmplitudeMode::Thesis: return "thesis";
    case AmplitudeMode::Unbiased: return "unbiased";
  }
  return "exact";
}

AmplitudeMode amplitude_mode_from_string(const std::string& s) {
  if (s == "exact") return AmplitudeMode::Exact;
  if (s == "thesis") return AmplitudeMode::Thesis;
  if (s == "unbiased") return AmplitudeMode::Unbiased;
  throw Error("turbulence amplitude mode '" + s + "': expected 'exact', 'thesis' or 'unbiased'");
}

namespace {
std::string numbers(double a, double b, double energy) {
  std::ostringstream s;
  s.precision(6);
  s << "a = 1/2 sum m F^2 |I|^2 = " << a << ", b = sum m F I.v = " << b << ", dE = " << energy;
  return s.str();
}
}  // namespace

AmplitudeSolution solve_exact_amplitude(double a, double b, double energy) {
  AmplitudeSolution s;
  if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(energy)) {
    s.problem = "non-finite sums (" + numbers(a, b, energy) + ")";
    return s;
  }
  if (!(a > 0)) {
    s.problem = "zero denominator: no gas particle in an active cube feels a non-zero field (" +
                numbers(a, b, energy) + ")";
    return s;
  }
  const double discriminant = b * b + 4 * a * energy;
  if (discriminant < 0) {
    s.problem = "no real root (" + numbers(a, b, energy) + ")";
    return s;
  }
  const double q = std::sqrt(discriminant);
  // Larger root (q - b) / 2a; for b >= 0 the equivalent 2 dE / (b + q) avoids cancelling q - b.
  s.amplitude = b >= 0 ? (b + q > 0 ? 2 * energy / (b + q) : 0.0) : (q - b) / (2 * a);
  s.ok = std::isfinite(s.amplitude);
  if (!s.ok) s.problem = "amplitude overflow (" + numbers(a, b, energy) + ")";
  return s;
}

AmplitudeSolution unbiased_amplitude(double a, double energy) {
  AmplitudeSolution s;
  if (!std::isfinite(a) || !std::isfinite(energy) || !(a > 0) || energy < 0) {
    s.problem = "zero denominator or negative energy (" + numbers(a, 0.0, energy) + ")";
    return s;
  }
  s.amplitude = std::sqrt(energy / a);
  s.ok = std::isfinite(s.amplitude);
  if (!s.ok) s.problem = "amplitude overflow (" + numbers(a, 0.0, energy) + ")";
  return s;
}

}  // namespace gcturb::turbulence
