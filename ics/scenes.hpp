// The initial conditions of the thesis's three scenes, in code units pc, Msun, km/s
// (time unit pc/(km/s) = 0.978 Myr), the units of the parameter files in paramfiles/.
//
//   cmz_clouds    thesis §2.4: clouds on circular orbits in the Zhao bar, each a uniform
//                 sphere with a turbulent velocity field from a library cube (§2.3) scaled to
//                 |E_turb / E_pot| = 0.5
//   nuclear_disk  thesis §3.3 (ring: Zhao bar, 30 pc - 2 kpc) and §4.3 (CND: SMBH + NSC,
//                 1.5 - 4.5 pc): a disk of particles on circular orbits
//
// Circular speeds are those of the potential module itself: v_phi^2 = -R a_R(x) with a the
// module's acceleration() at the particle's (or cloud centre's) position, so the ICs and the
// run use one definition of the potential. In a rotating frame (FRAME=rotating, thesis
// §2.2.3) the velocities written are rotating-frame velocities, v - Omega z x x, as the
// snapshots hold (docs/physics.md, "The rotating frame").
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/vec3.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/cube_tiling.hpp"

namespace gcturb::ics {

// Velocity of a prograde (counter-clockwise about +z, the sense of the bar's rotation)
// circular orbit through x, parallel to the plane: |v|^2 = -R a_R, with a_R the cylindrical
// radial component of the potential's acceleration at x itself.
template <class Potential>
Vec3 circular_velocity(const Potential& potential, const Vec3& x) {
  const double R = std::hypot(x.x, x.y);
  if (!(R > 0)) throw Error("circular_velocity: a particle on the z axis has no circular orbit");
  const Vec3 a = potential.acceleration(x);
  const double a_R = (a.x * x.x + a.y * x.y) / R;
  if (!(a_R < 0))
    throw Error("circular_velocity: the potential pulls outward at (" + std::to_string(x.x) + ", " +
                std::to_string(x.y) + ", " + std::to_string(x.z) + "): no circular orbit");
  const double v = std::sqrt(-a_R * R);
  return {-v * x.y / R, v * x.x / R, 0.0};
}

// Inertial -> rotating-frame velocity for a frame turning at omega about +z.
inline Vec3 to_rotating_frame(const Vec3& v, const Vec3& x, double omega) {
  return {v.x + omega * x.y, v.y - omega * x.x, v.z};
}

// Cylindrical radius drawn from a surface density Sigma ~ R^-p on [r_min, r_max].
inline double draw_radius(std::mt19937_64& rng, double r_min, double r_max, double p) {
  const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  const double k = 2.0 - p;
  if (std::fabs(k) < 1e-12) return r_min * std::pow(r_max / r_min, u);
  return std::pow(std::pow(r_min, k) + u * (std::pow(r_max, k) - std::pow(r_min, k)), 1.0 / k);
}

inline Vec3 random_direction(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  const double cos_t = uni(rng), phi = M_PI * uni(rng), sin_t = std::sqrt(1.0 - cos_t * cos_t);
  return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}

// Gravitational potential energy of a set of particles by direct summation (no softening):
// the E_pot of |E_turb / E_pot| in thesis §2.4, for one cloud.
inline double potential_energy(const std::vector<Vec3>& x, const std::vector<double>& m, double G) {
  double e = 0;
  const long n = static_cast<long>(x.size());
#pragma omp parallel for reduction(+ : e) schedule(dynamic, 64)
  for (long i = 0; i < n; ++i) {
    double s = 0;
    for (long j = i + 1; j < n; ++j) s += m[j] / norm(x[i] - x[j]);
    e -= G * m[i] * s;
  }
  return e;
}

struct CloudsSpec {
  long clouds = 100;                  // thesis §2.4
  long particles_per_cloud = 10000;   // N_p, thesis §2.4
  double particle_mass = 30;          // m_p in Msun, thesis §2.4
  double cloud_radius = 4;            // pc, thesis §2.4
  double r_min = 30, r_max = 200;     // annulus of the cloud centres, pc, thesis §2.4
  double scale_height = 30;           // Gaussian sigma of the centres' z, pc, thesis §2.4
  double virial_ratio = 0.5;          // |E_turb / E_pot| of each cloud, thesis §2.4
  double vz_fraction = 0.5;           // |v_z| = f v_phi toward the plane, thesis §2.4
  double surface_density_index = 0;   // centres: Sigma ~ R^-p (0: uniform per area; ours)
  double omega = 0;                   // frame angular speed, code units (thesis §2.2.3: 40 km/s/kpc)
  double G = 0;                       // code units
  turbulence::CubeLibraryParams cubes;  // the cloud-turbulence cubes, thesis §2.3
  std::uint64_t seed = 1;
};

// Fills `out` with the clouds' gas particles (IDs 1.., cloud k holding IDs k N_p + 1 ..
// (k+1) N_p) and returns nothing else: everything a test needs is in the particles.
template <class Potential>
void cmz_clouds(const CloudsSpec& s, const Potential& potential, std::vector<Vec3>& pos, std::vector<Vec3>& vel,
                std::vector<double>& mass) {
  if (s.clouds < 1 || s.particles_per_cloud < 2) throw Error("cmz: need at least 1 cloud of 2 particles");
  if (!(s.r_min >= 0 && s.r_max > s.r_min)) throw Error("cmz: need 0 <= --r-min < --r-max");
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);

  // Cloud centres, "initially isolated" (thesis §2.4): a centre closer than two radii to an
  // earlier one is drawn again.
  std::vector<Vec3> centre;
  for (long tries = 0; static_cast<long>(centre.size()) < s.clouds; ++tries) {
    if (tries > 1000 * s.clouds) throw Error("cmz: cannot place the clouds without overlap; fewer or smaller clouds");
    const double R = draw_radius(rng, s.r_min, s.r_max, s.surface_density_index);
    const double phi = 2 * M_PI * uni(rng);
    const Vec3 c{R * std::cos(phi), R * std::sin(phi), s.scale_height * gauss(rng)};
    bool free = true;
    for (const Vec3& o : centre) free = free && norm(o - c) >= 2 * s.cloud_radius;
    if (free) centre.push_back(c);
  }

  std::vector<std::vector<float>> cube_cache(static_cast<std::size_t>(s.cubes.cube_count));
  const long n = s.particles_per_cloud;
  for (long k = 0; k < s.clouds; ++k) {
    // A uniform sphere (thesis §2.4: "spherical GMCs"; the profile is ours).
    std::vector<Vec3> x(n), v(n);
    std::vector<double> m(n, s.particle_mass);
    for (long i = 0; i < n; ++i) x[i] = random_direction(rng) * (s.cloud_radius * std::cbrt(uni(rng)));
    // Its turbulent field: one cube of the library, drawn at random, spanning the cloud's
    // diameter, trilinearly interpolated (thesis §2.3, "To create the initial (turbulent)
    // velocity field of an individual cloud ...").
    const int member = static_cast<int>(rng() % static_cast<std::uint64_t>(s.cubes.cube_count));
    auto& cube = cube_cache[member];
    if (cube.empty()) {
      const std::vector<double> d = turbulence::generate_cube(s.cubes, member);
      cube.assign(d.begin(), d.end());
    }
    const turbulence::CubeLibraryView view{cube.data(), s.cubes.points_per_side, 1};
    Vec3 mean{};
    for (long i = 0; i < n; ++i) {
      const Vec3 f = x[i] * (0.5 / s.cloud_radius) + Vec3{0.5, 0.5, 0.5};
      v[i] = turbulence::interpolate_cube(view, 0, f.x, f.y, f.z);
      mean += v[i] * (1.0 / static_cast<double>(n));
    }
    double e_turb = 0;
    for (long i = 0; i < n; ++i) {
      v[i] -= mean;  // the cloud's own frame: E_turb excludes its orbital motion
      e_turb += 0.5 * m[i] * norm2(v[i]);
    }
    const double e_pot = potential_energy(x, m, s.G);
    const double scale = std::sqrt(s.virial_ratio * std::fabs(e_pot) / e_turb);
    // Centre-of-mass motion: circular, parallel to the plane, plus v_z = f v_phi toward the
    // plane (thesis §2.4).
    const Vec3 c = centre[k];
    Vec3 v_cm = circular_velocity(potential, c);
    v_cm.z = -std::copysign(s.vz_fraction * norm(v_cm), c.z);
    for (long i = 0; i < n; ++i) {
      const Vec3 xi = c + x[i];
      pos.push_back(xi);
      vel.push_back(to_rotating_frame(v_cm + v[i] * scale, xi, s.omega));
      mass.push_back(m[i]);
    }
  }
}

struct DiskSpec {
  long particles = 0;
  double particle_mass = 0;           // Msun
  double r_min = 0, r_max = 0;        // pc
  double scale_height = 0;            // Gaussian sigma of z, pc
  double surface_density_index = 0;   // Sigma ~ R^-p (0: uniform per area; ours)
  double omega = 0;                   // frame angular speed, code units (0: inertial)
  std::uint64_t seed = 1;
};

// A disk of equal-mass particles, each on the circular orbit through its own position
// (thesis §3.3, §4.3: "initially in circular orbits, with their velocities calculated using
// the potential").
template <class Potential>
void nuclear_disk(const DiskSpec& s, const Potential& potential, std::vector<Vec3>& pos, std::vector<Vec3>& vel,
                  std::vector<double>& mass) {
  if (s.particles < 1) throw Error("disk: need at least one particle");
  if (!(s.r_min > 0 && s.r_max > s.r_min)) throw Error("disk: need 0 < --r-min < --r-max");
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (long i = 0; i < s.particles; ++i) {
    const double R = draw_radius(rng, s.r_min, s.r_max, s.surface_density_index);
    const double phi = 2 * M_PI * uni(rng);
    const Vec3 x{R * std::cos(phi), R * std::sin(phi), s.scale_height * gauss(rng)};
    pos.push_back(x);
    vel.push_back(to_rotating_frame(circular_velocity(potential, x), x, s.omega));
    mass.push_back(s.particle_mass);
  }
}

}  // namespace gcturb::ics
