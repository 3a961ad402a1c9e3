// The time loop: Gadget-2's kick-drift-kick leapfrog (Springel 2005 section 5), the step
// choice, the sources (outflow, turbulence) after the closing kick, and the per-step logs,
// restart files and TimeLimitCPU (docs/architecture.md, "One step").
#include <algorithm>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "gravity/softening.hpp"
#include "run/run_helpers.hpp"
#include "run/simulation.hpp"
#include "sph/forces.hpp"

namespace gcturb {

using run_detail::fmt;
using run_detail::ScopedTimer;

void Simulation::kick(double dt) {
  ScopedTimer timer(timers_.kick);
  for (std::size_t i = 0; i < particles_.size(); ++i)
    frame_.kick(particles_.velocity[i], particles_.position[i],
                particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i], dt);
  // The energy the SPH forces of this kick take from the orbits (docs/physics.md, "Energy
  // budget"): each half kick integrates the rates of the forces it applies.
  energy_.sph_heating += forces_.hydro().heating_rate * dt;
  energy_.external_work += forces_.hydro().external_work_rate * dt;
  // Entropy formulation: A advances with the viscous dA/dt in the same half kicks.
  if constexpr (config::Eos::entropy_evolves)
    for (std::size_t i = 0, n = particles_.count_gas(); i < n; ++i)
      particles_.entropy[i] += particles_.entropy_rate[i] * dt;
}

void Simulation::drift(double dt) {
  ScopedTimer timer(timers_.drift);
  for (std::size_t i = 0; i < particles_.size(); ++i) particles_.position[i] += particles_.velocity[i] * dt;
  sph::wrap_into_box(particles_.position, forces_.hydro().box);  // periodic boxes only
}

// The step particle i asks for (Springel 2005 eq. 34, the Courant step, the potential's limit).
double Simulation::particle_timestep(std::size_t i, double extra_signal) const {
  const bool gas = particles_.type[i] == kGasType;
  double eps = forces_.softening(particles_.type[i]);
  const bool courant_only = gas && eps == 0;  // gas without self-gravity: the Courant step alone
  // ADAPTIVE_GRAVSOFT: the gas's softening is its spline support max(h, 2.8 SofteningGas)
  // (gravity/softening.hpp), Plummer-equivalent support / 2.8, as Gadget-2's timestep.c
  // with ADAPTIVE_GRAVSOFT_FORGAS.
  if constexpr (config::adaptive_gravsoft)
    if (gas)
      eps = gravity::adaptive_gas_support(particles_.smoothing_length[i], eps) / gravity::kSplineSupportPerPlummer;
  double dt = courant_only ? std::numeric_limits<double>::infinity()
                           : timestep_.acceleration_criterion(
                                 eps, norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i]));
  if (gas)  // Gadget-2's Courant criterion from the signal velocity
    dt = std::min(dt, sph::courant_timestep(forces_.hydro().parameters.courant_fac, particles_.smoothing_length[i],
                                            particles_.max_signal_velocity[i] + extra_signal));
  if constexpr (config::Potential::present)
    dt = std::min(dt, potential_.timestep(particles_.position[i], particles_.velocity[i]));
  return std::min(dt, timestep_.max_step());
}

void Simulation::check_min_step(double smallest, std::size_t limiting) const {
  double global = smallest;
  MPI_Allreduce(&smallest, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  if (global < timestep_.min_step() && smallest == global && limiting < particles_.size()) {
    const std::size_t i = limiting;
    const Vec3 x = particles_.position[i];
    const bool gas = particles_.type[i] == kGasType;
    throw Error("time step " + fmt(global) + " below MinSizeTimestep " + fmt(timestep_.min_step()) + " at t = " +
                fmt(time_) + ", asked for by particle ID " + std::to_string(particles_.id[i]) + " (" +
                kTypeNames[particles_.type[i]] + ") at (" + fmt(x.x) + ", " + fmt(x.y) + ", " + fmt(x.z) +
                ") with |a| = " + fmt(norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i])) +
                (gas ? ", h = " + fmt(particles_.smoothing_length[i]) + ", v_signal = " +
                           fmt(particles_.max_signal_velocity[i])
                     : std::string()));
  }
  if (global < timestep_.min_step()) {
    // Another rank holds the particle and throws; wait for its abort rather than go on.
    MPI_Barrier(comm_);
  }
}

// The smallest step any particle asks for: the global adaptive step.
double Simulation::adaptive_step() const {
  double local = timestep_.max_step();
  std::size_t limiting = particles_.size();
  for (std::size_t i = 0; i < particles_.size(); ++i)
    if (const double dt = particle_timestep(i); dt < local) { local = dt; limiting = i; }
  check_min_step(local, limiting);
  double global = local;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return global;
}

// Where the next step ends: the next fixed step, or the adaptive step shortened to end
// exactly on the next output time or TimeMax.
double Simulation::next_step_end() {
  if (timestep_.fixed()) return timestep_.fixed_time(fixed_index_ + 1);
  const double dt = adaptive_step();
  double target = timestep_.time_max();
  if (!control_.outputs().done()) target = std::min(target, control_.outputs().next_time());
  const double t_next = time_ + dt >= target * (1 - 1e-12) ? target : time_ + dt;
  return t_next <= time_ ? target : t_next;
}

// The domain first: it moves particles between ranks, and the active set is of the local
// particles after it (individual steps; with a global step every particle is active).
void Simulation::compute_forces() {
  forces_.update_domain(particles_, total_particles_);
  const run::ActiveSet active =
      timestep_.individual() ? mark_active() : run::ActiveSet::everyone(static_cast<long long>(total_particles_));
  forces_.compute(particles_, active, time_);
}

// One kick-drift-kick step of every particle to t_next (Springel 2005 eq. 22-23): the SPH
// inputs are predicted half a step ahead of the opening kick (hydro_stage.cpp).
void Simulation::global_step(double t_next) {
  const double dt = t_next - time_;
  kick(0.5 * dt);
  drift(dt);
  time_ = t_next;
  forces_.hydro().predict_dt = 0.5 * dt;
  forces_.hydro().step = dt;
  compute_forces();
  kick(0.5 * dt);
  forces_.sync_internal_energy(particles_);
}

// Global steps: the sources on the synchronised x and v after the closing kick, the outflow,
// then the turbulence driving, whose N_t cadence counts `count` (the step count). Individual
// steps: at their own times (src/run/sources.cpp).
void Simulation::apply_sources(long count) {
  if constexpr (config::Outflow::present) {
    // On the synchronised velocities after the kick.
    ScopedTimer timer(timers_.sources);
    apply_outflow();
  }
  if constexpr (config::Driver::present) {
    // Turbulence driving hook (thesis eq. 4.4): on the synchronised x and v, every N_t steps.
    ScopedTimer timer(timers_.sources);
    energy_.injected_turbulence += driver_.drive(particles_, count, time_, comm_, control_.log());
  }
}

std::string Simulation::log_bins() {
  const std::vector<long long> counts = bin_counts();
  if (all_active_) {
    control_.log().time_bins(time_, counts, forces_per_bin_);
    forces_per_bin_.fill(0);
  }
  return RunLog::bin_line(counts, active_total_, static_cast<long long>(total_particles_));
}

// The run control's outputs of the particles as they are now: with individual steps a
// snapshot shows them predicted to now (predicted_particles), and an output time is reached
// on the timeline.
ParticleStore Simulation::shown_particles() const {
  return timestep_.individual() ? predicted_particles() : particles_;
}

void Simulation::write_snapshot() { control_.write_snapshot(shown_particles(), time_); }

void Simulation::write_outputs_due(double dt) {
  std::function<bool(double)> reached;
  if (timestep_.individual())
    reached = [&](double t) { return timeline_.ticks_at_or_after(t) <= ti_current_; };
  control_.write_outputs_due(time_, dt, reached, [&] { return shown_particles(); });
}

void Simulation::write_statistics_if_due(bool force) {
  control_.write_statistics_if_due(force, particles_, time_, energy_);
}

void Simulation::check_watchdog() {
  control_.check_watchdog(particles_, energy_, driver_.last_kick_speed(), step_, time_);
}

Simulation::End Simulation::run() {
  control_.open_outputs(params_, start_ != Start::InitialConditions, what_runs());
  forces_.set_log(&control_.log());
  if (start_ != Start::RestartFiles) control_.set_watchdog_time(time_);  // else the restart files' (restart.cpp)
  if (timestep_.individual()) {
    // Restart files are written after begin_steps: their bins and step beginnings hold.
    ti_current_ = timeline_.ticks_at_or_after(time_);
    steps_begun_ = start_ == Start::RestartFiles;
  }

  if (start_ == Start::RestartFiles) {
    // The restart files hold the forces of the current positions: the loop goes straight on.
    control_.log().info("continuing from the restart files at step " + std::to_string(step_) + ", t = " + fmt(time_));
  } else {
    forces_.decompose_at_next_update();  // decompose first
    compute_forces();
    write_statistics_if_due(true);
    write_outputs_due(timestep_.fixed() ? timestep_.fixed_step() : timestep_.max_step());
  }
  if (timestep_.individual()) {
    // Restart files written at TimeMax: every step ended there and none began, so the
    // limiter needs the pairs of that time's force computation, which the files do not hold.
    if (start_ == Start::RestartFiles && timestep_.limited() && log_step_end_) forces_.find_pairs(particles_);
    begin_steps();  // the particles synchronised now begin their steps
    if (start_ != Start::RestartFiles) {
      control_.log().time_bins(time_, bin_counts(), forces_per_bin_);
    } else if (log_step_end_) {
      // The lines of the step that ended at TimeMax, as the run that never stopped logged them
      // (its restart set came before them): at TimeMax every particle was active.
      active_total_ = static_cast<long long>(total_particles_);
      all_active_ = true;
      control_.log().timings(step_, time_, last_step_, active_total_, forces_.forces_total(), 1.0, log_bins());
      control_.log().cpu(step_, time_, timers_);
    }
    log_step_end_ = false;
  }

  const double t_max = timestep_.time_max();
  control_.start_step_clock();
  bool wrote_at_time_max = false;  // individual steps: the set at TimeMax, in the step
  while (time_ < t_max) {
    const double step_wall_start = MPI_Wtime();
    double dt = 0;
    std::string bins;  // individual steps: the bins' line of timings.txt
    if (timestep_.individual()) {
      dt = hierarchical_step();
      ++step_;
      // Statistics at the full synchronisations (every MaxSizeTimestep at least, and TimeMax);
      // snapshots and sources at their own times (hierarchical_step, write_outputs_due).
      if (all_active_) {
        ++fixed_index_;
        check_watchdog();
        write_statistics_if_due(time_ >= t_max);
      }
      write_outputs_due(dt);
      begin_steps();
      if (time_ >= t_max) {
        // At TimeMax the restart set comes before the bins' lines: no step begins at TimeMax,
        // so a run continued past it logs the bins it begins then (Gadget-2's rule is the
        // same as ours otherwise: a set at the end of any step, docs/formats.md).
        log_step_end_ = true;
        last_step_ = dt;
        write_restart_files();
        log_step_end_ = false;
        wrote_at_time_max = true;
      }
      bins = log_bins();
    } else {
      const double t_next = next_step_end();
      dt = t_next - time_;
      control_.log().begin_step(step_, time_, dt);
      global_step(t_next);
      ++step_;
      apply_sources(step_);
      ++fixed_index_;
      check_watchdog();
      write_statistics_if_due(time_ >= t_max);
      write_outputs_due(dt);
    }
    const run::StepEnd end = control_.after_step(
        {step_, time_, dt, t_max, timestep_.individual() ? active_total_ : static_cast<long long>(total_particles_),
         forces_.forces_total(), bins, forces_.hydro_progress(), step_wall_start});
    if (end != run::StepEnd::Continue) write_restart_files();
    if (end == run::StepEnd::StopAtTimeLimit) {
      control_.resubmit();
      return End::StoppedAtTimeLimit;
    }
  }
  if (time_ >= t_max) {
    // Gadget-2 too: a restart may go on past TimeMax (individual steps: written in the step)
    if (!wrote_at_time_max) write_restart_files();
    control_.reached_time_max(t_max, step_);
  }
  return End::ReachedTimeMax;
}

}  // namespace gcturb
