// The turbulence-driving module: kick + cadence (cube_kicks.hpp).
#include "turbulence/cube_kicks.hpp"

#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include "integrate/source_clock.hpp"
#include "integrate/timestep.hpp"
#include "io/restart_file.hpp"
#include "turbulence/driving_config.hpp"

namespace gcturb::turbulence {

CubeKicks::CubeKicks(std::shared_ptr<const void> library_owner, CubeLibraryView library, const TilingParams& tiling,
                     const KickParams& kick, const CadenceParams& cadence, long start_step, std::int64_t start_tick)
    : library_owner_(std::move(library_owner)),
      injector_(library, tiling, kick),
      cadence_(cadence, start_step, start_tick) {}

InjectionRecord CubeKicks::inject(long step, std::int64_t tick, const GasParticles& gas, MPI_Comm comm) {
  InjectionRecord rec = injector_.inject(cadence_.next_injection(), gas, comm);
  const std::uint64_t missed = cadence_.record(step, tick);
  if (missed > 0) {
    const std::string note = std::to_string(missed) +
                             " scheduled injection(s) passed without one: the step is longer than the "
                             "injection interval";
    rec.warning = rec.warning.empty() ? note : rec.warning + "; " + note;
  }
  return rec;
}


CubeKicks CubeKicks::from_params(const params::ParameterSet& p, const Units& units, MPI_Comm comm) {
  DrivingConfig c = driving_config_from_params(p, units);
  c.kick.exact_sums = p.integer("RankCountInvariant") != 0;  // an engine key: the run's choice
  const integrate::Timestep step = integrate::Timestep::from_params(p);
  const long steps_given = c.steps_between_injections;
  // Individual steps: step mode counts SourceTimestep steps, at their ticks of the engine's
  // timeline, which the time loop stops at to inject (src/run/sources.cpp).
  if (step.individual() && steps_given > 0) {
    if (!(step.source_step() > 0))
      throw Error(p.where("SourceTimestep") +
                  ": SourceTimestep: individual time steps with TurbStepsBetweenInjections > 0 need the step "
                  "the injections count in (the thesis's fixed step); give it, or inject by "
                  "TurbTimeBetweenInjections");
    c.time_between_injections = static_cast<double>(steps_given) * step.source_step();
    c.steps_between_injections = 0;
  }
  // The interval in ticks of the run's clock, which the integrator keeps and gives drive()
  // the ticks of (integrate/source_clock.hpp); in step mode the ticks are not used.
  const double interval = c.steps_between_injections == 0 ? c.time_between_injections : 0.0;
  std::unique_ptr<CubeKicks> made;
  try {
    made = make_cube_kicks(c, comm, integrate::SourceClock::for_run(step, interval).tick_duration);
  } catch (const Error& e) {
    // ticks_for_interval's complaint, named by its key.
    if (c.steps_between_injections == 0 && std::string(e.what()).find("cadence") != std::string::npos)
      throw Error(p.where("TurbTimeBetweenInjections") + ": TurbTimeBetweenInjections: " + e.what());
    throw;
  }
  CubeKicks k = std::move(*made);
  k.injection_interval_ = interval;
  k.log_path_ = p.string("OutputDir") + "/" + c.log_file;
  std::ostringstream d;
  d << "turbulence driving: dE_in " << p.real("TurbEnergyIn") << " erg per injection, "
    << (c.steps_between_injections > 0 ? "every " + std::to_string(c.steps_between_injections) + " steps"
                                       : "every " + std::to_string(c.time_between_injections) + " (code time" +
                                             (steps_given > 0 ? ", " + std::to_string(steps_given) +
                                                                    " x SourceTimestep)"
                                                              : std::string(")")))
    << (step.individual() ? " at its own time, on every gas particle whatever its time bin" : "")
    << ", F(rho) DensityDepenTurb " << p.integer("DensityDepenTurb") << ", " << to_string(c.kick.amplitude_mode)
    << " amplitude" << (c.kick.remove_cube_mean ? ", cube means removed" : "") << "; " << c.tiling.cubes_x << " x "
    << c.tiling.cubes_y << " x " << c.tiling.cubes_z << " cubes of " << c.tiling.cube_size << " ("
    << (c.tiling.active_cubes > 0 ? std::to_string(c.tiling.active_cubes) : std::string("all")) << " active); library "
    << (c.library_file.empty() ? std::string("generated at start-up") : c.library_file) << "; log " << k.log_path_;
  if (c.steps_between_injections > 0 && !step.fixed())
    d << "; note: steps are adaptive, so the injected power follows the step length "
         "(TurbTimeBetweenInjections injects at a fixed rate)";
  k.description_ = d.str();
  return k;
}

double CubeKicks::drive(ParticleStore& particles, long step, std::int64_t tick, double time, MPI_Comm comm,
                        RunLog& info) {
  if (!log_) {
    log_ = std::make_unique<TurbulenceLog>(log_path_, info.writes(), info.appends(), log_cut_to_);
    info.info(description_);
  }
  if (!due(step, tick)) return 0.0;
  const std::size_t n_gas = particles.count_gas();
  const GasParticles gas{std::span<const Vec3>(particles.position.data(), n_gas),
                         std::span<Vec3>(particles.velocity.data(), n_gas),
                         std::span<const double>(particles.mass.data(), n_gas),
                         std::span<const double>(particles.density.data(), n_gas),
                         std::span<const std::uint64_t>(particles.id.data(), n_gas)};
  const InjectionRecord rec = inject(step, tick, gas, comm);
  log_->record(time, rec);
  last_kick_speed_ = rec.max_kick_speed;
  if (!rec.warning.empty()) info.warning("turbulence injection", rec.warning);
  return rec.energy_injected;
}


// The cadence is the whole state: the sign and the random draws follow from the injection
// index (cube_kicks.hpp, "Restarts"). Identical on every rank, so any rank's file restores it.
void CubeKicks::save(io::RestartWriter& w) const {
  const CadenceState& s = cadence_.state();
  w.value("driver.injections_done", s.injections_done);
  w.value("driver.next_step", s.next_step);
  w.value("driver.next_tick", s.next_tick);
  w.value("driver.log_length", log_ ? log_->length() : std::int64_t{-1});
}

void CubeKicks::load(io::RestartReader& r) {
  CadenceState s;
  r.value("driver.injections_done", s.injections_done);
  r.value("driver.next_step", s.next_step);
  r.value("driver.next_tick", s.next_tick);
  r.value("driver.log_length", log_cut_to_);
  // -1: the log was not opened yet when the set was written (individual steps drive at the
  // full synchronisations only): the continued run starts it, header first.
  if (log_cut_to_ < 0) log_cut_to_ = 0;
  cadence_.restore(s);
}

}  // namespace gcturb::turbulence
