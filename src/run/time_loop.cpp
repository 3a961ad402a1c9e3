// The time loop: Gadget-2's kick-drift-kick leapfrog (Springel 2005 section 5), the step
// choice, the sources (outflow, turbulence) after the closing kick, and the per-step logs,
// restart files and TimeLimitCPU (docs/architecture.md, "One step").
#include <algorithm>
#include <cstdlib>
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
  sph_heating_ += forces_.hydro().heating_rate * dt;
  external_work_ += forces_.hydro().external_work_rate * dt;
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
  if (!outputs_.done()) target = std::min(target, outputs_.next_time());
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
    injected_turbulence_ += driver_.drive(particles_, count, time_, comm_, *log_);
  }
}

std::string Simulation::log_bins() {
  const std::vector<long long> counts = bin_counts();
  if (all_active_) {
    log_->time_bins(time_, counts, forces_per_bin_);
    forces_per_bin_.fill(0);
  }
  return RunLog::bin_line(counts, active_total_, static_cast<long long>(total_particles_));
}

// The watchdog (src/run/watchdog.hpp) on the synchronised state, before the outputs of the
// step: with individual steps at the full synchronisations, over the time since the last.
void Simulation::check_watchdog() {
  watchdog_.check(particles_,
                  {injected_turbulence_, injected_outflow_, sph_heating_, external_work_, driver_.last_kick_speed()},
                  step_, time_, time_ - watchdog_time_, comm_, log_.get());
  watchdog_time_ = time_;
}

Simulation::End Simulation::run() {
  wall_start_ = MPI_Wtime();
  open_outputs();
  if (start_ != Start::RestartFiles) watchdog_time_ = time_;  // else the restart files' (restart.cpp)
  if (timestep_.individual()) {
    // Restart files are written after begin_steps: their bins and step beginnings hold.
    ti_current_ = timeline_.ticks_at_or_after(time_);
    steps_begun_ = start_ == Start::RestartFiles;
  }

  if (start_ == Start::RestartFiles) {
    // The restart files hold the forces of the current positions: the loop goes straight on.
    log_->info("continuing from the restart files at step " + std::to_string(step_) + ", t = " + fmt(time_));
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
      log_->time_bins(time_, bin_counts(), forces_per_bin_);
    } else if (log_step_end_) {
      // The lines of the step that ended at TimeMax, as the run that never stopped logged them
      // (its restart set came before them): at TimeMax every particle was active.
      active_total_ = static_cast<long long>(total_particles_);
      all_active_ = true;
      log_->timings(step_, time_, last_step_, active_total_, forces_.forces_total(), 1.0, log_bins());
      log_->cpu(step_, time_, timers_);
    }
    log_step_end_ = false;
  }

  const double t_max = timestep_.time_max();
  const double time_limit = params_.real("TimeLimitCPU");
  double wall_last = MPI_Wtime(), wall_recent = 0;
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
      log_->begin_step(step_, time_, dt);
      global_step(t_next);
      ++step_;
      apply_sources(step_);
      ++fixed_index_;
      check_watchdog();
      write_statistics_if_due(time_ >= t_max);
      write_outputs_due(dt);
    }
    const double now = MPI_Wtime();
    timers_.total = wall_earlier_jobs_ + (now - wall_start_);
    const double wall_step = now - step_wall_start;
    wall_recent = step_ == 1 ? wall_step : 0.9 * wall_recent + 0.1 * wall_step;
    log_->timings(step_, time_, dt, timestep_.individual() ? active_total_ : static_cast<long long>(total_particles_),
                  forces_.forces_total(), 1.0, bins);
    log_->cpu(step_, time_, timers_);
    if (now - wall_last > 1.0 || time_ >= t_max || step_ <= 1) {
      log_->progress(step_, time_, dt, wall_recent, (t_max - time_) / dt * wall_recent, forces_.hydro_progress());
      wall_last = now;
    }
    // TimeLimitCPU: Gadget-2 stops at 85% of it so that restart files can still be written.
    double elapsed = now - wall_start_;
    MPI_Bcast(&elapsed, 1, MPI_DOUBLE, 0, comm_);
    if (elapsed > 0.85 * time_limit && time_ < t_max) {
      log_->info("stopping at t = " + fmt(time_) + ": 85% of TimeLimitCPU (" + fmt(time_limit) +
                 " s) used; continue with start flag 1");
      write_restart_files();
      // Gadget-2's ResubmitOn: the restart files are in place, so the job may follow itself.
      if (params_.integer("ResubmitOn") != 0 && rank_ == 0) {
        log_->info("ResubmitOn: running " + params_.string("ResubmitCommand"));
        if (std::system(params_.string("ResubmitCommand").c_str()) != 0)
          log_->info("warning: ResubmitCommand did not exit with status 0");
      }
      return End::StoppedAtTimeLimit;
    }
    if (time_ < t_max && elapsed - elapsed_at_last_restart_ >= params_.real("CpuTimeBetRestartFile")) {
      write_restart_files();
      elapsed_at_last_restart_ = elapsed;
    }
  }
  if (time_ >= t_max) {
    // Gadget-2 too: a restart may go on past TimeMax (individual steps: written in the step)
    if (!wrote_at_time_max) write_restart_files();
    log_->info("reached TimeMax " + fmt(t_max) + " after " + std::to_string(step_) + " steps in " +
               format_duration(MPI_Wtime() - wall_start_));
  }
  return End::ReachedTimeMax;
}

}  // namespace gcturb
