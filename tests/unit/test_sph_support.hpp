// Helpers shared by the SPH unit tests: particle sets (lattices, random sets) and an
// independent O(N^2) brute-force evaluation of the SPH sums, written straight from the
// equations (Springel 2005 eqs. 5-15, thesis eq. 2.5) with the kernels' W and dW/dr and an
// explicit loop over the 27 periodic images, to compare the tree-and-list code against.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/vec3.hpp"
#include "sph/cell_grid.hpp"
#include "sph/neighbour_tree.hpp"
#include "sph/density.hpp"
#include "sph/external_pressure.hpp"
#include "sph/forces.hpp"
#include "sph/gas_set.hpp"

namespace sph_test {

using gcturb::Vec3;
using gcturb::sph::Box;
using gcturb::sph::GasSet;

inline Box open_box() { return Box{}; }
inline Box periodic_box(double lx, double ly, double lz) { return Box{{lx, ly, lz}, true}; }

inline void add_particle(GasSet& g, const Vec3& x, double m, const Vec3& v = {}, double entropy = 1.0) {
  g.id.push_back(g.id.size() + 1);
  g.position.push_back(x);
  g.velocity.push_back(v);
  g.mass.push_back(m);
  g.smoothing_length.push_back(0);
  g.entropy.push_back(entropy);
  g.n_local = g.id.size();
  g.resize(g.id.size());
}

// nx x ny x nz cubic lattice of spacing a starting at origin + a/2, particle mass rho a^3.
inline GasSet lattice(int nx, int ny, int nz, double a, double rho, Vec3 origin = {}) {
  GasSet g;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        add_particle(g, origin + Vec3{(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a}, rho * a * a * a);
  return g;
}

// n uniform random points in [0, l)^3, random velocities (sigma v_rms) and entropies in
// [a_min, a_max), masses in [m, 2m).
inline GasSet random_gas(int n, double l, double m, double v_rms, double a_min, double a_max, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  GasSet g;
  for (int p = 0; p < n; ++p)
    add_particle(g, {l * u(rng), l * u(rng), l * u(rng)}, m * (1 + u(rng)),
                 {v_rms * gauss(rng), v_rms * gauss(rng), v_rms * gauss(rng)}, a_min + (a_max - a_min) * u(rng));
  return g;
}

// Every image shift to try in a brute-force sum.
inline std::vector<Vec3> image_shifts(const Box& box) {
  std::vector<Vec3> s;
  if (!box.periodic) return {Vec3{}};
  for (int z = -1; z <= 1; ++z)
    for (int y = -1; y <= 1; ++y)
      for (int x = -1; x <= 1; ++x) s.push_back({x * box.length[0], y * box.length[1], z * box.length[2]});
  return s;
}

// Brute-force density block at the given h (gas.smoothing_length).
template <class K>
void brute_density(const GasSet& g, const Box& box, std::vector<double>& rho, std::vector<double>& f,
                   std::vector<double>& divv, std::vector<double>& curlv) {
  const auto shifts = image_shifts(box);
  const std::size_t n = g.n_local;
  rho.assign(n, 0); f.assign(n, 1); divv.assign(n, 0); curlv.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double h = g.smoothing_length[i];
    double r_sum = 0, drho_dh = 0, dv_sum = 0;
    Vec3 rot{};
    for (std::size_t j = 0; j < g.size(); ++j)
      for (const Vec3& s : shifts) {
        const Vec3 d = g.position[i] - (g.position[j] + s);
        const double r = gcturb::norm(d);
        if (r >= h) continue;
        r_sum += g.mass[j] * K::w(r, h);
        // dW/dh = -(3 W + r dW/dr) / h
        drho_dh += -g.mass[j] * (3 * K::w(r, h) + r * K::dw_dr(r, h)) / h;
        if (r > 0) {
          const double fac = g.mass[j] * K::dw_dr(r, h) / r;
          const Vec3 dv = g.velocity[i] - g.velocity[j];
          dv_sum -= fac * gcturb::dot(d, dv);
          rot += fac * gcturb::cross(dv, d);
        }
      }
    rho[i] = r_sum;
    f[i] = 1.0 / (1.0 + h / (3 * r_sum) * drho_dh);  // Springel 2005 eq. 8
    divv[i] = dv_sum / r_sum;
    curlv[i] = gcturb::norm(rot) / r_sum;
  }
}

struct BruteForces {
  std::vector<Vec3> acc;
  std::vector<double> dadt, vsig;
};

// Brute-force force block from the density block in g (thesis eq. 2.5 with P - P_ext,
// Springel 2005 eq. 14 viscosity with the Balsara switch, no limiter).
template <class K, class Eos>
BruteForces brute_forces(const GasSet& g, const Box& box, double alpha, double p_ext) {
  const auto shifts = image_shifts(box);
  const std::size_t n = g.n_local, all = g.size();
  std::vector<double> P(all), c(all), F(all);
  for (std::size_t p = 0; p < all; ++p) {
    P[p] = Eos::pressure_from_entropy(g.entropy[p], g.density[p]);
    c[p] = Eos::sound_speed(P[p], g.density[p]);
    F[p] = std::abs(g.div_v[p]) / (std::abs(g.div_v[p]) + g.curl_v[p] + 1e-4 * c[p] / g.smoothing_length[p]);
  }
  BruteForces out;
  out.acc.assign(n, {});
  out.dadt.assign(n, 0);
  out.vsig.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double hi = g.smoothing_length[i], rhoi = g.density[i];
    double heat = 0, vmax = c[i];
    for (std::size_t j = 0; j < all; ++j)
      for (const Vec3& s : shifts) {
        const Vec3 d = g.position[i] - (g.position[j] + s);
        const double r = gcturb::norm(d), hj = g.smoothing_length[j];
        if (r == 0 || (r >= hi && r >= hj)) continue;
        const Vec3 gradi = (K::dw_dr(r, hi) / r) * d, gradj = (K::dw_dr(r, hj) / r) * d;
        const Vec3 gradbar = 0.5 * (gradi + gradj);
        const Vec3 vij = g.velocity[i] - g.velocity[j];
        const double w = gcturb::dot(vij, d) / r;
        double visc = 0;
        if (w < 0) {
          const double vs = c[i] + c[j] - 3 * w;
          visc = -0.5 * alpha * vs * w / (0.5 * (rhoi + g.density[j])) * 0.5 * (F[i] + F[j]);
        }
        vmax = std::max(vmax, c[i] + c[j] - 3 * std::min(w, 0.0));
        out.acc[i] -= g.mass[j] * (g.grad_h_factor[i] * (P[i] - p_ext) / (rhoi * rhoi) * gradi +
                                   g.grad_h_factor[j] * (P[j] - p_ext) / (g.density[j] * g.density[j]) * gradj +
                                   visc * gradbar);
        heat += 0.5 * g.mass[j] * visc * gcturb::dot(vij, gradbar);
      }
    out.dadt[i] = Eos::entropy_evolves ? Eos::entropy_rate_factor(rhoi) * heat : 0.0;
    out.vsig[i] = vmax;
  }
  return out;
}

// Density then forces with the neighbour tree: the production path (the time loop's finder).
template <class K>
gcturb::sph::DensityReport solve(GasSet& g, const Box& box, gcturb::sph::NeighbourLists& lists,
                                 gcturb::sph::DensityConfig cfg = {}) {
  gcturb::sph::NeighbourTree grid(g.position, box);
  return gcturb::sph::compute_density<K>(g, grid, cfg, lists);
}

template <class K, class Eos, class Ext = gcturb::sph::NoExternalPressure>
gcturb::sph::ForceReport forces(GasSet& g, const Box& box, gcturb::sph::NeighbourLists& lists,
                                gcturb::sph::ForceConfig cfg = {}, Ext ext = {}) {
  gcturb::sph::NeighbourTree grid(g.position, box);
  return gcturb::sph::compute_forces<K, Eos>(g, lists, grid, cfg, ext);
}

}  // namespace sph_test
