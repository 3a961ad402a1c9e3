// Run control (run_control.hpp): the logs, the watchdog after each step, TimeLimitCPU (Gadget-2
// stops at 85% of it so that restart files can still be written), the periodic restart
// timer and ResubmitOn. The outputs are in outputs.cpp, the restart sets in restart.cpp.
#include "run/run_control.hpp"

#include <cstdlib>
#include <filesystem>

#include "core/error.hpp"
#include "run/run_helpers.hpp"

namespace gcturb::run {

using run_detail::fmt;

RunControl::RunControl(const params::ParameterSet& params, const Units& units, const config::Potential& potential,
                       const config::Frame& frame, const config::ExternalPressure& external_pressure,
                       StepTimers& timers, MPI_Comm comm)
    : params_(params),
      units_(units),
      potential_(potential),
      frame_(frame),
      timers_(timers),
      comm_(comm),
      outputs_(integrate::OutputSchedule::from_params(params)),
      watchdog_(params, potential, frame, external_pressure) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  time_begin_ = params.real("TimeBegin");
  time_limit_cpu_ = params.real("TimeLimitCPU");
  cpu_time_between_restarts_ = params.real("CpuTimeBetRestartFile");
  statistics_every_ = params.real("TimeBetStatistics");
  if (statistics_every_ < 0)
    throw Error(params.where("TimeBetStatistics") + ": TimeBetStatistics: must not be negative");
}

void RunControl::add_start_notes(const std::vector<std::string>& notes, bool in_front) {
  start_notes_.insert(in_front ? start_notes_.begin() : start_notes_.end(), notes.begin(), notes.end());
}

// Creates OutputDir, writes the used-values file, opens the logs and says what runs.
void RunControl::open_outputs(const params::ParameterSet& params, bool continuing,
                              const std::vector<std::string>& what_runs) {
  wall_start_ = MPI_Wtime();
  const std::filesystem::path out = params.string("OutputDir");
  if (rank_ == 0) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec || !std::filesystem::is_directory(out))
      throw Error(params.where("OutputDir") + ": OutputDir: cannot create directory '" + out.string() +
                  "': " + (ec ? ec.message() : "a file of that name exists"));
    output_lock_ = io::OutputDirLock(out.string());
    params.write_used_values((out / "parameters-usedvalues").string());
  }
  MPI_Barrier(comm_);
  log_ = std::make_unique<RunLog>(params, rank_, ranks_, continuing, log_lengths_);
  log_->info(std::string("gcturb ") + config::version + ", " + config::build_flags);
  for (const std::string& note : start_notes_) log_->info(note);
  for (const std::string& line : what_runs) log_->info(line);
}

// The watchdog (src/run/watchdog.hpp) on the synchronised state, before the outputs of the
// step: with individual steps at the full synchronisations, over the time since the last.
void RunControl::check_watchdog(const ParticleStore& particles, const EnergyLedger& ledger, double last_kick_speed,
                                long step, double time) {
  watchdog_.check(particles,
                  {ledger.injected_turbulence, ledger.injected_outflow, ledger.sph_heating, ledger.external_work,
                   last_kick_speed},
                  step, time, time - watchdog_time_, comm_, log_.get());
  watchdog_time_ = time;
}

void RunControl::start_step_clock() {
  wall_last_progress_ = MPI_Wtime();
  wall_recent_ = 0;
}

StepEnd RunControl::after_step(const StepReport& r) {
  CommPhaseScope::step_end();
  const double now = MPI_Wtime();
  timers_.total = wall_earlier_jobs_ + (now - wall_start_);
  const double wall_step = now - r.wall_at_step_start;
  wall_recent_ = r.step == 1 ? wall_step : 0.9 * wall_recent_ + 0.1 * wall_step;
  log_->timings(r.step, r.time, r.dt, r.forces_this_step, r.forces_total, r.work_balance, r.bins);
  log_->cpu(r.step, r.time, timers_);
  if (now - wall_last_progress_ > 1.0 || r.time >= r.time_max || r.step <= 1) {
    log_->progress(r.step, r.time, r.dt, wall_recent_, (r.time_max - r.time) / r.dt * wall_recent_,
                   r.progress_extra);
    wall_last_progress_ = now;
  }
  // TimeLimitCPU: Gadget-2 stops at 85% of it so that restart files can still be written.
  double elapsed = now - wall_start_;
  MPI_Bcast(&elapsed, 1, MPI_DOUBLE, 0, comm_);
  if (elapsed > 0.85 * time_limit_cpu_ && r.time < r.time_max) {
    log_->info("stopping at t = " + fmt(r.time) + ": 85% of TimeLimitCPU (" + fmt(time_limit_cpu_) +
               " s) used; continue with start flag 1");
    return StepEnd::StopAtTimeLimit;
  }
  if (r.time < r.time_max && elapsed - elapsed_at_last_restart_ >= cpu_time_between_restarts_) {
    elapsed_at_last_restart_ = elapsed;
    return StepEnd::WriteRestart;
  }
  return StepEnd::Continue;
}

// Gadget-2's ResubmitOn: the restart files are in place, so the job may follow itself.
void RunControl::resubmit() {
  if (params_.integer("ResubmitOn") != 0 && rank_ == 0) {
    log_->info("ResubmitOn: running " + params_.string("ResubmitCommand"));
    if (std::system(params_.string("ResubmitCommand").c_str()) != 0)
      log_->info("warning: ResubmitCommand did not exit with status 0");
  }
}

void RunControl::reached_time_max(double time_max, long step) {
  log_->info("reached TimeMax " + fmt(time_max) + " after " + std::to_string(step) + " steps in " +
             format_duration(MPI_Wtime() - wall_start_));
}

}  // namespace gcturb::run
