// Ewald summation (ewald.hpp): real-space images, structure-factor k sum.
#include "gravity/ewald.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "gravity/softening.hpp"

namespace gcturb::gravity {

EwaldField ewald_summation(std::span<const Vec3> position, std::span<const double> mass,
                           std::span<const double> spline_support, const Vec3& period, double G) {
  const std::size_t n = position.size();
  if (mass.size() != n || (!spline_support.empty() && spline_support.size() != n))
    throw Error("ewald_summation: particle arrays of different sizes");
  if (!(period.x > 0 && period.y > 0 && period.z > 0)) throw Error("ewald_summation: the box sides must be > 0");
  const double lmin = std::min({period.x, period.y, period.z});
  const double volume = period.x * period.y * period.z;
  const double alpha = 2.5 / lmin;
  const double rmax = 3.6 / alpha;                 // erfc(3.6) = 5e-7
  const double kmax = 2 * alpha * 4.6;             // exp(-k^2 / 4 alpha^2) < 7e-10 beyond
  int images[3], waves[3];
  for (int d = 0; d < 3; ++d) {
    images[d] = static_cast<int>(std::ceil(rmax / period[d] + 0.5));
    waves[d] = static_cast<int>(std::ceil(kmax * period[d] / (2 * M_PI)));
  }
  EwaldField f;
  f.acceleration.assign(n, Vec3{});
  f.potential.assign(n, 0.0);
  // the nearest image of x
  auto nearest = [&](Vec3 x) {
    for (int d = 0; d < 3; ++d) x[d] -= period[d] * std::round(x[d] / period[d]);
    return x;
  };
  const double two_over_sqrt_pi = 2.0 / std::sqrt(M_PI);
  // Real space: every ordered pair (i, j), images within rmax.
#pragma omp parallel for schedule(dynamic, 16)
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 a{};
    double psi = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const Vec3 x0 = nearest(position[i] - position[j]);
      const double h = spline_support.empty() ? 0.0 : std::max(spline_support[i], spline_support[j]);
      for (int ix = -images[0]; ix <= images[0]; ++ix)
        for (int iy = -images[1]; iy <= images[1]; ++iy)
          for (int iz = -images[2]; iz <= images[2]; ++iz) {
            const bool origin = ix == 0 && iy == 0 && iz == 0;
            if (origin && i == j) continue;
            const Vec3 x = x0 - Vec3{ix * period.x, iy * period.y, iz * period.z};
            const double r2 = norm2(x);
            if (r2 > rmax * rmax) continue;
            const double r = std::sqrt(r2), ar = alpha * r;
            const double erfc_ar = std::erfc(ar);
            double g = (erfc_ar + two_over_sqrt_pi * ar * std::exp(-ar * ar)) / (r2 * r);
            double w = erfc_ar / r;
            if (origin && r < h) {  // softened nearest image: replace the Newtonian part
              g += spline_force_factor(r, h) - 1.0 / (r2 * r);
              w += spline_potential_factor(r, h) - 1.0 / r;
            }
            a -= (mass[j] * g) * x;
            psi += mass[j] * w;
          }
    }
    // own images through the k sum below include the r -> 0 limit of erf(alpha r) / r
    psi -= mass[i] * two_over_sqrt_pi * alpha;
    f.acceleration[i] = G * a;
    f.potential[i] = -G * psi;
  }
  // k space: half of the k vectors (k and -k give the same terms), structure factors.
  std::vector<double> c(n), s(n);
  for (int kx = 0; kx <= waves[0]; ++kx)
    for (int ky = -waves[1]; ky <= waves[1]; ++ky)
      for (int kz = -waves[2]; kz <= waves[2]; ++kz) {
        if (kx == 0 && (ky < 0 || (ky == 0 && kz <= 0))) continue;  // one of each +-k, not 0
        const Vec3 k{2 * M_PI * kx / period.x, 2 * M_PI * ky / period.y, 2 * M_PI * kz / period.z};
        const double k2 = norm2(k);
        if (k2 > kmax * kmax) continue;
        const double amp = 2 * (4 * M_PI / volume) * std::exp(-k2 / (4 * alpha * alpha)) / k2;  // x 2: -k
        double C = 0, S = 0;
        for (std::size_t j = 0; j < n; ++j) {
          const double phase = dot(k, position[j]);
          c[j] = std::cos(phase);
          s[j] = std::sin(phase);
          C += mass[j] * c[j];
          S += mass[j] * s[j];
        }
        for (std::size_t i = 0; i < n; ++i) {
          // sum_j m_j sin(k.(x_i - x_j)) and cos(...)
          const double sin_sum = s[i] * C - c[i] * S, cos_sum = c[i] * C + s[i] * S;
          f.acceleration[i] -= (G * amp * sin_sum) * k;
          f.potential[i] -= G * amp * cos_sum;
        }
      }
  double total_mass = 0;
  for (double m : mass) total_mass += m;
  for (double& p : f.potential) p += G * total_mass * M_PI / (alpha * alpha * volume);
  return f;
}

}  // namespace gcturb::gravity
