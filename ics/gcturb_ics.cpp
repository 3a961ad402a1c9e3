// gcturb-ics: initial conditions of the thesis's scenes (ics/scenes.hpp), written as Gadget
// ICs (HDF5 or format 1) in code units pc, Msun, km/s.
//
//   gcturb-ics cmz  [--scale f] [--option value ...] -o cmz_ics      thesis §2.4
//   gcturb-ics ring [--omega-bar 63] [--sound-speed 10] -o ring_ics  thesis §3.3, Table 3.1
//   gcturb-ics cnd  [...] -o cnd_ics                                 thesis §4.3
//   gcturb-ics <scene> --help
//
// Every physical choice is an option whose default is the thesis's value. --scale f
// multiplies the particle number by f and divides the particle mass by f: the same scene
// (geometry, total mass, temperature, orbits) at lower resolution. The default seed is fixed
// (--seed 1), so the same command writes the same file.
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "ic_options.hpp"
#include "io/snapshot.hpp"
#include "potentials/smbh_nsc.hpp"
#include "potentials/zhao_bar.hpp"
#include "scenes.hpp"

namespace gcturb::ics {
namespace {

constexpr double kUnitLengthCm = cgs::parsec;  // 1 pc
constexpr double kUnitMassG = cgs::solar_mass;  // 1 Msun
constexpr double kUnitVelocityCmPerS = cgs::km;  // 1 km/s

// Options every scene has.
std::vector<Option> common_options(double temperature_K, const char* temperature_ref) {
  return {
      {"scale", 1, "particle number x f, particle mass / f (total mass and geometry kept)"},
      {"seed", 1, "random seed (fixed default: the same command writes the same file)"},
      {"format", 3, "3: HDF5 (Gadget-2 layout), 1: Gadget format 1"},
      {"temperature", temperature_K, std::string("gas temperature in K (") + temperature_ref + "); U = c_s^2 = kT/(mu m_p)"},
      {"mean-molecular-weight", 2.0, "mu in m_p (MeanMolecularWeight's default: molecular hydrogen)"},
  };
}

std::vector<Option> bar_options(double omega_bar) {
  return {
      {"omega-bar", omega_bar, "bar pattern speed in km/s/kpc (thesis §2.2.3: 40 slow; §3.2: 63 fast); velocities are written in this rotating frame (0: inertial)"},
      {"bar-alpha", 0.25, "alpha of thesis eq. 2.7 (§2.2.3); = BarAlpha"},
      {"bar-b20", 0.3, "b20 of thesis eq. 2.9 (§2.2.3); = BarB20"},
      {"bar-b22", 0.1, "b22 of thesis eq. 2.9 (§2.2.3); = BarB22"},
      {"bar-rho0", 40, "rho0 in Msun/pc^3 (thesis §2.2.3); = BarRho0"},
      {"bar-r0", 100, "r0 in pc (thesis §2.2.3); = BarR0"},
      {"bar-core-radius", 0.05, "core radius in pc (the thesis code's); = BarCoreRadius"},
      {"bar-black-hole-mass", 4e6, "central point mass in Msun (thesis §4.2.1, in the thesis code's CMZ runs); = BarBlackHoleMass"},
      {"bar-black-hole-softening", 0.05, "its Plummer softening in pc; = BarBlackHoleSoftening"},
  };
}

potentials::ZhaoBar make_bar(const Options& o, const Units& u) {
  potentials::ZhaoBarParameters q = potentials::ZhaoBar::thesis_parameters(u);
  const double pc = u.from_pc(1.0);
  q.alpha = o["bar-alpha"];
  q.b20 = o["bar-b20"];
  q.b22 = o["bar-b22"];
  q.rho0 = u.from_msun(o["bar-rho0"]) / (pc * pc * pc);
  q.r0 = u.from_pc(o["bar-r0"]);
  q.core_radius = u.from_pc(o["bar-core-radius"]);
  q.black_hole_mass = u.from_msun(o["bar-black-hole-mass"]);
  q.black_hole_softening = u.from_pc(o["bar-black-hole-softening"]);
  return potentials::ZhaoBar(q);
}

std::vector<Option> concat(std::vector<Option> a, const std::vector<Option>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

long scaled_count(double n, double scale, const char* what) {
  if (!(scale > 0)) throw Error("option --scale must be positive");
  const long k = std::lround(n * scale);
  if (k < 1) throw Error(std::string("--scale leaves no ") + what);
  return k;
}

struct Scene {
  std::vector<Vec3> pos, vel;
  std::vector<double> mass;
};

Scene make_cmz(const Options& o, const Units& u) {
  CloudsSpec s;
  s.clouds = o.integer("clouds");
  s.particles_per_cloud = scaled_count(static_cast<double>(o.integer("particles-per-cloud")), o["scale"], "particles");
  s.particle_mass = o["particle-mass"] * o.integer("particles-per-cloud") / static_cast<double>(s.particles_per_cloud);
  s.cloud_radius = o["cloud-radius"];
  s.r_min = o["r-min"];
  s.r_max = o["r-max"];
  s.scale_height = o["scale-height"];
  s.virial_ratio = o["virial-ratio"];
  s.vz_fraction = o["vz-fraction"];
  s.surface_density_index = o["surface-density-index"];
  s.omega = u.from_km_per_s_per_kpc(o["omega-bar"]);
  s.G = u.G;
  s.cubes.cube_count = static_cast<int>(o.integer("cube-count"));
  s.cubes.points_per_side = static_cast<int>(o.integer("cube-points"));
  s.cubes.spectral_index = o["cube-spectral-index"];
  s.cubes.k_min = o["cube-k-min"];
  s.cubes.k_max = o["cube-k-max"];
  s.cubes.seed = static_cast<std::uint64_t>(o.integer("cube-seed"));
  s.cubes.check();
  s.seed = static_cast<std::uint64_t>(o.integer("seed"));
  Scene sc;
  cmz_clouds(s, make_bar(o, u), sc.pos, sc.vel, sc.mass);
  std::printf("cmz: %ld clouds x %ld particles of %g Msun (radius %g pc, |E_turb/E_pot| = %g)\n", s.clouds,
              s.particles_per_cloud, s.particle_mass, s.cloud_radius, s.virial_ratio);
  return sc;
}

Scene make_disk(const Options& o, const Units& u, bool bar, long particles, double particle_mass) {
  DiskSpec s;
  s.particles = particles;
  s.particle_mass = particle_mass;
  s.r_min = o["r-min"];
  s.r_max = o["r-max"];
  s.scale_height = o["scale-height"];
  s.surface_density_index = o["surface-density-index"];
  s.seed = static_cast<std::uint64_t>(o.integer("seed"));
  Scene sc;
  if (bar) {
    s.omega = u.from_km_per_s_per_kpc(o["omega-bar"]);
    nuclear_disk(s, make_bar(o, u), sc.pos, sc.vel, sc.mass);
  } else {
    potentials::SmbhNscParameters q = potentials::SmbhNsc::thesis_parameters(u);
    q.black_hole_mass = u.from_msun(o["black-hole-mass"]);
    q.black_hole_softening = u.from_pc(o["black-hole-softening"]);
    q.nsc_circular_speed = u.from_km_per_s(o["nsc-circular-speed"]);
    q.nsc_core_radius = u.from_pc(o["nsc-core-radius"]);
    nuclear_disk(s, potentials::SmbhNsc(q), sc.pos, sc.vel, sc.mass);
  }
  std::printf("disk: %ld particles of %g Msun, %g - %g pc, scale height %g pc\n", s.particles, s.particle_mass,
              s.r_min, s.r_max, s.scale_height);
  return sc;
}

std::vector<Option> scene_options(const std::string& scene) {
  if (scene == "cmz")
    return concat(concat(common_options(100, "thesis §2.4"),
                         {
                             {"clouds", 100, "number of clouds (thesis §2.4)"},
                             {"particles-per-cloud", 1e4, "N_p before --scale (thesis §2.4)"},
                             {"particle-mass", 30, "m_p in Msun before --scale (thesis §2.4)"},
                             {"cloud-radius", 4, "cloud radius in pc (thesis §2.4); uniform spheres"},
                             {"r-min", 30, "inner radius of the annulus of cloud centres, pc (thesis §2.4)"},
                             {"r-max", 200, "outer radius, pc (thesis §2.4)"},
                             {"scale-height", 30, "Gaussian scale height (sigma) of the centres' z, pc (thesis §2.4)"},
                             {"surface-density-index", 0, "centres with Sigma ~ R^-p (0: uniform per area; thesis: 'randomly')"},
                             {"virial-ratio", 0.5, "|E_turb/E_pot| of each cloud (thesis §2.4)"},
                             {"vz-fraction", 0.5, "v_z = f v_phi, toward the plane (thesis §2.4)"},
                             {"cube-count", 10, "library cubes for the clouds' turbulence (thesis §2.3)"},
                             {"cube-points", 128, "points per cube side (thesis §2.3)"},
                             {"cube-spectral-index", -4, "P(k) ~ k^n (thesis §2.3)"},
                             {"cube-k-min", 2, "k_min (thesis §2.3)"},
                             {"cube-k-max", 128, "k_max (thesis §2.3)"},
                             {"cube-seed", 1, "seed of the cube library"},
                         }),
                  bar_options(40));
  if (scene == "ring")
    return concat(concat(common_options(0, "0: from --sound-speed"),
                         {
                             {"sound-speed", 0.6, "isothermal c_s in km/s when --temperature is 0 (Table 3.1: 0.6 LSP/LT/HT, 10 HSP)"},
                             {"total-mass", 1e8, "disk mass in Msun (thesis §3.3)"},
                             {"particle-mass", 130, "particle mass in Msun before --scale (thesis §3.3)"},
                             {"r-min", 30, "inner radius, pc (thesis §3.3)"},
                             {"r-max", 2000, "outer radius, pc (thesis §3.3)"},
                             {"scale-height", 50, "Gaussian scale height (sigma) of z, pc (thesis §3.3)"},
                             {"surface-density-index", 0, "Sigma ~ R^-p (0: uniform; the thesis does not say)"},
                         }),
                  bar_options(40));
  if (scene == "cnd")
    return concat(common_options(200, "thesis §4.3"),
                  {
                      {"particles", 1e6, "particle number before --scale (thesis §4.3)"},
                      {"total-mass", 4.5e4, "disk mass in Msun (thesis §4.3)"},
                      {"r-min", 1.5, "inner radius, pc (thesis §4.3)"},
                      {"r-max", 4.5, "outer radius, pc (thesis §4.3)"},
                      {"scale-height", 0.2, "Gaussian scale height (sigma) of z, pc (thesis §4.3)"},
                      {"surface-density-index", 0, "Sigma ~ R^-p (0: uniform; the thesis does not say)"},
                      {"black-hole-mass", 4e6, "M_bh in Msun (thesis eq. 4.2); = BlackHoleMass"},
                      {"black-hole-softening", 0.01, "its Plummer softening in pc; = BlackHoleSoftening"},
                      {"nsc-circular-speed", 98.6, "v_c in km/s (thesis eq. 4.3); = NscCircularSpeed"},
                      {"nsc-core-radius", 2, "R_c in pc (thesis eq. 4.3); = NscCoreRadius"},
                  });
  throw Error("unknown scene '" + scene + "': the scenes are cmz, ring, cnd");
}

int run(int argc, char** argv) {
  const char* usage = "usage: gcturb-ics cmz|ring|cnd [--option value ...] -o FILE   (gcturb-ics <scene> --help)";
  if (argc < 2) throw Error(usage);
  const std::string scene = argv[1];
  if (scene == "--help" || scene == "-h") {
    std::cout << usage << "\n";
    return 0;
  }
  // The units the file is written in: the scenes are built in pc, Msun, km/s and converted.
  Options o(concat(scene_options(scene),
                   {{"unit-length-cm", kUnitLengthCm, "code unit of length the ICs are written in, cm (1 pc)"},
                    {"unit-mass-g", kUnitMassG, "code unit of mass the ICs are written in, g (1 Msun)"},
                    {"unit-velocity-cm-s", kUnitVelocityCmPerS, "code unit of velocity the ICs are written in, cm/s (1 km/s)"}}));
  std::vector<std::string> args(argv + 2, argv + argc);
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << "gcturb-ics " << scene << ": options (default values are the thesis's)\n" << o.help();
    return 0;
  }
  o.parse(args);
  if (o.output().empty()) throw Error(std::string("no output file: give -o FILE\n") + usage);
  const int format = static_cast<int>(o.integer("format"));
  if (format != 1 && format != 3) throw Error("option --format must be 1 or 3");
  const Units u = Units::from_cgs(kUnitLengthCm, kUnitMassG, kUnitVelocityCmPerS, o["mean-molecular-weight"]);

  Scene sc;
  double cs2 = u.isothermal_cs2(o["temperature"]);
  if (scene == "cmz") {
    sc = make_cmz(o, u);
  } else if (scene == "ring") {
    const long n = scaled_count(o["total-mass"] / o["particle-mass"], o["scale"], "particles");
    sc = make_disk(o, u, true, n, o["total-mass"] / static_cast<double>(n));
    if (o["temperature"] == 0) cs2 = std::pow(u.from_km_per_s(o["sound-speed"]), 2);
  } else {
    const long n = scaled_count(static_cast<double>(o.integer("particles")), o["scale"], "particles");
    sc = make_disk(o, u, false, n, o["total-mass"] / static_cast<double>(n));
  }
  if (!(cs2 > 0)) throw Error("the gas needs a positive --temperature (or --sound-speed)");

  ParticleStore store;
  store.resize(sc.pos.size());
  for (std::size_t i = 0; i < sc.pos.size(); ++i) {
    store.position[i] = sc.pos[i];
    store.velocity[i] = sc.vel[i];
    store.mass[i] = sc.mass[i];
    store.id[i] = i + 1;
    store.type[i] = kGasType;
    store.internal_energy[i] = cs2;  // isothermal convention: U holds c_s^2 (src/sph/eos.hpp)
  }
  std::array<double, 3> out_units{o["unit-length-cm"], o["unit-mass-g"], o["unit-velocity-cm-s"]};
  if (!o.units_from().empty()) out_units = units_from_parameter_file(o.units_from());
  for (double unit : out_units)
    if (!(unit > 0) || !std::isfinite(unit)) throw Error("the --unit-* options must be > 0");
  // From pc, Msun, km/s to the output units; each factor is exactly 1 for the defaults, so
  // the default ICs are unchanged. U holds c_s^2, a velocity squared.
  const double to_length = kUnitLengthCm / out_units[0], to_mass = kUnitMassG / out_units[1],
               to_velocity = kUnitVelocityCmPerS / out_units[2];
  for (std::size_t i = 0; i < store.size(); ++i) {
    store.position[i] = store.position[i] * to_length;
    store.velocity[i] = store.velocity[i] * to_velocity;
    store.mass[i] *= to_mass;
    store.internal_energy[i] *= to_velocity * to_velocity;
  }
  io::SnapshotMeta meta;
  meta.unit_length_cm = out_units[0];
  meta.unit_mass_g = out_units[1];
  meta.unit_velocity_cm_per_s = out_units[2];
  meta.double_precision = true;
  meta.code_version = "gcturb-ics " + scene;
  std::string base = o.output();
  if (format == 3 && base.size() > 5 && base.substr(base.size() - 5) == ".hdf5") base.resize(base.size() - 5);
  io::write_snapshot(base, format, 1, store, meta, MPI_COMM_WORLD);
  double total = 0;
  for (double m : sc.mass) total += m;
  std::printf("wrote %s: %zu gas particles, %.6g Msun, c_s = %.4g km/s (units: %.10g cm, %.10g g, %.10g cm/s)\n",
              io::snapshot_file_name(base, format, 1, 0).c_str(), sc.pos.size(), total, std::sqrt(cs2), out_units[0],
              out_units[1], out_units[2]);
  return 0;
}

}  // namespace
}  // namespace gcturb::ics

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rc = 0;
  try {
    rc = gcturb::ics::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gcturb-ics: %s\n", e.what());
    rc = 1;
  }
  MPI_Finalize();
  return rc;
}
