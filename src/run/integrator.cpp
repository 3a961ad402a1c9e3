// The integrator (integrator.hpp): the kicks and the drift of every particle, the step choice
// (Springel 2005 eq. 34, the Courant step, the potential's limit) and Gadget-2's global
// kick-drift-kick step; the individual steps are hierarchy.cpp.
#include "run/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "gravity/softening.hpp"
#include "run/run_helpers.hpp"
#include "sph/forces.hpp"

namespace gcturb::run {

using run_detail::fmt;
using run_detail::ScopedTimer;

Integrator::Integrator(const params::ParameterSet& params, ParticleStore& particles,
                       const std::uint64_t& total_particles, const config::Frame& frame,
                       const config::Potential& potential, const config::Driver& driver,
                       const integrate::OutputSchedule& outputs, ForcePipeline& forces, EnergyLedger& energy,
                       StepTimers& timers, MPI_Comm comm)
    : particles_(particles),
      total_particles_(total_particles),
      frame_(frame),
      potential_(potential),
      driver_(driver),
      outputs_(outputs),
      forces_(forces),
      energy_(energy),
      timers_(timers),
      comm_(comm),
      timestep_(integrate::Timestep::from_params(params)),
      source_clock_(integrate::SourceClock::for_run(timestep_, driver.injection_interval())) {
  if (timestep_.individual()) {
    timeline_ = integrate::Timeline(timestep_.time_begin(), timestep_.time_max(), timestep_.max_step());
    // The outflow acts every SourceTimestep (eq. 4.7 is a push per thesis step), on its ticks.
    if constexpr (config::Outflow::present) {
      const double ticks = std::nearbyint(timestep_.source_step() / timeline_.tick());
      if (!(ticks >= 1))
        throw Error(params.where("SourceTimestep") +
                    ": SourceTimestep: individual time steps with the NSC outflow need the step it acts every "
                    "(the thesis's fixed step), at least MaxSizeTimestep / 2^" +
                    std::to_string(integrate::Timeline::kMaxBin));
      source_ticks_ = static_cast<Ticks>(ticks);
    }
  }
}

void Integrator::kick(double dt) {
  ScopedTimer timer(timers_.kick);
  const std::size_t n = particles_.size(), n_gas = particles_.count_gas();
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i)
    frame_.kick(particles_.velocity[i], particles_.position[i],
                particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i], dt);
  // The energy the SPH forces of this kick take from the orbits (docs/physics.md, "Energy
  // budget"): each half kick integrates the rates of the forces it applies.
  energy_.sph_heating += forces_.hydro().heating_rate * dt;
  energy_.external_work += forces_.hydro().external_work_rate * dt;
  // Entropy formulation: A advances with the viscous dA/dt in the same half kicks.
  if constexpr (config::Eos::entropy_evolves) {
#pragma omp parallel for schedule(static) if (n_gas >= kThreadedLoopFrom)
    for (std::size_t i = 0; i < n_gas; ++i) particles_.entropy[i] += particles_.entropy_rate[i] * dt;
  }
}

void Integrator::drift(double dt) {
  ScopedTimer timer(timers_.drift);
  const std::size_t n = particles_.size();
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) particles_.position[i] += particles_.velocity[i] * dt;
  sph::wrap_into_box(particles_.position, forces_.hydro().box);  // periodic boxes only
}

// The step particle i asks for (Springel 2005 eq. 34, the Courant step, the potential's limit).
double Integrator::criterion_timestep(std::size_t i, double extra_signal) const {
  const bool gas = particles_.type[i] == kGasType;
  double eps = forces_.softening(particles_.type[i]);
  const bool courant_only = gas && eps == 0;  // gas without self-gravity: the Courant step alone
  // ADAPTIVE_GRAVSOFT: the gas's softening is its spline support max(h, 2.8 SofteningGas)
  // (gravity/softening.hpp), Plummer-equivalent support / 2.8, as Gadget-2's timestep.c
  // with ADAPTIVE_GRAVSOFT_FORGAS.
  if constexpr (config::adaptive_gravsoft)
    if (gas)
      eps = gravity::adaptive_gas_support(particles_.smoothing_length[i], eps) / gravity::kSplineSupportPerPlummer;
  double dt = courant_only ? std::numeric_limits<double>::infinity()
                           : timestep_.acceleration_criterion(
                                 eps, norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i]));
  if (gas)  // Gadget-2's Courant criterion from the signal velocity
    dt = std::min(dt, sph::courant_timestep(forces_.hydro().parameters.courant_fac, particles_.smoothing_length[i],
                                            particles_.max_signal_velocity[i] + extra_signal));
  if constexpr (config::Potential::present)
    dt = std::min(dt, potential_.timestep(particles_.position[i], particles_.velocity[i]));
  return std::min(dt, timestep_.max_step());
}

void Integrator::check_min_step(double smallest, std::size_t limiting) const {
  double global = smallest;
  MPI_Allreduce(&smallest, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  if (timestep_.floor_at_min()) {
    if (global < timestep_.min_step() && !floor_noted_ && log_) {
      log_->info("note: at t = " + fmt(time_) + " a particle's time step criterion, " + fmt(global) +
                 ", is below MinSizeTimestep " + fmt(timestep_.min_step()) +
                 ": NoStopBelowMinTimestep 1, so such particles take MinSizeTimestep (noted once)");
      floor_noted_ = true;
    }
    return;
  }
  if (global < timestep_.min_step() && smallest == global && limiting < particles_.size()) {
    const std::size_t i = limiting;
    const Vec3 x = particles_.position[i];
    const bool gas = particles_.type[i] == kGasType;
    throw Error("time step " + fmt(global) + " below MinSizeTimestep " + fmt(timestep_.min_step()) + " at t = " +
                fmt(time_) + ", asked for by particle ID " + std::to_string(particles_.id[i]) + " (" +
                kTypeNames[particles_.type[i]] + ") at (" + fmt(x.x) + ", " + fmt(x.y) + ", " + fmt(x.z) +
                ") with |a| = " + fmt(norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i])) +
                (gas ? ", h = " + fmt(particles_.smoothing_length[i]) + ", v_signal = " +
                           fmt(particles_.max_signal_velocity[i])
                     : std::string()));
  }
  if (global < timestep_.min_step()) {
    // Another rank holds the particle and throws; wait for its abort rather than go on.
    MPI_Barrier(comm_);
  }
}

// The smallest step any particle asks for: the global adaptive step.
double Integrator::adaptive_step() const {
  double local = timestep_.max_step();
  std::size_t limiting = particles_.size();
  for (std::size_t i = 0; i < particles_.size(); ++i)
    if (const double dt = criterion_timestep(i); dt < local) { local = dt; limiting = i; }
  check_min_step(local, limiting);
  double global = local;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  return floored(global);
}

// Where the next step ends: the next fixed step, or the adaptive step shortened to end
// exactly on the next output time or TimeMax.
double Integrator::next_step_end() {
  if (timestep_.fixed()) return timestep_.fixed_time(fixed_index_ + 1);
  const double dt = adaptive_step();
  double target = timestep_.time_max();
  if (!outputs_.done()) target = std::min(target, outputs_.next_time());
  const double t_next = time_ + dt >= target * (1 - 1e-12) ? target : time_ + dt;
  return t_next <= time_ ? target : t_next;
}

// One kick-drift-kick step of every particle to t_next (Springel 2005 eq. 22-23): the SPH
// inputs are predicted half a step ahead of the opening kick (hydro_stage.cpp).
void Integrator::open_global_step(double t_next) {
  const double dt = t_next - time_;
  kick(0.5 * dt);
  drift(dt);
  time_ = t_next;
  forces_.hydro().predict_dt = 0.5 * dt;
  forces_.hydro().step = dt;
}

void Integrator::close_global_step(double dt) {
  kick(0.5 * dt);
  forces_.sync_internal_energy(particles_);
}

void Integrator::save(RunState& s) const {
  s.time = time_;
  s.step = step_;
  s.fixed_index = fixed_index_;
  s.forces_per_bin = forces_per_bin_;
}

void Integrator::restore(const RunState& s) {
  time_ = s.time;
  step_ = s.step;
  fixed_index_ = s.fixed_index;
  forces_per_bin_ = s.forces_per_bin;
}

}  // namespace gcturb::run
