// Run control: what a run writes and when it stops, apart from its physics. The logs
// (info.txt, energy.txt, timings.txt, cpu.txt), the snapshots at their times and the
// statistics cadence (src/run/outputs.cpp), the restart sets (src/run/restart.cpp), the
// watchdog after each step (src/run/watchdog.hpp), TimeLimitCPU and the periodic restart
// timer (src/run/run_control.cpp). Simulation hands it the particles and the state of the
// other parts where an output needs them.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>

#include "config.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "core/units.hpp"
#include "domain/decomposition.hpp"
#include "integrate/output_schedule.hpp"
#include "io/output_lock.hpp"
#include "io/snapshot.hpp"
#include "run/restart.hpp"
#include "run/watchdog.hpp"

namespace gcturb::run {

// What the modules put in and took out, cumulative over the run and all ranks (energy.txt's
// columns; docs/physics.md, "Energy budget"): the sources' energy, and the SPH heating and
// the work against P_ext that the kicks integrate.
struct EnergyLedger {
  double injected_outflow = 0, injected_turbulence = 0;
  double sph_heating = 0, external_work = 0;
};

// Everything a restart set holds besides what RunControl keeps itself.
struct RestartRecords {
  const ParticleStore& particles;
  const RunState& state;
  std::uint64_t total_particles;
  const config::Driver& driver;
  const config::Outflow& outflow;
  const domain::Decomposition& decomposition;
};

// What the end of a step asks of the run: go on, write a restart set (CpuTimeBetRestartFile)
// and go on, or write one and stop (85% of TimeLimitCPU).
enum class StepEnd { Continue, WriteRestart, StopAtTimeLimit };

// The numbers of a step's lines in timings.txt, cpu.txt and the progress line.
struct StepReport {
  long step;
  double time, dt, time_max;
  long long forces_this_step, forces_total;
  std::string bins;            // individual steps: the bins' line of timings.txt
  std::string progress_extra;  // the progress line's SPH numbers
  double wall_at_step_start;
  std::array<double, 2> work_balance;  // max over ranks / mean: gravity interactions, SPH pairs
};

class RunControl {
 public:
  // Reads the output keys (TimeBetStatistics, the snapshot schedule); throws on a bad value.
  RunControl(const params::ParameterSet& params, const Units& units, const config::Potential& potential,
             const config::Frame& frame, const config::ExternalPressure& external_pressure, StepTimers& timers,
             MPI_Comm comm);

  // Creates OutputDir (and holds its lock), writes the used values, opens the logs (appending
  // when `continuing`) and writes the notes of the start and the lines that say what runs.
  void open_outputs(const params::ParameterSet& params, bool continuing, const std::vector<std::string>& what_runs);
  RunLog& log() { return *log_; }

  // energy.txt's line of the particles at `time`.
  EnergyBudget energy_budget(const ParticleStore& particles, double time, const EnergyLedger& ledger) const;
  // A snapshot of `particles` at `time`, with the velocities and u that `predicted` gives
  // where it is set (io::write_snapshot).
  void write_snapshot(const ParticleStore& particles, const io::PredictedValues& predicted, double time);
  // Every snapshot whose time has been reached. `reached(t)`: individual steps compare on the
  // timeline; null: with fixed or adaptive steps, times within 1e-9 dt of `time` are reached,
  // and an output time between two fixed steps is written at the first step after it.
  void write_outputs_due(double time, double dt, const std::function<bool(double)>& reached,
                         const ParticleStore& particles, const io::PredictedValues& predicted);
  void write_statistics_if_due(bool force, const ParticleStore& particles, double time, const EnergyLedger& ledger);
  integrate::OutputSchedule& outputs() { return outputs_; }
  const integrate::OutputSchedule& outputs() const { return outputs_; }

  // The watchdog on the synchronised state after step `step`, over the time since its last check.
  void check_watchdog(const ParticleStore& particles, const EnergyLedger& ledger, double last_kick_speed, long step,
                      double time);
  void set_watchdog_time(double time) { watchdog_time_ = time; }

  // The step's lines of timings.txt, cpu.txt and the progress line, then TimeLimitCPU and the
  // restart timer: what the run does next.
  void start_step_clock();  // before the first step: the progress line's clock
  StepEnd after_step(const StepReport& r);
  void resubmit();  // ResubmitOn: the job script that follows this job
  void reached_time_max(double time_max, long step);

  // Restart sets: every rank its file of a new set (io/restart_set.hpp).
  void write_restart_set(const RestartRecords& r);
  void save(RunState& s) const;  // the outputs' and the timers' part of the RunState
  void restore(const RunState& s, double time);
  void load_log_lengths(io::RestartReader& r);  // run.logs: the logs are cut back to them
  // watchdog.*: the baseline and the time of its last check (a file of format version 2 has
  // none: the check begins afresh at `time`, with a note).
  void load_watchdog(io::RestartReader& r, double time, std::vector<std::string>& notes);
  // After a start from a snapshot at `time` numbered `number`: the next number, the outputs
  // already passed.
  void begin_after_snapshot(int number, double time);
  // The statistics lines counted as if a TimeBetStatistics changed on restart had been used
  // from TimeBegin.
  void recount_statistics(double time);
  void move_aside_later_snapshots();  // rank 0 renames the snapshots this run writes again
  void set_restart_set(std::uint64_t set) { restart_set_ = set; }
  void add_start_notes(const std::vector<std::string>& notes, bool in_front = false);
  std::array<double, kNumTypes>& mass_table() { return mass_table_; }

 private:
  // statistics_count_ past every statistics time up to `time` (TimeBegin + k TimeBetStatistics).
  void count_statistics_to(double time);
  const params::ParameterSet& params_;
  const Units& units_;
  const config::Potential& potential_;
  const config::Frame& frame_;
  StepTimers& timers_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  std::unique_ptr<RunLog> log_;
  io::OutputDirLock output_lock_;  // rank 0: held from the start of run() to the end
  std::vector<std::string> start_notes_;  // from from_restart()/from_snapshot(), for info.txt
  // Start flag 1: rank 0's log files and their lengths when the restart set was written.
  std::vector<std::pair<std::string, std::int64_t>> log_lengths_;

  integrate::OutputSchedule outputs_;
  std::array<double, kNumTypes> mass_table_{};  // the ICs' MassTable, kept for the snapshots
  int snapshot_number_ = 0;
  double time_begin_ = 0;  // TimeBegin: the statistics count from it
  double statistics_every_ = 0;
  std::int64_t statistics_count_ = 0;

  Watchdog watchdog_;
  double watchdog_time_ = 0;  // the time of its last check

  double wall_start_ = 0;
  double wall_earlier_jobs_ = 0;   // wall seconds of the jobs before a restart (cpu.txt totals)
  double elapsed_at_last_restart_ = 0;  // rank 0's wall seconds into this job at the last restart files
  double time_limit_cpu_ = 0, cpu_time_between_restarts_ = 0;  // TimeLimitCPU, CpuTimeBetRestartFile
  double wall_last_progress_ = 0, wall_recent_ = 0;  // the progress line's clock
  std::uint64_t restart_set_ = 0;         // the restart set this run began from or last wrote (0: none)
};

}  // namespace gcturb::run
