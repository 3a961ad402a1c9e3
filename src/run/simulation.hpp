// One run: the parameter set, the particle store, the modules of this build and the time
// loop (design.md, "One step, as data flows"). main() builds it and calls run().
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <mpi.h>

#include "config.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "core/units.hpp"
#include "domain/decomposition.hpp"
#include "gravity/tree_gravity.hpp"
#include "integrate/output_schedule.hpp"
#include "integrate/timestep.hpp"
#include "run/restart.hpp"

namespace gcturb {

class Simulation {
 public:
  // How the run begins: start flag 0, 1 or 2 (src/run/restart.hpp).
  enum class Start { InitialConditions, RestartFiles, Snapshot };
  // Checks everything and reads the ICs; writes nothing yet (a bad IC leaves OutputDir alone).
  // With another Start the particles are left empty for from_restart()/from_snapshot().
  Simulation(params::ParameterSet params, MPI_Comm comm, Start start = Start::InitialConditions);
  // Start flag 1: the run continued from OutputDir/RestartFile.<rank> (src/run/restart.cpp).
  static std::unique_ptr<Simulation> from_restart(params::ParameterSet params, MPI_Comm comm);
  // Start flag 2: from snapshot `number` in OutputDir (-1: the last one written).
  static std::unique_ptr<Simulation> from_snapshot(params::ParameterSet params, MPI_Comm comm, int number);
  // Creates OutputDir, writes the used-values file and the logs, and runs to TimeMax.
  void run();

 private:
  void decompose();
  void update_domain();
  void compute_forces();
  void kick(double dt);
  void drift(double dt);
  double adaptive_step() const;
  EnergyBudget energy_budget() const;
  void write_snapshot();
  void write_outputs_due(double dt);
  void write_statistics_if_due(bool force);
  // Restart files (src/run/restart.cpp): every rank its OutputDir/RestartFile.<rank>.
  void write_restart_files();
  RunState run_state() const;
  void move_aside_later_snapshots();
  void restore(const RunState& s);

  params::ParameterSet params_;
  Units units_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  config::Potential potential_;
  config::Frame frame_;
  config::Outflow outflow_;
  config::Driver driver_;
  integrate::Timestep timestep_;
  integrate::OutputSchedule outputs_;
  std::unique_ptr<RunLog> log_;

  ParticleStore particles_;
  domain::Decomposition decomposition_;
  std::uint64_t total_particles_ = 0;
  std::array<double, kNumTypes> mass_table_{};  // the ICs' MassTable, kept for the snapshots
  std::array<double, kNumTypes> softening_{};  // Plummer-equivalent, per type
  std::vector<double> spline_support_;          // per particle: 2.8 x softening
  bool tree_gravity_ = true;                    // GravitySolver tree (else direct summation)
  gravity::TreeGravityOptions tree_options_{};
  bool have_old_acceleration_ = false;          // false until the first force computation

  Start start_ = Start::InitialConditions;
  double time_ = 0;
  long step_ = 0;
  std::int64_t fixed_index_ = 0;   // fixed steps: time_ = TimeBegin + fixed_index_ * dt
  int snapshot_number_ = 0;
  double statistics_every_ = 0;
  std::int64_t statistics_count_ = 0;
  long long forces_since_decomposition_ = 0, forces_total_ = 0;
  double domain_update_frequency_ = 0;
  StepTimers timers_;
  double wall_start_ = 0;
  double wall_earlier_jobs_ = 0;   // wall seconds of the jobs before a restart (cpu.txt totals)
  double elapsed_at_last_restart_ = 0;  // rank 0's wall seconds into this job at the last restart files
  double injected_outflow_ = 0;  // cumulative, all ranks
  std::vector<std::string> start_notes_;  // from from_restart()/from_snapshot(), for info.txt
};

}  // namespace gcturb
