// The turbulence driving's parameters (DRIVING=1), read from the parameter file, and the
// construction of the module from them. The thesis code's keys keep their names and units
// (TurbEnergyIn in erg, DensityDepenTurb, OutTestTurbFile); the others are new:
//
//   TurbEnergyIn               Real     1e47      erg          dE_in, energy per injection
//   DensityDepenTurb           Integer  1         -            F(rho): 0: 1, 1: sqrt(G rho), 2: rho^-1/4
//   OutTestTurbFile            String   turb.txt               the per-injection log
//   TurbStepsBetweenInjections Integer  2         steps        N_t; 0: inject by time instead
//   TurbTimeBetweenInjections  Real     0         code time    dt between injections (N_t = 0)
//   TurbCubeSize               Real     8         code length  L_cube (CMZ 8 pc, ring 64 pc, CND 0.1 / 4 pc)
//   TurbCubesX, TurbCubesY, TurbCubesZ Integer 64 -            the tiling, centred on the origin
//   TurbActiveCubes            Integer  0         -            K cubes active per injection; 0: all
//   TurbAmplitudeMode          String   exact     -            exact | thesis | unbiased (kick_amplitude.hpp)
//   TurbRemoveCubeMean         Integer  0         -            1: remove each cube's mass-weighted mean kick
//   TurbSeed                   Integer  1         -            seed of the cube draws at injections
//   TurbLibraryFile            String   generate  -            HDF5 library (gcturb-cubes), or generate
//   TurbLibraryCubes           Integer  10        -            N_lib          } used to generate the
//   TurbLibraryPoints          Integer  128       -            n (even)       } library; with a file,
//   TurbSpectralIndex          Real     -4        -            n_s of E(k)    } a key given here must
//   TurbKMin, TurbKMax         Real     2, 128    fundamental modes           } agree with the file's
//   TurbLibrarySeed            Integer  1         -            seed           } attribute (checked)
//   TurbModeAmplitudes         String   fixed     -            fixed | rayleigh
//   TurbSolenoidalWeight       Real     -1        -            zeta in [0, 1]; negative: no projection
//
// `Params` is anything with integer(key), real(key), string(key), given(key), where(key) (the
// engine's params::ParameterSet; tests use a small map), so this header needs no parameter
// reader to compile or test.
#pragma once

#include <mpi.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "turbulence/cube_kicks.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/kick_amplitude.hpp"

namespace gcturb::turbulence {

struct DrivingConfig {
  std::string library_file;          // empty: generate with `library`
  CubeLibraryParams library;
  std::vector<std::pair<std::string, std::string>> library_keys_given;  // (key, where)
  TilingParams tiling;
  KickParams kick;
  long steps_between_injections = 2;  // 0: time mode
  double time_between_injections = 0; // code time
  std::string log_file = "turb.txt";
};

template <class Params>
DrivingConfig driving_config_from_params(const Params& p, const Units& units) {
  DrivingConfig c;
  auto fail = [&](std::string_view key, const std::string& what) -> Error {
    return Error(p.where(key) + ": " + std::string(key) + ": " + what);
  };
  auto positive_int = [&](std::string_view key) {
    const long v = p.integer(key);
    if (v < 1 || v > 1000000) throw fail(key, "must be a whole number from 1 to 1000000, not " + std::to_string(v));
    return static_cast<int>(v);
  };
  auto seed = [&](std::string_view key) {
    const long v = p.integer(key);
    if (v < 0) throw fail(key, "must be a non-negative integer");
    return static_cast<std::uint64_t>(v);
  };

  const double energy_erg = p.real("TurbEnergyIn");
  if (!(energy_erg > 0) || !std::isfinite(energy_erg)) throw fail("TurbEnergyIn", "must be positive (erg)");
  c.kick.energy_per_injection = units.from_erg(energy_erg);
  try {
    c.kick.density_factor = density_factor_from_code(p.integer("DensityDepenTurb"));
  } catch (const Error& e) {
    throw Error(p.where("DensityDepenTurb") + ": " + e.what());
  }
  try {
    c.kick.amplitude_mode = amplitude_mode_from_string(p.string("TurbAmplitudeMode"));
  } catch (const Error& e) {
    throw Error(p.where("TurbAmplitudeMode") + ": TurbAmplitudeMode: " + e.what());
  }
  c.kick.gravity_constant = units.G;
  const long remove = p.integer("TurbRemoveCubeMean");
  if (remove != 0 && remove != 1) throw fail("TurbRemoveCubeMean", "must be 0 or 1");
  c.kick.remove_cube_mean = remove == 1;
  c.log_file = p.string("OutTestTurbFile");

  c.steps_between_injections = p.integer("TurbStepsBetweenInjections");
  c.time_between_injections = p.real("TurbTimeBetweenInjections");
  if (c.steps_between_injections < 0) throw fail("TurbStepsBetweenInjections", "must be >= 0");
  if ((c.steps_between_injections > 0) == (c.time_between_injections > 0) || c.time_between_injections < 0)
    throw fail(c.steps_between_injections > 0 ? "TurbTimeBetweenInjections" : "TurbStepsBetweenInjections",
               "give either TurbStepsBetweenInjections > 0 or TurbStepsBetweenInjections 0 and "
               "TurbTimeBetweenInjections > 0");

  c.tiling.cube_size = p.real("TurbCubeSize");
  if (!(c.tiling.cube_size > 0) || !std::isfinite(c.tiling.cube_size))
    throw fail("TurbCubeSize", "must be positive (code length)");
  c.tiling.cubes_x = positive_int("TurbCubesX");
  c.tiling.cubes_y = positive_int("TurbCubesY");
  c.tiling.cubes_z = positive_int("TurbCubesZ");
  c.tiling.active_cubes = p.integer("TurbActiveCubes");
  if (c.tiling.active_cubes < 0) throw fail("TurbActiveCubes", "must be >= 0 (0: all cubes)");
  c.tiling.seed = seed("TurbSeed");

  const std::string file = p.string("TurbLibraryFile");
  c.library_file = file == "generate" ? "" : file;
  c.library.cube_count = positive_int("TurbLibraryCubes");
  c.library.points_per_side = positive_int("TurbLibraryPoints");
  c.library.spectral_index = p.real("TurbSpectralIndex");
  c.library.k_min = p.real("TurbKMin");
  c.library.k_max = p.real("TurbKMax");
  c.library.seed = seed("TurbLibrarySeed");
  try {
    c.library.amplitudes = mode_amplitudes_from_string(p.string("TurbModeAmplitudes"));
  } catch (const Error& e) {
    throw Error(p.where("TurbModeAmplitudes") + ": " + e.what());
  }
  c.library.solenoidal_weight = p.real("TurbSolenoidalWeight");
  for (const char* key : {"TurbLibraryCubes", "TurbLibraryPoints", "TurbSpectralIndex", "TurbKMin", "TurbKMax",
                          "TurbLibrarySeed", "TurbModeAmplitudes", "TurbSolenoidalWeight"})
    if (p.given(key)) c.library_keys_given.emplace_back(key, p.where(key));
  if (c.library_file.empty()) {
    try {
      c.library.check();
    } catch (const Error& e) {
      throw Error("TurbLibrary* keys: " + std::string(e.what()));
    }
  }
  return c;
}

// A library file must agree with every generation key the parameter file gives; throws
// gcturb::Error naming the key and its line.
void check_library_matches_keys(const CubeLibraryParams& in_file, const DrivingConfig& c);

// The module: the library (read or generated, once per node), the tiling, the kick and the
// cadence; collective over comm. In time mode the interval is rounded to whole ticks of the
// engine's time line (tick_duration in code time). The run begins at (start_step, start_tick);
// a restart then restore()s the saved state.
std::unique_ptr<CubeKicks> make_cube_kicks(const DrivingConfig& c, MPI_Comm comm, double tick_duration,
                                           long start_step = 0, std::int64_t start_tick = 0);

}  // namespace gcturb::turbulence
