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
#include "run/force_pipeline.hpp"
#include "run/integrator.hpp"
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
  // The time loop (src/run/time_loop.cpp): run()'s stages.
  void begin_run();        // the logs; the first forces and outputs, or the restart's state; the first bins
  double global_step();    // one kick-drift-kick step of every particle, the sources; returns its length
  double individual_step();  // to the next step end of any particle; returns the system step
  // The watchdog, statistics, outputs and new steps after one; returns the bins' line.
  std::string after_individual_step(double dt, bool& wrote_at_time_max);
  // The sources (src/run/sources.cpp): after a global step's closing kick, the outflow and the
  // driving whose N_t cadence counts `count`; with individual steps their action at their own
  // tick on the velocities of now (true: a particle was woken).
  void apply_sources(long count);
  bool apply_sources_now();
  void apply_outflow();  // thesis eq. 4.7 on the store's velocities; its energy, all ranks, counted
  // Outputs (run control, src/run/outputs.cpp) of the particles as they are now.
  io::PredictedValues shown_values() const;  // what a snapshot shows now where it is not the store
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
  StepTimers timers_;      // cpu.txt: every part adds its wall time
  run::ForcePipeline forces_;
  run::RunControl control_;
  ParticleStore particles_;
  std::uint64_t total_particles_ = 0;
  // Cumulative, all ranks: the sources' energy, and the SPH heating and the work against
  // P_ext integrated by the kicks that apply the forces they come from.
  run::EnergyLedger energy_;
  run::Integrator integrator_;

  // Individual steps: the restart set at TimeMax is written before the bins' lines of the step
  // that ended there; a continuation from it logs them (RunState::log_step_end) with that
  // step's length.
  bool log_step_end_ = false;
  double last_step_ = 0;
  Start start_ = Start::InitialConditions;
};

}  // namespace gcturb
