// The turbulence-driving module (DRIVING=1, config::Driver; README.md "Build options"):
// the cube library, the tiling, the kick and its cadence together.
//
// In the time loop (src/run/time_loop.cpp, src/run/sources.cpp): built by from_params(), then
// drive() after the closing kick of every step, when positions and velocities are
// synchronised, with the tick of that time on the run's clock, which the integrator keeps
// (integrate/source_clock.hpp). drive() injects when the cadence says so, writes the record to
// the turbulence log (OutTestTurbFile in OutputDir, opened at the first call, when a line
// describing the driving goes to info.txt) and returns the energy injected, measured from the
// velocities before and after. With fixed steps one tick is one step
// (TurbTimeBetweenInjections is rounded to whole steps); with adaptive steps an injection
// happens at the first step end at or after its time. In step mode (TurbStepsBetweenInjections
// = N_t) adaptive steps inject every N_t steps whatever their length. With individual steps
// step mode injects every N_t SourceTimestep, and the time loop stops at each injection's tick
// (next_tick()) to inject there.
//
// Library-level use (tests, bench/): the constructor, due(step, tick) and inject().
//
// Restarts: state() is three integers (injection_cadence.hpp); restore() it and the run
// continues with the same cadence, signs and random draws as if it had not stopped. The
// restart files also hold the log's length, and the log is cut back to it, so that the
// injections made again after a restart are logged once.
// When the library lives in a node-shared window (make_cube_kicks), destroying the module is
// collective: every rank destroys it, before MPI_Finalize.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <memory>

#include <string>

#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "core/units.hpp"
#include "turbulence/injection_cadence.hpp"
#include "turbulence/kick_injector.hpp"
#include "turbulence/turbulence_log.hpp"

namespace gcturb::io {
class RestartWriter;
class RestartReader;
}  // namespace gcturb::io

namespace gcturb::turbulence {

class CubeKicks {
 public:
  static constexpr bool present = true;
  static constexpr const char* name = "cubes";

  // `library_owner` keeps the memory behind `library` alive (a SharedCubeLibrary or a
  // CubeLibrary); the run begins at (start_step, start_tick).
  CubeKicks(std::shared_ptr<const void> library_owner, CubeLibraryView library, const TilingParams& tiling,
            const KickParams& kick, const CadenceParams& cadence, long start_step = 0, std::int64_t start_tick = 0);

  // The module from the parameter file's keys (driving_config.hpp); collective over comm:
  // the library is read from TurbLibraryFile or generated, identically on every rank count.
  static CubeKicks from_params(const params::ParameterSet& p, const Units& units, MPI_Comm comm);

  // After the closing kick of step number `step` (steps done since the start), at `time`,
  // tick `tick` of the run's clock: injects if due, logs it, and returns the kinetic energy
  // added over all ranks (0 when not due). Collective over comm. Warnings (no kick, missed
  // injections) also go to `info`.
  double drive(ParticleStore& particles, long step, std::int64_t tick, double time, MPI_Comm comm, RunLog& info);
  // The interval of time mode in code time (0 in step mode), for the run's clock.
  double injection_interval() const { return injection_interval_; }
  // max |dv| of the last injection of this job, all ranks (0: none yet); the run's watchdog
  // allows speeds up to a multiple of it (src/run/watchdog.hpp)
  double last_kick_speed() const { return last_kick_speed_; }

  bool due(long step, std::int64_t tick) const { return cadence_.due(step, tick); }
  // Individual time steps (time mode on the engine's timeline): the tick of the next injection.
  std::int64_t next_tick() const { return cadence_.state().next_tick; }

  // The injection due at (step, tick): kicks, advances the cadence, returns the record
  // (with a warning if it was not applied or if scheduled injections were passed).
  InjectionRecord inject(long step, std::int64_t tick, const GasParticles& gas, MPI_Comm comm);

  const CadenceState& state() const { return cadence_.state(); }
  void restore(const CadenceState& s) { cadence_.restore(s); }
  void save(io::RestartWriter& w) const;  // the restart files' driver records
  void load(io::RestartReader& r);
  const KickInjector& injector() const { return injector_; }

 private:
  std::shared_ptr<const void> library_owner_;
  KickInjector injector_;
  InjectionCadence cadence_;
  // Set by from_params only (the time loop's use).
  double injection_interval_ = 0;
  std::string log_path_;
  std::string description_;  // for info.txt, at the first drive()
  std::unique_ptr<TurbulenceLog> log_;
  std::int64_t log_cut_to_ = -1;  // load(): the log's length when the restart files were written
  double last_kick_speed_ = 0;
};

}  // namespace gcturb::turbulence
