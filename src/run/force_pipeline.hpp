// The forces of one step (Springel 2005 sections 3-5) as named stages: the domain (the
// decomposition and the gravitational softenings), SPH, self-gravity and the external
// potential. Each stage that computes forces takes the one description of the particles that
// compute them now (ActiveSet); compute() calls them in order. The domain update comes
// first and apart: it moves particles between ranks, so the active set of a force
// computation can only be marked after it (docs/architecture.md, "One step").
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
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
#include "run/restart.hpp"
#include "sph/gas_set.hpp"
#include "sph/ghosts.hpp"
#include "sph/neighbours.hpp"
#include "sph/sph_parameters.hpp"

namespace gcturb::run {

// The particles that compute forces at this force computation: per local particle a flag
// (empty when every particle of every rank does), whether all do, and how many do on all
// ranks (Gadget-2's force evaluations). The inactive keep the forces of their last one.
struct ActiveSet {
  std::span<const std::uint8_t> flags;
  bool all = true;
  long long total = 0;
  static ActiveSet everyone(long long total) { return {{}, true, total}; }
  bool active(std::size_t i) const { return all || flags[i] != 0; }
  // The flags of the first n particles (the gas), empty when every particle is active.
  std::span<const std::uint8_t> first(std::size_t n) const { return all ? flags.first(0) : flags.first(n); }
};

// SPH (docs/physics.md): the gas of this rank plus its imported neighbours, the one neighbour
// list of the density and force passes, the MPI halo, and the time inputs of a force
// computation that the integrator sets (how far v and A are predicted, the steps of the
// viscosity limiter).
struct Hydro {
  sph::SphParameters parameters;
  sph::Box box;
  config::ExternalPressure external_pressure;
  sph::GasSet gas;
  sph::NeighbourLists lists;
  sph::GhostExchange ghosts;
  int threads = 1;                 // threads per rank of the SPH passes (core/threads.hpp)
  std::uint64_t total_gas = 0;
  bool have_entropy = false;       // A set from u after the first density
  double predict_dt = 0;           // v and A are predicted this far ahead at the force time
  std::vector<double> predict_dt_of;  // individual steps: per local gas particle (else empty)
  double step = 0;                 // the step just ended (Gadget-2's viscosity limiter)
  std::vector<double> step_of;     // individual steps: per local gas particle, its own (else empty)
  std::vector<double> step_lengths;
  double min_h = 0, max_density = 0;  // all ranks, for the progress line
  // sum_i m_i du_i/dt of the last force computation, all ranks: the heating and the work
  // against P_ext (sph::GasSet::heating_rate, external_work_rate)
  double heating_rate = 0, external_work_rate = 0;
  bool isolated_reported = false;
};

// The decomposition's work of one SPH pair (a density and a force evaluation of a density
// list entry or force partner), in gravity interactions: the two stages' seconds per step over
// their pairs and interactions on one rank, on the 1e6-particle CMZ scene (docs/architecture.md,
// "Balance of the work").
inline constexpr double kSphPairCost = 24;

class ForcePipeline {
 public:
  // Reads the softenings, the SPH parameters, the gravity solver and the TreePM mesh; throws
  // on a bad value. `timers` receives the wall time of each stage (cpu.txt).
  ForcePipeline(const params::ParameterSet& params, const Units& units, const config::Potential& potential,
                MPI_Comm comm, StepTimers& timers);

  // The domain stage: a new decomposition after TreeDomainUpdateFrequency x N force
  // evaluations, else the drifted particles to the owners of their keys; the softenings.
  void update_domain(ParticleStore& particles, std::uint64_t total_particles);
  // The force stages in order: SPH, self-gravity, the external potential; the inactive
  // particles keep their forces. `time` only names the force computation in the log.
  void compute(ParticleStore& particles, const ActiveSet& active, double time);
  // The density pass and the force partners into hydro().gas and hydro().lists, nothing
  // stored in the particles: the limiter's pairs of the stored positions and h for a
  // continuation from restart files written at TimeMax (src/run/timestep_limiter.cpp).
  void find_pairs(ParticleStore& particles);
  // u = A rho^(gamma-1)/(gamma-1) from the entropy of the store.
  void sync_internal_energy(ParticleStore& particles) const;
  std::string hydro_progress() const;  // the progress line's h_min, rho_max

  void count_gas(const ParticleStore& particles);  // hydro().total_gas over all ranks
  void decompose_at_next_update() { forces_since_decomposition_ = std::numeric_limits<long long>::max(); }
  void set_log(RunLog* log) { log_ = log; }

  Hydro& hydro() { return hydro_; }
  const Hydro& hydro() const { return hydro_; }
  domain::Decomposition& decomposition() { return decomposition_; }
  const domain::Decomposition& decomposition() const { return decomposition_; }
  double softening(int type) const { return softening_[static_cast<std::size_t>(type)]; }
  static const char* softening_key(int type);  // SofteningGas, SofteningHalo, ...
  bool tree_gravity() const { return tree_gravity_; }
  long long forces_total() const { return forces_total_; }
  // The work of the force computations since the last call, max over ranks / mean
  // (timings.txt's work-load balance): {gravity interactions, SPH pair evaluations}. Collective.
  std::array<double, 2> take_work_balance();
  // The restart files' part of the RunState.
  void save(RunState& s) const;
  void restore(const RunState& s);

 private:
  void setup_hydro(const params::ParameterSet& params, const Units& units);
  void decompose(ParticleStore& particles);
  void compute_hydro(ParticleStore& particles, const ActiveSet& active, double time, bool pairs_only = false);
  void compute_gravity(ParticleStore& particles, const ActiveSet& active);
  void add_external_potential(ParticleStore& particles, const ActiveSet& active) const;
  void add_sph_cost(ParticleStore& particles, const ActiveSet& active) const;

  const config::Potential& potential_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  StepTimers& timers_;
  RunLog* log_ = nullptr;
  double G_ = 0;
  domain::Decomposition decomposition_;
  std::array<double, kNumTypes> softening_{};  // Plummer-equivalent, per type
  std::vector<double> spline_support_;          // per particle: 2.8 x softening
  bool tree_gravity_ = true;                    // GravitySolver tree (else direct summation)
  bool rank_invariant_ = false;                 // RankCountInvariant: results independent of the rank count
  bool remove_net_force_ = true;                // TreeRemoveNetForce: subtract the tree's net self-force
  gravity::TreeGravityOptions tree_options_{};
  std::unique_ptr<gravity::PmLongRange> pm_;    // TreePM mesh (builds with PMGRID > 0), else null
  bool have_old_acceleration_ = false;          // false until the first force computation
  double domain_update_frequency_ = 0;
  long long forces_since_decomposition_ = 0, forces_total_ = 0;
  std::uint64_t total_particles_ = 0;  // over all ranks, as the last update_domain was given
  std::array<double, 2> work_{};  // this rank's, since take_work_balance: gravity interactions, SPH pairs
  Hydro hydro_;
  // The stored accelerations and potentials while the gravity solvers write new ones
  // (compute), kept from step to step so that their memory is not requested anew each time.
  std::vector<Vec3> kept_acceleration_;
  std::vector<double> kept_potential_;
};

}  // namespace gcturb::run
