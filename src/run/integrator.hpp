// The integrator: Gadget-2's kick-drift-kick leapfrog (Springel 2005 section 5) on the
// particle store, with its time, its step count and, for individual time steps, the integer
// timeline and its current tick, the bins, the active set of each force computation, the
// opening and closing half kicks, the limiter (Saitoh & Makino 2009) and the wake-ups
// (Durier & Dalla Vecchia 2012), and the ticks the sources act on. What is active, what
// ended and where a particle's velocity stands between its half kicks is answered here
// alone (src/run/integrator.cpp, hierarchy.cpp, timestep_limiter.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <mpi.h>

#include "config.hpp"
#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/run_log.hpp"
#include "integrate/output_schedule.hpp"
#include "integrate/source_clock.hpp"
#include "integrate/timeline.hpp"
#include "integrate/timestep.hpp"
#include "run/force_pipeline.hpp"
#include "run/restart.hpp"
#include "run/run_control.hpp"

namespace gcturb::run {

class Integrator {
 public:
  using Ticks = integrate::Timeline::Ticks;

  // MaxSizeTimestep, MinSizeTimestep, the timeline of individual steps and SourceTimestep's
  // ticks (with the outflow); throws on a bad value. The kicks add the SPH heating and the
  // work against P_ext to `energy`.
  // The step choice reads the output times (`outputs`) and the driver's next injection;
  // `total_particles` is the store's count over all ranks.
  Integrator(const params::ParameterSet& params, ParticleStore& particles, const std::uint64_t& total_particles,
             const config::Frame& frame,
             const config::Potential& potential, const config::Driver& driver,
             const integrate::OutputSchedule& outputs, ForcePipeline& forces, EnergyLedger& energy,
             StepTimers& timers, MPI_Comm comm);

  const integrate::Timestep& timestep() const { return timestep_; }
  bool individual() const { return timestep_.individual(); }
  double time() const { return time_; }
  long step() const { return step_; }
  void set_start(double time, std::int64_t fixed_index) { time_ = time; fixed_index_ = fixed_index; }
  void count_step() { ++step_; }
  void count_synchronisation() { ++fixed_index_; }  // a fixed step, or a full synchronisation
  // Before the first step: the current tick; with restart files the bins are set already.
  void begin_run(bool steps_begun);

  // --- global steps (fixed or adaptive) ---
  // Where the next step ends: the next fixed step, or the adaptive step shortened to end
  // exactly on the next output time or TimeMax.
  double next_step_end();
  // The opening half kick and the drift to t_next (Springel 2005 eq. 22), the SPH inputs
  // predicted half a step ahead; then, after the forces, the closing half kick of the same dt.
  void open_global_step(double t_next);
  void close_global_step(double dt);

  // --- individual steps ---
  // The smallest end of any particle's step, all ranks.
  Ticks next_step_end_tick();
  Ticks next_output_tick() const;  // the next snapshot's tick (the timeline's end: none)
  bool reached(double t) const { return timeline_.ticks_at_or_after(t) <= ti_current_; }  // output time t
  // Every particle drifted to tick ti, a stop inside the step (a snapshot's or a source's).
  void stop_at(Ticks ti);
  // The step ends at a source's tick that woke particles, with no forces: none is active.
  void end_step_without_forces();
  // The step ends at ti_next (its time: step_end_time, TimeMax at the timeline's end): every
  // particle drifted there, the SPH viscosity limiter's step that just ended since time_before.
  double step_end_time(Ticks ti_next) const;
  void drift_to_step_end(Ticks ti_next, double time_before);
  // The active particles of this force computation (after the domain update: its local
  // particles), counted per bin; the SPH prediction of each gas particle from its mid-step.
  ActiveSet mark_active();
  void close_steps();  // the closing half kicks of the active particles (Springel 2005 eq. 23)
  // New bins and opening half kicks of the particles whose step ended now and of those a
  // source woke; with TimestepLimiter 1 the limiter after a force computation.
  void begin_steps();
  bool all_active() const { return all_active_; }
  long long active_total() const { return active_total_; }
  // What a snapshot shows of particle i now: v and u (from A) predicted from its mid-step
  // (the store is unchanged).
  void predict_for_output(std::size_t i, Vec3& velocity, double& internal_energy) const;
  // Individual steps: the bins' line of timings.txt for the bins just begun, and at a full
  // synchronisation the timebins.txt line.
  std::string log_bins(RunLog& log);
  void set_log(RunLog* log) { log_ = log; }
  std::vector<long long> bin_counts() const;  // particles in each bin 0 .. kMaxBin, all ranks
  const std::array<long long, integrate::Timeline::kMaxBin + 1>& forces_per_bin() const { return forces_per_bin_; }
  // The lines of a step that ended at TimeMax, logged by the continued run: all were active.
  void mark_all_active();

  // --- the sources at their own ticks (src/run/sources.cpp) ---
  // The first tick after now at which one acts, whether one acts now, and whether the outflow
  // does (a tick of SourceTimestep).
  Ticks next_source_tick() const;
  // The tick of now on the sources' clock (integrate/source_clock.hpp), for the driver's
  // cadence whatever the steps.
  std::int64_t source_tick() const { return source_clock_.tick(time_); }
  bool sources_due_now() const;
  bool outflow_due_now() const;
  // The gas's velocities of now put in the store for the sources to act on (`now`; the
  // stored, mid-step ones kept). Then take_impulses: the stored velocities plus the impulses,
  // the raised signal speeds, and the particles to wake; true if any rank woke one.
  struct GasVelocities {
    std::vector<Vec3> stored, now;
  };
  GasVelocities velocities_of_now();
  bool take_impulses(const GasVelocities& v);
  void forget_source_wakeups() { source_woken_.clear(); }  // the particles may move ranks

  // The restart files' part of the RunState.
  void save(RunState& s) const;
  void restore(const RunState& s);

 private:
  void kick(double dt);
  void drift(double dt);
  double adaptive_step() const;
  // The step particle i asks for: the acceleration criterion, the Courant step, the
  // potential's limit (at most MaxSizeTimestep). extra_signal: a signal speed to add to its
  // last one (a source's kick since its force computation).
  double criterion_timestep(std::size_t i, double extra_signal = 0) const;
  // The step it takes: its criterion, raised to MinSizeTimestep with NoStopBelowMinTimestep 1.
  double particle_timestep(std::size_t i, double extra_signal = 0) const {
    return floored(criterion_timestep(i, extra_signal));
  }
  double floored(double dt) const {
    return timestep_.floor_at_min() ? std::max(dt, timestep_.min_step()) : dt;
  }
  // `smallest`: this rank's smallest criterion, of particle `limiting`. Below MinSizeTimestep:
  // throws on the rank that holds the particle (the others wait for its abort), or with
  // NoStopBelowMinTimestep 1 notes the first crossing in info.txt.
  void check_min_step(double smallest, std::size_t limiting) const;
  void half_kick(std::size_t i, double half);
  void add_half_kick_energy(std::size_t i, double half, double& heating, double& work) const;
  bool step_ended(std::size_t i) const;
  double mid_step_time(std::size_t i) const;  // the time between particle i's half kicks
  Vec3 predicted_velocity(std::size_t i) const;  // from its mid-step to now (its v if its step ended)
  // Durier & Dalla Vecchia's wake-up of particle i, inside its step: its step is closed now
  // and it begins one in the bin from `wanted` that the present tick allows; returns that bin.
  int wake_up(std::size_t i, int wanted, Ticks next_sync, double& heating, double& work);
  // Saitoh & Makino's limiter (src/run/timestep_limiter.cpp): raises `bin` of the gas that
  // `begins` a step now to 2 below its neighbours' largest, wakes (closing kick, begins = 1)
  // the inactive gas whose bin is more than 2 below a neighbour's that begins now.
  void limit_bins(std::vector<std::uint8_t>& bin, std::vector<std::uint8_t>& begins, Ticks next_sync,
                  double& heating, double& work);
  bool limiter_has_pairs() const;  // the pairs of this step's force computation are at hand

  ParticleStore& particles_;
  const std::uint64_t& total_particles_;
  const config::Frame& frame_;
  const config::Potential& potential_;
  const config::Driver& driver_;
  const integrate::OutputSchedule& outputs_;
  ForcePipeline& forces_;
  EnergyLedger& energy_;
  StepTimers& timers_;
  MPI_Comm comm_;
  integrate::Timestep timestep_;
  RunLog* log_ = nullptr;
  mutable bool floor_noted_ = false;  // NoStopBelowMinTimestep 1: the first crossing is in info.txt

  double time_ = 0;
  long step_ = 0;
  // fixed steps: time_ = TimeBegin + fixed_index_ * dt; individual steps: the number of full
  // synchronisations
  std::int64_t fixed_index_ = 0;

  // Individual time steps: the timeline, its current tick, and per local particle whether it
  // is active at this force computation (ending its step now); all_active_: every particle
  // of every rank is (a full synchronisation: sources, statistics and outputs happen then).
  integrate::Timeline timeline_;
  Ticks ti_current_ = 0;
  bool steps_begun_ = false;  // false until the first bins are set
  std::vector<std::uint8_t> active_;
  bool all_active_ = true;
  long long active_total_ = 0;
  // Sources at their own ticks: SourceTimestep in ticks (the outflow's interval), the clock of
  // the driver's cadence (whatever the steps), and per local particle whether a source of this
  // tick woke it, for the bins begun at this tick;
  // ended_without_forces_: the step was cut short at a source's tick to wake particles, and no
  // forces were computed.
  Ticks source_ticks_ = 0;
  integrate::SourceClock source_clock_;
  std::vector<std::uint8_t> source_woken_;
  bool ended_without_forces_ = false;
  // The force evaluations of each bin since the last timebins.txt line, all ranks.
  std::array<long long, integrate::Timeline::kMaxBin + 1> forces_per_bin_{};
};

}  // namespace gcturb::run
