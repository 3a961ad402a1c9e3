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
#include "gravity/treepm.hpp"
#include "integrate/output_schedule.hpp"
#include "integrate/timestep.hpp"

namespace gcturb {

class Simulation {
 public:
  // Checks everything and reads the ICs; writes nothing yet (a bad IC leaves OutputDir alone).
  Simulation(params::ParameterSet params, MPI_Comm comm);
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

  params::ParameterSet params_;
  Units units_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  config::Potential potential_;
  config::Frame frame_;
  config::Outflow outflow_;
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
  std::unique_ptr<gravity::PmLongRange> pm_;    // TreePM mesh (builds with PMGRID > 0), else null
  bool have_old_acceleration_ = false;          // false until the first force computation

  double time_ = 0;
  long step_ = 0;
  int snapshot_number_ = 0;
  double statistics_every_ = 0;
  std::int64_t statistics_count_ = 0;
  long long forces_since_decomposition_ = 0, forces_total_ = 0;
  double domain_update_frequency_ = 0;
  StepTimers timers_;
  double wall_start_ = 0;
  double injected_outflow_ = 0;  // cumulative, all ranks
};

}  // namespace gcturb
