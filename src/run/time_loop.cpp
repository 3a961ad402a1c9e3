// The time loop (docs/architecture.md, "One step"): Simulation::run() as its named stages,
// the start of a run, one global step (Gadget-2's kick-drift-kick, Springel 2005 section 5,
// the sources after the closing kick) and one step of individual time steps (the stops at
// the snapshots' and the sources' ticks, the forces of the active particles, their closing
// kicks, the new steps), each a list of calls to the integrator, the force pipeline and the
// run control.
#include <algorithm>
#include <functional>
#include <string>

#include "run/run_helpers.hpp"
#include "run/simulation.hpp"

namespace gcturb {

using run_detail::fmt;
using run_detail::ScopedTimer;
using Ticks = run::Integrator::Ticks;

// The domain first: it moves particles between ranks, and the active set is of the local
// particles after it (individual steps; with a global step every particle is active).
void Simulation::compute_forces() {
  forces_.update_domain(particles_, total_particles_);
  const run::ActiveSet active = integrator_.individual()
                                    ? integrator_.mark_active()
                                    : run::ActiveSet::everyone(static_cast<long long>(total_particles_));
  forces_.compute(particles_, active, integrator_.time());
}

// Global steps: the sources on the synchronised x and v after the closing kick, the outflow,
// then the turbulence driving, whose N_t cadence counts `count` (the step count). Individual
// steps: at their own times (src/run/sources.cpp).
void Simulation::apply_sources(long count) {
  if constexpr (config::Outflow::present) {
    // On the synchronised velocities after the kick.
    ScopedTimer timer(timers_.sources);
    CommPhaseScope phase(CommPhase::sources);
    apply_outflow();
  }
  if constexpr (config::Driver::present) {
    // Turbulence driving hook (thesis eq. 4.4): on the synchronised x and v, every N_t steps.
    ScopedTimer timer(timers_.sources);
    CommPhaseScope phase(CommPhase::sources);
    energy_.injected_turbulence +=
        driver_.drive(particles_, count, integrator_.source_tick(), integrator_.time(), comm_, control_.log());
  }
}

// The run control's outputs of the particles as they are now: with individual steps a
// snapshot shows them predicted to now (Integrator::predict_for_output), and an output time
// is reached on the timeline.
io::PredictedValues Simulation::shown_values() const {
  if (!integrator_.individual()) return {};
  return [this](std::size_t i, Vec3& v, double& u) { integrator_.predict_for_output(i, v, u); };
}

void Simulation::write_snapshot() { control_.write_snapshot(particles_, shown_values(), integrator_.time()); }

void Simulation::write_outputs_due(double dt) {
  std::function<bool(double)> reached;
  if (integrator_.individual()) reached = [&](double t) { return integrator_.reached(t); };
  control_.write_outputs_due(integrator_.time(), dt, reached, particles_, shown_values());
}

void Simulation::write_statistics_if_due(bool force) {
  control_.write_statistics_if_due(force, particles_, integrator_.time(), energy_);
}

void Simulation::check_watchdog() {
  control_.check_watchdog(particles_, energy_, driver_.last_kick_speed(), integrator_.step(), integrator_.time());
}

// The start: the logs; from ICs or a snapshot the first forces, statistics and outputs; with
// individual steps the first bins (restart files hold the forces and the bins: the loop goes
// straight on).
void Simulation::begin_run() {
  control_.open_outputs(params_, start_ != Start::InitialConditions, what_runs());
  forces_.set_log(&control_.log());
  integrator_.set_log(&control_.log());
  const double time = integrator_.time();
  if (start_ != Start::RestartFiles) control_.set_watchdog_time(time);  // else the restart files' (restart.cpp)
  // Restart files are written after begin_steps: their bins and step beginnings hold.
  if (integrator_.individual()) integrator_.begin_run(start_ == Start::RestartFiles);

  if (start_ == Start::RestartFiles) {
    control_.log().info("continuing from the restart files at step " + std::to_string(integrator_.step()) +
                        ", t = " + fmt(time));
  } else {
    forces_.decompose_at_next_update();  // decompose first
    compute_forces();
    write_statistics_if_due(true);
    const integrate::Timestep& steps = integrator_.timestep();
    write_outputs_due(steps.fixed() ? steps.fixed_step() : steps.max_step());
  }
  if (!integrator_.individual()) return;
  // Restart files written at TimeMax: every step ended there and none began, so the
  // limiter needs the pairs of that time's force computation, which the files do not hold.
  const bool limited = integrator_.timestep().limited();
  if (start_ == Start::RestartFiles && limited && log_step_end_) forces_.find_pairs(particles_);
  integrator_.begin_steps();  // the particles synchronised now begin their steps
  if (start_ != Start::RestartFiles) {
    control_.log().time_bins(time, integrator_.bin_counts(), integrator_.forces_per_bin());
  } else if (log_step_end_) {
    // The lines of the step that ended at TimeMax, as the run that never stopped logged them
    // (its restart set came before them): at TimeMax every particle was active.
    integrator_.mark_all_active();
    control_.log().timings(integrator_.step(), time, last_step_, integrator_.active_total(), forces_.forces_total(),
                           forces_.take_work_balance(), integrator_.log_bins(control_.log()));
    control_.log().cpu(integrator_.step(), time, timers_);
  }
  log_step_end_ = false;
}

// One kick-drift-kick step of every particle (Springel 2005 eq. 22-23), then the sources,
// the watchdog and the outputs on the synchronised state.
double Simulation::global_step() {
  const double t_now = integrator_.time(), t_next = integrator_.next_step_end();
  const double dt = t_next - t_now;
  control_.log().begin_step(integrator_.step(), t_now, dt);
  integrator_.open_global_step(t_next);
  compute_forces();
  integrator_.close_global_step(dt);
  integrator_.count_step();
  apply_sources(integrator_.step());
  integrator_.count_synchronisation();
  check_watchdog();
  write_statistics_if_due(integrator_.time() >= integrator_.timestep().time_max());
  write_outputs_due(dt);
  return dt;
}

// One step of individual time steps (src/run/hierarchy.cpp): every particle drifted to the
// next step end of any, stopping at the snapshots' and the sources' ticks on the way, which
// shorten no one's step unless a source wakes particles (the step then ends there, with no
// forces); the forces of the active particles, their closing kicks, the sources due then.
double Simulation::individual_step() {
  const double time_before = integrator_.time();
  const Ticks ti_next = integrator_.next_step_end_tick();
  for (;;) {
    const Ticks ti_out = integrator_.next_output_tick();
    const Ticks ti_source = integrator_.next_source_tick();
    const Ticks ti = std::min(ti_out, ti_source);
    if (ti >= ti_next) break;
    integrator_.stop_at(ti);
    const bool woken = ti_source == ti && apply_sources_now();
    if (ti_out == ti) {
      write_snapshot();
      control_.outputs().advance();
    }
    if (woken) {
      control_.log().begin_step(integrator_.step(), time_before, integrator_.time() - time_before);
      integrator_.end_step_without_forces();
      return integrator_.time() - time_before;
    }
  }
  const double dt = integrator_.step_end_time(ti_next) - time_before;
  control_.log().begin_step(integrator_.step(), time_before, dt);
  integrator_.drift_to_step_end(ti_next, time_before);
  compute_forces();  // marks the active particles and counts them per bin (mark_active)
  integrator_.close_steps();
  if (integrator_.sources_due_now()) apply_sources_now();
  else integrator_.forget_source_wakeups();
  return dt;
}

// After an individual step: at a full synchronisation the watchdog and the statistics;
// snapshots at the step end; the new steps; at TimeMax the restart set before the bins'
// lines (no step begins at TimeMax, so a run continued past it logs the bins it begins then;
// otherwise a set at the end of any step, docs/formats.md). Returns the bins' line.
std::string Simulation::after_individual_step(double dt, bool& wrote_at_time_max) {
  const double t_max = integrator_.timestep().time_max();
  integrator_.count_step();
  if (integrator_.all_active()) {
    integrator_.count_synchronisation();
    check_watchdog();
    write_statistics_if_due(integrator_.time() >= t_max);
  }
  write_outputs_due(dt);
  integrator_.begin_steps();
  if (integrator_.time() >= t_max) {
    log_step_end_ = true;
    last_step_ = dt;
    write_restart_files();
    log_step_end_ = false;
    wrote_at_time_max = true;
  }
  return integrator_.log_bins(control_.log());
}

Simulation::End Simulation::run() {
  begin_run();
  const double t_max = integrator_.timestep().time_max();
  control_.start_step_clock();
  bool wrote_at_time_max = false;  // individual steps: the set at TimeMax, in the step
  while (integrator_.time() < t_max) {
    const double step_wall_start = MPI_Wtime();
    double dt = 0;
    std::string bins;  // individual steps: the bins' line of timings.txt
    if (integrator_.individual()) {
      dt = individual_step();
      bins = after_individual_step(dt, wrote_at_time_max);
    } else {
      dt = global_step();
    }
    const long long forces_now =
        integrator_.individual() ? integrator_.active_total() : static_cast<long long>(total_particles_);
    const run::StepEnd end = control_.after_step({integrator_.step(), integrator_.time(), dt, t_max, forces_now,
                                                  forces_.forces_total(), bins, forces_.hydro_progress(),
                                                  step_wall_start, forces_.take_work_balance()});
    if (end != run::StepEnd::Continue) write_restart_files();
    if (end == run::StepEnd::StopAtTimeLimit) {
      control_.resubmit();  // Gadget-2's ResubmitOn: the restart files are in place
      return End::StoppedAtTimeLimit;
    }
  }
  if (integrator_.time() >= t_max) {
    // Gadget-2 too: a restart may go on past TimeMax (individual steps: written in the step)
    if (!wrote_at_time_max) write_restart_files();
    control_.reached_time_max(t_max, integrator_.step());
  }
  return End::ReachedTimeMax;
}

}  // namespace gcturb
