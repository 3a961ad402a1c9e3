// No turbulence driving and no artificial outflow: the source-term modules a scene without
// them compiles in. Each inlines to nothing.
//
// Driver interface (filled by turbulence::CubeKicks, DRIVING=1; cube_kicks.hpp):
//   static D from_params(const ParameterSet&, const Units&, MPI_Comm);
//   double drive(ParticleStore&, long step, std::int64_t tick, double time, MPI_Comm, RunLog&);
//       after the closing kick of each step, at that tick of the run's clock
//       (integrate/source_clock.hpp): injects if due; the energy added, all ranks
//   double injection_interval() const;          time mode's interval (0: none, or step mode)
//   double last_kick_speed() const;              max |dv| of the last injection (0: none yet)
//   std::int64_t next_tick() const;             individual steps: the next injection's tick
//   void save(io::RestartWriter&) const;        its state into the restart files (cadence
//   void load(io::RestartReader&);              counters; sign and random stream follow from them)
// Outflow interface (filled by turbulence::NscOutflow, OUTFLOW=1):
//   static O from_params(const ParameterSet&, const Units&);
//   double apply(ParticleStore&, const Units&) const;   the kinetic energy it added
//   void save(io::RestartWriter&) const;  void load(io::RestartReader&);   as the driver
#pragma once

#include <mpi.h>

#include <cstdint>
#include <limits>

#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "core/units.hpp"

namespace gcturb::io {
class RestartWriter;
class RestartReader;
}  // namespace gcturb::io

namespace gcturb::turbulence {

struct NoDriving {
  static constexpr bool present = false;
  static constexpr const char* name = "none";
  static NoDriving from_params(const params::ParameterSet&, const Units&, MPI_Comm) { return {}; }
  double drive(ParticleStore&, long, std::int64_t, double, MPI_Comm, RunLog&) { return 0.0; }
  double injection_interval() const { return 0.0; }
  double last_kick_speed() const { return 0.0; }
  std::int64_t next_tick() const { return std::numeric_limits<std::int64_t>::max(); }
  void save(io::RestartWriter&) const {}
  void load(io::RestartReader&) {}
};

struct NoOutflow {
  static constexpr bool present = false;
  static constexpr const char* name = "none";
  static NoOutflow from_params(const params::ParameterSet&, const Units&) { return {}; }
  double apply(ParticleStore&, const Units&) const { return 0.0; }
  void save(io::RestartWriter&) const {}
  void load(io::RestartReader&) {}
};

}  // namespace gcturb::turbulence
