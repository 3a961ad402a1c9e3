// The forces of one step (Springel 2005 section 3-5): the domain update, SPH and gravity
// (self-gravity by the tree, TreePM or direct summation, and the external potential).
#include <algorithm>
#include <limits>
#include <span>
#include <vector>

#include "domain/decomposition.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/net_force.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"
#include "run/run_helpers.hpp"
#include "run/simulation.hpp"

namespace gcturb {

using run_detail::ScopedTimer;

void Simulation::decompose() {
  ScopedTimer timer(timers_.domain);
  // Balance the tree's cost (interactions per particle) once it is known, counts before.
  const bool costed = tree_gravity_ && have_old_acceleration_;
  decomposition_ = domain::decompose(particles_, costed ? particles_.gravity_cost : std::vector<double>{}, comm_);
  forces_since_decomposition_ = 0;
}

// Gadget-2 re-decomposes once forces for TreeDomainUpdateFrequency x N particles have been
// computed since the last decomposition (with a global step: every
// ceil(TreeDomainUpdateFrequency) steps); in between, drifted particles only move to the
// owner of their new key.
void Simulation::update_domain() {
  if (ranks_ == 1 && !decomposition_.first_key.empty()) {
    // One rank owns everything: the first decomposition ordered the particles (gas first);
    // re-keying them every step would only cost time.
  } else if (static_cast<double>(forces_since_decomposition_) >=
      domain_update_frequency_ * static_cast<double>(total_particles_)) {
    decompose();
  } else {
    ScopedTimer timer(timers_.domain);
    domain::exchange(particles_, decomposition_, comm_);
  }
  spline_support_.resize(particles_.size());
  for (std::size_t i = 0; i < particles_.size(); ++i)
    spline_support_[i] = gravity::kSplineSupportPerPlummer * softening_[particles_.type[i]];
  if constexpr (config::adaptive_gravsoft)  // ADAPTIVE_GRAVSOFT hook
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (particles_.type[i] == kGasType)
        spline_support_[i] = gravity::adaptive_gas_support(particles_.smoothing_length[i], softening_[kGasType]);
}

void Simulation::compute_forces() {
  update_domain();
  // Individual steps: the inactive particles keep the forces (and the potential, the cost)
  // of their step's beginning. SPH solves the active gas alone, the gravity solvers take the
  // active targets against every source (Springel 2005 §5), and the potential is added for
  // them only.
  struct Kept {
    std::size_t i;
    Vec3 gravity, hydro;
    double potential, entropy_rate, pressure, max_signal_velocity, old_self_gravity, gravity_cost;
  };
  std::vector<Kept> kept;
  if (timestep_.individual()) {
    mark_active();
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (!active_[i])
        kept.push_back({i, particles_.gravity_acceleration[i], particles_.hydro_acceleration[i],
                        particles_.potential[i], particles_.entropy_rate[i], particles_.pressure[i],
                        particles_.max_signal_velocity[i], particles_.old_self_gravity[i],
                        particles_.gravity_cost[i]});
  }
  // The gravity targets: all (empty) unless some particle is inactive.
  const std::span<const std::uint8_t> targets =
      timestep_.individual() && !all_active_ ? std::span<const std::uint8_t>(active_) : std::span<const std::uint8_t>();
  {
    ScopedTimer timer(timers_.hydro);
    compute_hydro();
  }
  {
    ScopedTimer timer(timers_.gravity);
    if constexpr (config::self_gravity) {
      if (tree_gravity_) {
        // Gadget-2's relative criterion needs |a_old|; the first computation uses Barnes-Hut.
        static const std::vector<double> none;
        const auto& old = have_old_acceleration_ ? particles_.old_self_gravity : none;
        const auto cost = pm_ ? gravity::treepm_gravity_mpi(particles_, spline_support_, old, units_.G, tree_options_,
                                                            *pm_, comm_, nullptr, nullptr, targets)  // TreePM hook
                              : gravity::tree_gravity_mpi(particles_, spline_support_, old, units_.G, tree_options_,
                                                          comm_, nullptr, nullptr, targets);
        for (std::size_t i = 0; i < particles_.size(); ++i) particles_.gravity_cost[i] = cost[i];
        // TreeRemoveNetForce hook: the tree's net self-force is pure error (net_force.hpp).
        // Only where every particle has a new force: the forces of a subset have no reason
        // to sum to zero.
        if (remove_net_force_ && targets.empty())
          gravity::remove_net_force(particles_.mass, particles_.gravity_acceleration, comm_, rank_invariant_);
      } else {
        gravity::direct_summation(particles_, spline_support_, units_.G, comm_, targets);
      }
      for (std::size_t i = 0; i < particles_.size(); ++i)
        particles_.old_self_gravity[i] = norm(particles_.gravity_acceleration[i]);
      have_old_acceleration_ = true;
    } else {
      std::fill(particles_.gravity_acceleration.begin(), particles_.gravity_acceleration.end(), Vec3{});
      std::fill(particles_.potential.begin(), particles_.potential.end(), 0.0);
    }
  }
  if constexpr (config::Potential::present) {
    ScopedTimer timer(timers_.potential);
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      if (!targets.empty() && !targets[i]) continue;
      particles_.gravity_acceleration[i] += potential_.acceleration(particles_.position[i]);
      particles_.potential[i] += potential_.potential(particles_.position[i]);
    }
  }
  for (const Kept& k : kept) {
    particles_.gravity_acceleration[k.i] = k.gravity;
    particles_.potential[k.i] = k.potential;
    particles_.gravity_cost[k.i] = k.gravity_cost;
    particles_.hydro_acceleration[k.i] = k.hydro;
    particles_.entropy_rate[k.i] = k.entropy_rate;
    particles_.pressure[k.i] = k.pressure;
    particles_.max_signal_velocity[k.i] = k.max_signal_velocity;
    particles_.old_self_gravity[k.i] = k.old_self_gravity;
  }
  // Force evaluations (Gadget-2's Nf): the active particles.
  const auto evaluated = timestep_.individual() ? active_total_ : static_cast<long long>(total_particles_);
  forces_since_decomposition_ += evaluated;
  forces_total_ += evaluated;
}

}  // namespace gcturb
