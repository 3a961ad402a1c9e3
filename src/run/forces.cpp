// The force pipeline (force_pipeline.hpp): the domain stage (Gadget-2's decomposition on the
// Peano-Hilbert line and the softenings), self-gravity (the tree, TreePM or direct summation,
// Springel 2005 sections 3-4) and the external potential; the SPH stage is hydro_stage.cpp.
#include <algorithm>
#include <limits>
#include <span>
#include <vector>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "domain/decomposition.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/net_force.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"
#include "run/force_pipeline.hpp"
#include "run/run_helpers.hpp"

namespace gcturb::run {

using run_detail::ScopedTimer;

namespace {
constexpr const char* kSofteningKeys[kNumTypes] = {"SofteningGas",   "SofteningHalo",  "SofteningDisk",
                                                   "SofteningBulge", "SofteningStars", "SofteningBndry"};
}  // namespace

ForcePipeline::ForcePipeline(const params::ParameterSet& params, const Units& units,
                             const config::Potential& potential, MPI_Comm comm, StepTimers& timers)
    : potential_(potential), comm_(comm), timers_(timers), G_(units.G) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  for (int t = 0; t < kNumTypes; ++t) {
    softening_[t] = params.real(kSofteningKeys[t]);
    if (softening_[t] < 0)
      throw Error(params.where(kSofteningKeys[t]) + ": " + kSofteningKeys[t] + ": must not be negative");
  }
  setup_hydro(params, units);
  // TreePM hook: the mesh of PMGRID > 0 builds (periodic boxes need it with self-gravity)
  if constexpr (config::self_gravity) pm_ = gravity::pm_from_parameters(params, config::pm_grid);
  domain_update_frequency_ = params.real("TreeDomainUpdateFrequency");
  tree_gravity_ = params.string("GravitySolver") == "tree";
  remove_net_force_ = params.integer("TreeRemoveNetForce") != 0;
  rank_invariant_ = params.integer("RankCountInvariant") != 0;
  tree_options_.rank_invariant = rank_invariant_;
  tree_options_.criterion.type = params.integer("TypeOfOpeningCriterion") == 0
                                     ? gravity::OpeningCriterion::Type::BarnesHut
                                     : gravity::OpeningCriterion::Type::Relative;
  tree_options_.criterion.error_tol_theta = params.real("ErrTolTheta");
  tree_options_.criterion.error_tol_force_acc = params.real("ErrTolForceAcc");
  tree_options_.quadrupole = params.integer("TreeQuadrupoles") != 0;
}

const char* ForcePipeline::softening_key(int type) { return kSofteningKeys[type]; }

void ForcePipeline::decompose(ParticleStore& particles) {
  ScopedTimer timer(timers_.domain);
  CommPhaseScope phase(CommPhase::domain);
  // Balance the cost of the last force computation (interactions and SPH pairs per particle)
  // once there was one, counts before.
  const bool costed = have_old_acceleration_ || hydro_.have_entropy;
  decomposition_ = domain::decompose(particles, costed ? particles.force_cost : std::vector<double>{}, comm_);
  forces_since_decomposition_ = 0;
}

// Gadget-2 re-decomposes once forces for TreeDomainUpdateFrequency x N particles have been
// computed since the last decomposition (with a global step: every
// ceil(TreeDomainUpdateFrequency) steps); in between, drifted particles only move to the
// owner of their new key.
void ForcePipeline::update_domain(ParticleStore& particles, std::uint64_t total_particles) {
  total_particles_ = total_particles;
  if (ranks_ == 1 && !decomposition_.first_key.empty()) {
    // One rank owns everything: the first decomposition ordered the particles (gas first);
    // re-keying them every step would only cost time.
  } else if (static_cast<double>(forces_since_decomposition_) >=
      domain_update_frequency_ * static_cast<double>(total_particles)) {
    decompose(particles);
  } else {
    ScopedTimer timer(timers_.domain);
    CommPhaseScope phase(CommPhase::domain);
    domain::exchange(particles, decomposition_, comm_);
  }
  const std::size_t n = particles.size();
  spline_support_.resize(n);
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    spline_support_[i] = gravity::kSplineSupportPerPlummer * softening_[particles.type[i]];
    if constexpr (config::adaptive_gravsoft)  // ADAPTIVE_GRAVSOFT hook
      if (particles.type[i] == kGasType)
        spline_support_[i] = gravity::adaptive_gas_support(particles.smoothing_length[i], softening_[kGasType]);
  }
}

void ForcePipeline::compute(ParticleStore& particles, const ActiveSet& active, double time) {
  // Individual steps: the inactive particles keep the forces (and the potential, the cost)
  // of their step's beginning. SPH solves the active gas alone, the gravity solvers take the
  // active targets against every source (Springel 2005 §5), and the potential is added for
  // them only.
  {
    ScopedTimer timer(timers_.hydro);
    CommPhaseScope phase(CommPhase::halo);
    compute_hydro(particles, active, time);
  }
  // The solvers write every particle's acceleration and potential (zero for the inactive):
  // the stored ones wait in kept_* meanwhile and take the active particles' new values.
  const std::size_t n = particles.size();
  if (!active.all) {
    kept_acceleration_.resize(n);
    kept_potential_.resize(n);
    particles.gravity_acceleration.swap(kept_acceleration_);
    particles.potential.swap(kept_potential_);
  }
  {
    ScopedTimer timer(timers_.gravity);
    CommPhaseScope phase(CommPhase::tree);
    compute_gravity(particles, active);
  }
  if constexpr (config::Potential::present) {
    ScopedTimer timer(timers_.potential);
    add_external_potential(particles, active);
  }
  add_sph_cost(particles, active);
  if (!active.all) {
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
    for (std::size_t i = 0; i < n; ++i)
      if (active.flags[i]) {
        kept_acceleration_[i] = particles.gravity_acceleration[i];
        kept_potential_[i] = particles.potential[i];
      }
    particles.gravity_acceleration.swap(kept_acceleration_);
    particles.potential.swap(kept_potential_);
  }
  // Force evaluations (Gadget-2's Nf): the active particles.
  forces_since_decomposition_ += active.total;
  forces_total_ += active.total;
}

void ForcePipeline::compute_gravity(ParticleStore& particles, const ActiveSet& active) {
  // The gravity targets: all (empty) unless some particle is inactive. The inactive keep
  // their cost and |a_old| (compute() keeps their acceleration and potential).
  const std::size_t n = particles.size();
  const std::span<const std::uint8_t> targets = active.first(n);
  const auto target = [&](std::size_t i) { return targets.empty() || targets[i] != 0; };
  if constexpr (config::self_gravity) {
    if (tree_gravity_) {
      // Gadget-2's relative criterion needs |a_old|; the first computation uses Barnes-Hut.
      static const std::vector<double> none;
      const auto& old = have_old_acceleration_ ? particles.old_self_gravity : none;
      const auto cost = pm_ ? gravity::treepm_gravity_mpi(particles, spline_support_, old, G_, tree_options_, *pm_,
                                                          comm_, nullptr, nullptr, targets)  // TreePM hook
                            : gravity::tree_gravity_mpi(particles, spline_support_, old, G_, tree_options_, comm_,
                                                        nullptr, nullptr, targets);
      double interactions = 0;
#pragma omp parallel for schedule(static) reduction(+ : interactions) if (n >= kThreadedLoopFrom)
      for (std::size_t i = 0; i < n; ++i)
        if (target(i)) {
          particles.force_cost[i] = cost[i];
          interactions += cost[i];
        }
      work_[0] += interactions;
      // TreeRemoveNetForce hook: the tree's net self-force is pure error (net_force.hpp).
      // Only where every particle has a new force: the forces of a subset have no reason
      // to sum to zero.
      if (remove_net_force_ && targets.empty())
        gravity::remove_net_force(particles.mass, particles.gravity_acceleration, comm_, rank_invariant_);
    } else {
      gravity::direct_summation(particles, spline_support_, G_, comm_, targets);
      // Each target's interactions are every particle of every rank.
      for (std::size_t i = 0; i < n; ++i)
        if (target(i)) particles.force_cost[i] = static_cast<double>(total_particles_);
    }
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
    for (std::size_t i = 0; i < n; ++i)
      if (target(i)) particles.old_self_gravity[i] = norm(particles.gravity_acceleration[i]);
    have_old_acceleration_ = true;
  } else {
    std::fill(particles.gravity_acceleration.begin(), particles.gravity_acceleration.end(), Vec3{});
    std::fill(particles.potential.begin(), particles.potential.end(), 0.0);
    for (std::size_t i = 0; i < n; ++i)
      if (target(i)) particles.force_cost[i] = 0;
  }
}

// After the gravity cost: the SPH pairs of the gas solved now (the density list and the force
// partners of each, both passes' pairs), weighted to interactions.
void ForcePipeline::add_sph_cost(ParticleStore& particles, const ActiveSet& active) const {
  const sph::NeighbourLists& lists = hydro_.lists;
  const std::size_t n = std::min(hydro_.gas.n_local, lists.partner_begin.empty() ? 0 : lists.partner_begin.size() - 1);
  for (std::size_t i = 0; i < n; ++i)
    if (active.active(i))
      particles.force_cost[i] +=
          kSphPairCost * static_cast<double>(lists.count[i] + (lists.partner_begin[i + 1] - lists.partner_begin[i]));
}

std::array<double, 2> ForcePipeline::take_work_balance() {
  std::array<double, 4> w{work_[0], work_[1], work_[0], work_[1]};  // max, max, sum, sum
  MPI_Allreduce(MPI_IN_PLACE, w.data(), 2, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, w.data() + 2, 2, MPI_DOUBLE, MPI_SUM, comm_);
  work_ = {};
  const auto balance = [&](double max, double sum) { return sum > 0 ? max * ranks_ / sum : 1.0; };
  return {balance(w[0], w[2]), balance(w[1], w[3])};
}

void ForcePipeline::add_external_potential(ParticleStore& particles, const ActiveSet& active) const {
  const std::size_t n = particles.size();
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    if (!active.active(i)) continue;
    particles.gravity_acceleration[i] += potential_.acceleration(particles.position[i]);
    particles.potential[i] += potential_.potential(particles.position[i]);
  }
}

void ForcePipeline::save(RunState& s) const {
  s.have_old_acceleration = have_old_acceleration_;
  s.have_entropy = hydro_.have_entropy;
  s.hydro_predict_dt = hydro_.predict_dt;
  s.hydro_step = hydro_.step;
  s.hydro_heating_rate = hydro_.heating_rate;
  s.hydro_external_work_rate = hydro_.external_work_rate;
  s.forces_since_decomposition = forces_since_decomposition_;
  s.forces_total = forces_total_;
  s.work = work_;
}

void ForcePipeline::restore(const RunState& s) {
  have_old_acceleration_ = s.have_old_acceleration;
  hydro_.have_entropy = s.have_entropy;
  hydro_.predict_dt = s.hydro_predict_dt;
  hydro_.step = s.hydro_step;
  hydro_.heating_rate = s.hydro_heating_rate;
  hydro_.external_work_rate = s.hydro_external_work_rate;
  forces_since_decomposition_ = s.forces_since_decomposition;
  forces_total_ = s.forces_total;
  work_ = s.work;
}

}  // namespace gcturb::run
