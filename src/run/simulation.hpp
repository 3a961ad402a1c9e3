// One run: the parameter set, the particle store, the modules of this build and the time
// loop (docs/architecture.md says which file does what). main() builds it and calls run().
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <mpi.h>

#include "config.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"

namespace gcturb::io {
struct IcInfo;
}
#include "core/units.hpp"
#include "integrate/timeline.hpp"
#include "integrate/timestep.hpp"
#include "run/force_pipeline.hpp"
#include "run/restart.hpp"
#include "run/run_control.hpp"

namespace gcturb {

class Simulation {
 public:
  // How the run begins: start flag 0, 1 or 2 (src/run/restart.hpp).
  enum class Start { InitialConditions, RestartFiles, Snapshot };
  // Checks everything and reads the ICs; writes nothing yet (a bad IC leaves OutputDir alone).
  // With another Start the particles are left empty for from_restart()/from_snapshot().
  Simulation(params::ParameterSet params, MPI_Comm comm, Start start = Start::InitialConditions);
  // Start flag 1: the run continued from the newest complete restart set (src/run/restart.cpp).
  static std::unique_ptr<Simulation> from_restart(params::ParameterSet params, MPI_Comm comm);
  // Start flag 2: from snapshot `number` in OutputDir (-1: the last one written).
  static std::unique_ptr<Simulation> from_snapshot(params::ParameterSet params, MPI_Comm comm, int number);
  // How run() ended: at TimeMax, or at 85% of TimeLimitCPU with restart files written (main
  // gives the second its own exit status, so a job script can tell the two apart).
  enum class End { ReachedTimeMax, StoppedAtTimeLimit };
  // Creates OutputDir, writes the used-values file and the logs, and runs to TimeMax.
  End run();

 private:
  void check_ic_units(const io::IcInfo& ic);  // the ICs' /Units against the parameter file's
  void check_output_names() const;             // file names below OutputDir have their directory
  void check_neighbour_number(const std::string& gas_from) const;  // DesNumNgb against the gas
  std::vector<std::string> what_runs() const;  // info.txt's lines of the rank count, the steps, the gravity
  // The forces of now (run/force_pipeline.hpp): the domain, then the active set, then the
  // force stages.
  void compute_forces();
  // The time loop (src/run/time_loop.cpp).
  double next_step_end();
  void global_step(double t_next);
  void apply_sources(long count);
  void kick(double dt);
  void drift(double dt);
  double adaptive_step() const;
  // The step particle i asks for: the acceleration criterion, the Courant step, the
  // potential's limit (at most MaxSizeTimestep). extra_signal: a signal speed to add to its
  // last one (a source's kick since its force computation).
  double particle_timestep(std::size_t i, double extra_signal = 0) const;
  // Throws on the rank that holds the particle asking for less than MinSizeTimestep (the
  // others wait for its abort); `smallest` is this rank's smallest step, of particle `limiting`.
  void check_min_step(double smallest, std::size_t limiting) const;
  // Individual time steps (src/run/hierarchy.cpp).
  double hierarchical_step();  // to the next step end of any particle; returns the system step
  void begin_steps();          // new bins and opening half kicks of the particles whose step ended
  void half_kick(std::size_t i, double half, std::size_t n_gas, double& heating, double& work);
  run::ActiveSet mark_active();  // active_ and the SPH prediction of this force computation
  bool step_ended(std::size_t i) const;
  double mid_step_time(std::size_t i) const;  // the time between particle i's half kicks
  Vec3 predicted_velocity(std::size_t i) const;  // from its mid-step to now (its v if its step ended)
  // Durier & Dalla Vecchia's wake-up of particle i, inside its step: its step is closed now
  // and it begins one in the bin from `wanted` that the present tick allows; returns that bin.
  int wake_up(std::size_t i, int wanted, integrate::Timeline::Ticks next_sync, double& heating, double& work);
  // The sources at their own ticks (src/run/sources.cpp): the first tick after now at which
  // one acts, whether one acts now, and their action now (true: a particle was woken).
  integrate::Timeline::Ticks next_source_tick() const;
  bool sources_due_now() const;
  bool outflow_due_now() const;  // a tick of SourceTimestep (with the outflow: source_ticks_ > 0)
  bool apply_sources_now();
  void apply_outflow();  // thesis eq. 4.7 on the store's velocities; its energy, all ranks, counted
  // Saitoh & Makino's limiter (src/run/timestep_limiter.cpp): raises `bin` of the gas that
  // `begins` a step now to 2 below its neighbours' largest, wakes (closing kick, begins = 1)
  // the inactive gas whose bin is more than 2 below a neighbour's that begins now.
  void limit_bins(std::vector<std::uint8_t>& bin, std::vector<std::uint8_t>& begins,
                  integrate::Timeline::Ticks next_sync, double& heating, double& work);
  bool limiter_has_pairs() const;  // the pairs of this step's force computation are at hand
  // Individual steps: the bins' line of timings.txt for the bins just begun, and at a full
  // synchronisation the timebins.txt line (src/run/time_loop.cpp).
  std::string log_bins();
  std::vector<long long> bin_counts() const;  // particles in each bin 0 .. kMaxBin, all ranks
  // Outputs (run control, src/run/outputs.cpp) of the particles as they are now.
  ParticleStore predicted_particles() const;  // individual steps: v and A predicted to now
  ParticleStore shown_particles() const;      // what a snapshot shows now
  void write_snapshot();
  void write_outputs_due(double dt);
  void write_statistics_if_due(bool force);
  void check_watchdog();
  // Restart files (src/run/restart.cpp): every rank its file of a new set (io/restart_set.hpp).
  void write_restart_files();
  RunState run_state() const;
  void restore(const RunState& s);

  params::ParameterSet params_;
  Units units_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  config::Potential potential_;
  config::Frame frame_;
  config::Outflow outflow_;
  config::Driver driver_;  // turbulence driving (DRIVING=1)
  integrate::Timestep timestep_;
  StepTimers timers_;  // cpu.txt: every part adds its wall time
  run::ForcePipeline forces_;
  run::RunControl control_;

  ParticleStore particles_;
  std::uint64_t total_particles_ = 0;

  // Individual time steps: the timeline, its current tick, and per local particle whether it
  // is active at this force computation (ending its step now); all_active_: every particle
  // of every rank is (a full synchronisation: sources, statistics and outputs happen then).
  integrate::Timeline timeline_;
  integrate::Timeline::Ticks ti_current_ = 0;
  bool steps_begun_ = false;  // false until the first bins are set
  std::vector<std::uint8_t> active_;
  bool all_active_ = true;
  long long active_total_ = 0;
  // Sources at their own ticks: SourceTimestep in ticks (the outflow's interval), and per local
  // particle whether a source of this tick woke it, for the bins begun at this tick;
  // ended_without_forces_: the step was cut short at a source's tick to wake particles, and no
  // forces were computed.
  integrate::Timeline::Ticks source_ticks_ = 0;
  std::vector<std::uint8_t> source_woken_;
  bool ended_without_forces_ = false;
  // The force evaluations of each bin since the last timebins.txt line, all ranks.
  std::array<long long, integrate::Timeline::kMaxBin + 1> forces_per_bin_{};
  // The restart set at TimeMax is written before the bins' lines of the step that ended there;
  // a continuation from it logs them (RunState::log_step_end) with that step's length.
  bool log_step_end_ = false;
  double last_step_ = 0;

  Start start_ = Start::InitialConditions;
  double time_ = 0;
  long step_ = 0;
  // fixed steps: time_ = TimeBegin + fixed_index_ * dt; individual steps: the number of full
  // synchronisations
  std::int64_t fixed_index_ = 0;
  // Cumulative, all ranks: the sources' energy, and the SPH heating and the work against
  // P_ext integrated by the kicks that apply the forces they come from.
  run::EnergyLedger energy_;
};

}  // namespace gcturb
