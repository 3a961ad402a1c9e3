// The sources at their own times with individual time steps (docs/physics.md, "Sources with
// individual time steps"): the NSC outflow every SourceTimestep (thesis eq. 4.7) and the
// turbulence injections (thesis eq. 4.4) at their ticks of the integer timeline, on every gas
// particle they concern whatever its bin. The time loop drifts every particle to the tick
// (src/run/hierarchy.cpp); a source then acts on the velocities of that time: a particle
// inside its step has its velocity predicted from its mid-step with its last acceleration, as
// for a snapshot, and the impulse dv is added to the velocity it drifts and kicks with. So the
// exact-energy solve of the kicks uses the velocities of now, and the energy a source adds is
// 1/2 sum m (|v_now + dv|^2 - |v_now|^2) exactly.
//
// A kick can call for a shorter step than the particle's bin (the Courant step of its raised
// signal speed): a particle whose step would then be more than 4 times its criterion's (the
// limiter's factor) is woken, Durier & Dalla Vecchia (2012) as for the limiter: its step is cut
// short at the source's tick, where the system step then ends without forces, and it begins a
// new one.
//
// The integrator's side comes first (the ticks, the velocities of now, the impulses and the
// wake-ups: what a source does to the timeline), then Simulation's action of the modules.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/threads.hpp"
#include "run/run_helpers.hpp"
#include "run/integrator.hpp"
#include "run/simulation.hpp"

namespace gcturb {

using run_detail::ScopedTimer;

namespace run {

// ---------------------------------------------------------------- the integrator's side: the ticks

Integrator::Ticks Integrator::next_source_tick() const {
  Ticks next = std::numeric_limits<Ticks>::max();
  if constexpr (config::Driver::present) next = driver_.next_tick();
  if (source_ticks_ > 0) next = std::min(next, (ti_current_ / source_ticks_ + 1) * source_ticks_);
  return next;
}

bool Integrator::outflow_due_now() const { return source_ticks_ > 0 && ti_current_ % source_ticks_ == 0; }

bool Integrator::sources_due_now() const {
  bool due = outflow_due_now();
  if constexpr (config::Driver::present) due = due || driver_.next_tick() <= ti_current_;
  return due;
}

// The sources act on the gas: its velocities of now in the store while they act.
Integrator::GasVelocities Integrator::velocities_of_now() {
  const std::size_t n_gas = particles_.count_gas();
  GasVelocities v{std::vector<Vec3>(particles_.velocity.begin(),
                                    particles_.velocity.begin() + static_cast<std::ptrdiff_t>(n_gas)),
                  std::vector<Vec3>(n_gas)};
  std::vector<Vec3>& now = v.now;
#pragma omp parallel for schedule(static) if (n_gas >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n_gas; ++i) {
    now[i] = predicted_velocity(i);
    particles_.velocity[i] = now[i];
  }
  return v;
}

// The impulses onto the stored velocities, and the wake-ups they call for: the signal speed
// v_sig = c_i + c_j - 3 w_ij of a pair (Monaghan 1997) rises by at most 3 |dv_i| when only
// i is kicked. A particle that begins a step now (its step ended, or it is woken) chooses
// its bin with that raised speed, which its next force computation replaces.
bool Integrator::take_impulses(const GasVelocities& v) {
  const std::size_t n = particles_.size(), n_gas = particles_.count_gas();
  const std::vector<Vec3>& stored = v.stored;
  const std::vector<Vec3>& now = v.now;
  source_woken_.assign(n, 0);
  long long woken = 0;
#pragma omp parallel for schedule(static) reduction(+ : woken) if (n_gas >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n_gas; ++i) {
    const Vec3 dv = particles_.velocity[i] - now[i];
    particles_.velocity[i] = stored[i] + dv;
    if (dv.x == 0 && dv.y == 0 && dv.z == 0) continue;
    const double raised = 3 * norm(dv);
    if (!step_ended(i)) {
      if (timeline_.bin_for(particle_timestep(i, raised)) <= particles_.time_bin[i] + 2) continue;
      source_woken_[i] = 1;
      ++woken;
    }
    particles_.max_signal_velocity[i] += raised;
  }
  MPI_Allreduce(MPI_IN_PLACE, &woken, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  return woken > 0;
}

}  // namespace run

// ---------------------------------------------------------------- the sources' action

void Simulation::apply_outflow() {
  double added = outflow_.apply(particles_, units_), total = 0;
  MPI_Allreduce(&added, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
  energy_.injected_outflow += total;
}

bool Simulation::apply_sources_now() {
  ScopedTimer timer(timers_.sources);
  CommPhaseScope phase(CommPhase::sources);
  const run::Integrator::GasVelocities velocities = integrator_.velocities_of_now();
  if constexpr (config::Outflow::present)
    if (integrator_.outflow_due_now()) apply_outflow();
  if constexpr (config::Driver::present)
    energy_.injected_turbulence +=
        driver_.drive(particles_, integrator_.step(), integrator_.source_tick(), integrator_.time(), comm_,
                      control_.log());
  return integrator_.take_impulses(velocities);
}

}  // namespace gcturb
