// The run's watchdog: one check after every step of the time loop, so that no run can end
// with exit status 0 after its particles ran away (docs/physics.md, "The watchdog"). It stops
// the run (gcturb::Error on every rank, before the step's outputs: the snapshots and restart
// sets written so far stay) when
//   (a) the step's energy change is not what the modules put in and took out: with
//       E = E_kin + E_pot + E_frame (+ E_int for adiabatic gas) and the cumulative sources
//       B = E_turb + E_outflow - Q_SPH (isothermal only) - W_ext of energy.txt,
//       |Delta E - Delta B| > WatchdogEnergyTolerance x (E_kin + |E_pot| + |E_frame| + E_int)
//       (docs/physics.md, "Energy budget"; not on the first step of a run from its ICs or a
//       snapshot, which has no baseline: restart files carry it, save()/load());
//   (b) a particle moves faster, in the inertial frame, than WatchdogSpeedFactor x
//       max(sqrt(2 max(|Phi|, |g| r)) at its position, the largest gas sound speed and the
//       largest kick of the driving seen in this run, the largest speed the run started
//       with): gravity from rest gives at most the
//       escape speed (|g| r where the potential's zero is not at infinity), gas pressure a few
//       sound speeds, the driving its kick; an unbound particle moving at such a speed is
//       physical and passes;
//   (c) a position, velocity or gas entropy is NaN or infinite.
// The message names the particle (ID, type, position, speed), the term that changed its
// velocity most in the step (gravity, hydro, P_ext or kick), the step and the time.
// Cost: one pass over the local particles (with self-gravity and an external potential, one
// evaluation of that potential per particle) and one MPI_Allreduce of 15 doubles per step.
#pragma once

#include <cstdint>
#include <string>

#include <mpi.h>

#include "config.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "io/restart_file.hpp"

namespace gcturb::run {

struct WatchdogSettings {
  bool on = true;                 // WatchdogOn
  double energy_tolerance = 0;    // WatchdogEnergyTolerance (0: no energy check)
  double speed_factor = 0;        // WatchdogSpeedFactor (0: no speed check)
  static WatchdogSettings from_params(const params::ParameterSet& p);
};

// What the modules put in and took out, cumulative over the run and all ranks (energy.txt
// columns 30, 31, 33, 34), and the fastest kick of the driver's last injection.
struct WatchdogSources {
  double injected_turbulence = 0, injected_outflow = 0, sph_heating = 0, external_work = 0;
  double last_kick_speed = 0;
};

class Watchdog {
 public:
  Watchdog(WatchdogSettings settings, const config::Potential& potential, const config::Frame& frame,
           const config::ExternalPressure& external_pressure);
  Watchdog(const params::ParameterSet& p, const config::Potential& potential, const config::Frame& frame,
           const config::ExternalPressure& external_pressure)
      : Watchdog(WatchdogSettings::from_params(p), potential, frame, external_pressure) {}
  ~Watchdog();
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;

  // After step number `step` (of length dt, ending at `time`), on the synchronised state.
  // Collective over comm; throws gcturb::Error on every rank on a trip (written to `log`
  // first).
  void check(const ParticleStore& particles, const WatchdogSources& sources, long step, double time, double dt,
             MPI_Comm comm, RunLog* log = nullptr);

  // What one check hands to the next (the baseline of (a), the floors of (b)), as restart
  // records watchdog.* (docs/formats.md, "Restart files"): a run continued from restart files
  // checks every step as the run that never stopped. The same on every rank.
  void save(io::RestartWriter& w) const;
  void load(io::RestartReader& r);

 private:
  // Every member save() and load() carry, with its record name, in file order.
  template <class Self, class F>
  static void for_each_carried(Self& self, F&& f) {
    f("have_previous", self.have_previous_); f("previous_energy", self.previous_energy_);
    f("previous_sources", self.previous_sources_); f("previous_turbulence", self.previous_turbulence_);
    f("max_sound_speed", self.max_sound_speed_); f("max_kick_speed", self.max_kick_speed_);
    f("start_speed", self.start_speed_);
  }

  std::string describe(const ParticleStore& particles, std::size_t i, double dt, double kick) const;

  WatchdogSettings settings_;
  const config::Potential& potential_;
  const config::Frame& frame_;
  const config::ExternalPressure& external_pressure_;
  MPI_Op reduce_op_ = MPI_OP_NULL;
  bool have_previous_ = false;  // the last check's energy and sources: the baseline of the next
  double previous_energy_ = 0, previous_sources_ = 0, previous_turbulence_ = 0;
  // The largest sound speed and kick seen in this run, and its particles' largest speed at
  // its start (the ICs' or the snapshot's: |v| less the first step's |a| dt and kick).
  double max_sound_speed_ = 0, max_kick_speed_ = 0, start_speed_ = 0;
};

}  // namespace gcturb::run
