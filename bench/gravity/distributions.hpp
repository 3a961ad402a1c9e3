// Deterministic particle sets for the gravity benchmarks and tests:
// a Plummer sphere, and the clumpy galactic-centre set (100 clouds of radius 4 pc, 1000
// equal-mass particles each, in an annulus 30-200 pc with scale height 30 pc). The random
// numbers come from std::mt19937_64 (its sequence is fixed by the standard) through our own
// transforms, so every platform draws the same particles for the same seed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "core/vec3.hpp"
#include "gravity/octree.hpp"

namespace gcturb::bench {

struct ParticleSet {
  std::vector<Vec3> position;
  std::vector<double> mass;
  double G = 1;  // in the set's units
};

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  Vec3 in_unit_ball() {
    for (;;) {
      const Vec3 v{uniform(-1, 1), uniform(-1, 1), uniform(-1, 1)};
      if (norm2(v) <= 1) return v;
    }
  }
  Vec3 unit_vector() {
    const double z = uniform(-1, 1), phi = 2 * std::numbers::pi * uniform();
    const double s = std::sqrt(1 - z * z);
    return {s * std::cos(phi), s * std::sin(phi), z};
  }

 private:
  std::mt19937_64 engine_;
};

// Plummer (1911) sphere, G = M = a = 1 (Aarseth, Henon & Wielen 1974 sampling of the
// cumulative mass), radii cut at the 99.9% mass radius as is usual.
inline ParticleSet plummer_sphere(std::size_t n, std::uint64_t seed = 1) {
  ParticleSet s;
  Random rng(seed);
  s.position.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = rng.uniform(1e-10, 0.999);
    const double r = 1.0 / std::sqrt(std::pow(x, -2.0 / 3.0) - 1.0);
    s.position.push_back(r * rng.unit_vector());
  }
  s.mass.assign(n, 1.0 / static_cast<double>(n));
  return s;
}

// Clumpy galactic-centre distribution in pc, Msun (G in pc (km/s)^2 / Msun): cloud centres
// uniform per unit area in the annulus r_in < R < r_out, heights from an exponential of
// scale height z0 (either sign), each cloud a uniform sphere of `cloud_radius`.
inline ParticleSet clumpy_galactic_centre(int clouds = 100, int per_cloud = 1000, std::uint64_t seed = 2,
                                          double particle_mass = 100.0, double r_in = 30, double r_out = 200,
                                          double z0 = 30, double cloud_radius = 4) {
  ParticleSet s;
  s.G = 4.300917e-3;
  Random rng(seed);
  s.position.reserve(static_cast<std::size_t>(clouds) * per_cloud);
  for (int c = 0; c < clouds; ++c) {
    const double R = std::sqrt(rng.uniform(r_in * r_in, r_out * r_out));
    const double phi = 2 * std::numbers::pi * rng.uniform();
    const double z = (rng.uniform() < 0.5 ? -1 : 1) * z0 * -std::log(1 - rng.uniform());
    const Vec3 centre{R * std::cos(phi), R * std::sin(phi), z};
    for (int k = 0; k < per_cloud; ++k) s.position.push_back(centre + cloud_radius * rng.in_unit_ball());
  }
  s.mass.assign(s.position.size(), particle_mass);
  return s;
}

// SPH-like smoothing lengths for equal-mass particles: the radius of the sphere around each
// particle that holds n_ngb particles (itself included; Gadget-2's DesNumNgb, 64 in the
// thesis), found with the tree's range search. Used as adaptive gas softening
// (ADAPTIVE_GRAVSOFT_FORGAS: spline support = max(h_sph, floor)).
inline std::vector<double> neighbour_radii(const std::vector<Vec3>& position, int n_ngb) {
  const std::vector<double> zero(position.size(), 0.0), unit(position.size(), 1.0);
  const gravity::Octree tree = gravity::Octree::build(position, unit, zero);
  std::vector<double> h(position.size(), 0.0);
  const auto n = static_cast<std::int64_t>(position.size());
#pragma omp parallel
  {
    std::vector<double> d2;
#pragma omp for schedule(dynamic, 64)
    for (std::int64_t i = 0; i < n; ++i) {
      // first guess: the radius holding n_ngb particles at the mean density of the root
      // cube's 8^5 cells, shrunk; grows by 1.6 until enough are found
      double r = tree.root.side * std::cbrt(static_cast<double>(n_ngb) / static_cast<double>(position.size())) * 0.05;
      for (;;) {
        d2.clear();
        tree.for_each_particle_within(position[i], r, [&](std::uint32_t k) { d2.push_back(norm2(tree.position[k] - position[i])); });
        if (static_cast<int>(d2.size()) >= n_ngb || d2.size() == position.size()) break;
        r *= 1.6;
      }
      const auto nth = d2.begin() + (std::min<std::size_t>(n_ngb, d2.size()) - 1);
      std::nth_element(d2.begin(), nth, d2.end());
      h[i] = std::sqrt(*nth);
    }
  }
  return h;
}

// A periodic test set: `clumps` Plummer spheres (scale 0.02 x the smallest side) of
// per_clump particles at random centres and `uniform` particles spread over the box
// [0, L), everything wrapped into it.
inline std::vector<Vec3> clustered_periodic_box(const Vec3& L, int clumps, int per_clump, int uniform,
                                                std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double scale = 0.02 * std::min({L.x, L.y, L.z});
  std::vector<Vec3> x;
  for (int c = 0; c < clumps; ++c) {
    const Vec3 centre{u(rng) * L.x, u(rng) * L.y, u(rng) * L.z};
    const ParticleSet p = plummer_sphere(static_cast<std::size_t>(per_clump), seed + 10 + static_cast<std::uint64_t>(c));
    for (const Vec3& y : p.position) x.push_back(centre + scale * y);  // plummer_sphere: scale radius 1
  }
  for (int i = 0; i < uniform; ++i) x.push_back({u(rng) * L.x, u(rng) * L.y, u(rng) * L.z});
  for (Vec3& y : x)
    for (int k = 0; k < 3; ++k) {
      y[k] -= L[k] * std::floor(y[k] / L[k]);
      if (y[k] >= L[k]) y[k] = 0;
    }
  return x;
}

}  // namespace gcturb::bench
