// Individual (hierarchical) time steps, Gadget-2's scheme (Springel 2005 section 5): each
// particle kicks and computes forces on its own power-of-two step (integrate/timeline.hpp);
// every particle is drifted to every step end. Between its half kicks a particle's velocity
// is the one half its step ahead of its step's beginning (the leapfrog's mid-step velocity),
// which is also what drifts it; SPH predicts v and A of every gas particle to the force time
// from there (hydro_stage.cpp), so inactive neighbours enter with predicted values and
// their last h, rho, f and P.
//
// The integrator's side of one step (Simulation::individual_step, src/run/time_loop.cpp, calls
// them in order): the next step end of any particle (next_step_end_tick); stops on the way at
// the snapshots' and the sources' ticks (stop_at; src/run/sources.cpp); the drift to the step
// end; the active particles of its force computation (mark_active) and their closing half
// kicks (close_steps); then the new bins and opening half kicks of the particles whose step
// ended and of those a source woke (begin_steps). A source that wakes particles ends the step
// at its tick, with no forces (end_step_without_forces).
#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "run/integrator.hpp"
#include "run/run_helpers.hpp"

namespace gcturb::run {

using run_detail::fmt;
using run_detail::ScopedTimer;
using Ticks = integrate::Timeline::Ticks;

bool Integrator::step_ended(std::size_t i) const {
  return !steps_begun_ ||
         particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]) == ti_current_;
}

// The middle of particle i's current step, where its velocity is between its half kicks.
double Integrator::mid_step_time(std::size_t i) const {
  return timeline_.time(particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]) / 2);
}

Vec3 Integrator::predicted_velocity(std::size_t i) const {
  Vec3 v = particles_.velocity[i];
  if (!step_ended(i))
    frame_.kick(v, particles_.position[i], particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i],
                time_ - mid_step_time(i));
  return v;
}

// Which local particles compute forces now, and how far SPH predicts each gas particle's v
// and A: from its mid-step to now (zero for a particle that has not begun a step). The active
// particles of all ranks, counted by the bin of the step they end, are the cost per bin of
// timebins.txt (none before the first bins are set).
ActiveSet Integrator::mark_active() {
  const std::size_t n = particles_.size(), n_gas = particles_.count_gas();
  active_.resize(n);
  std::array<long long, integrate::Timeline::kMaxBin + 1> active_per_bin{};
  long long* per_bin = active_per_bin.data();
#pragma omp parallel for schedule(static) reduction(+ : per_bin[:integrate::Timeline::kMaxBin + 1]) \
    if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    active_[i] = step_ended(i);
    if (active_[i]) ++per_bin[particles_.time_bin[i]];
  }
  MPI_Allreduce(MPI_IN_PLACE, active_per_bin.data(), static_cast<int>(active_per_bin.size()), MPI_LONG_LONG,
                MPI_SUM, comm_);
  active_total_ = 0;
  for (std::size_t k = 0; k < active_per_bin.size(); ++k) {
    active_total_ += active_per_bin[k];
    if (steps_begun_) forces_per_bin_[k] += active_per_bin[k];
  }
  all_active_ = active_total_ == static_cast<long long>(total_particles_);
  Hydro& hydro = forces_.hydro();
  hydro.predict_dt_of.assign(n_gas, 0.0);
  hydro.step_of.clear();  // the viscosity limiter's steps: each particle's own once it has one
  if (steps_begun_) {
    hydro.step_of.resize(n_gas);
#pragma omp parallel for schedule(static) if (n_gas >= kThreadedLoopFrom)
    for (std::size_t i = 0; i < n_gas; ++i) {
      hydro.predict_dt_of[i] = timeline_.time(ti_current_) - mid_step_time(i);
      hydro.step_of[i] = static_cast<double>(integrate::Timeline::bin_ticks(particles_.time_bin[i])) * timeline_.tick();
    }
  }
  return {active_, all_active_, active_total_};
}

Integrator::Ticks Integrator::next_step_end_tick() {
  Ticks local = timeline_.end();
  const std::size_t n = particles_.size();
#pragma omp parallel for schedule(static) reduction(min : local) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i)
    local = std::min(local, particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]));
  Ticks ti_next = local;
  MPI_Allreduce(&local, &ti_next, 1, MPI_INT64_T, MPI_MIN, comm_);
  ended_without_forces_ = false;
  return ti_next;
}

// The next output's tick (the timeline's end when none is left): snapshots between step ends
// are written there, every particle drifted to it (Gadget-2 run.c).
Integrator::Ticks Integrator::next_output_tick() const {
  return outputs_.done() ? timeline_.end() : timeline_.ticks_at_or_after(outputs_.next_time());
}

// A stop inside the step, at a snapshot's or a source's tick before the step end: it shortens
// no one's step.
void Integrator::stop_at(Ticks ti) {
  drift(timeline_.time(ti) - time_);
  time_ = timeline_.time(ti);
  ti_current_ = ti;
}

void Integrator::end_step_without_forces() {
  ended_without_forces_ = true;
  active_.assign(particles_.size(), 0);
  active_total_ = 0;
  all_active_ = false;
}

// TimeMax exactly at the timeline's end (the loop stops there).
void Integrator::drift_to_step_end(Ticks ti_next, double time_before) {
  const double t_next = step_end_time(ti_next);
  drift(t_next - time_);
  time_ = t_next;
  ti_current_ = ti_next;
  forces_.hydro().step = t_next - time_before;
}

double Integrator::step_end_time(Ticks ti_next) const {
  return ti_next == timeline_.end() ? timestep_.time_max() : timeline_.time(ti_next);
}

// Closing half kicks: from each active particle's mid-step to now (Springel 2005 eq. 23).
void Integrator::close_steps() {
  ScopedTimer timer(timers_.kick);
  const std::size_t n = particles_.size();
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i)
    if (active_[i]) half_kick(i, time_ - mid_step_time(i));
  double heating = 0, work = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (active_[i]) add_half_kick_energy(i, time_ - mid_step_time(i), heating, work);
  std::array<double, 2> sums{heating, work};
  MPI_Allreduce(MPI_IN_PLACE, sums.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
  energy_.sph_heating += sums[0];
  energy_.external_work += sums[1];
  forces_.sync_internal_energy(particles_);
}

// What a snapshot shows with individual steps (Gadget-2 io.c): each particle's velocity and
// entropy predicted from its mid-step to now with its last accelerations and rates (a
// particle whose step ends now has had its closing kick already); the store is unchanged.
void Integrator::predict_for_output(std::size_t i, Vec3& velocity, double& internal_energy) const {
  if (step_ended(i)) return;
  velocity = predicted_velocity(i);
  if constexpr (config::Eos::entropy_evolves)
    if (particles_.type[i] == kGasType && forces_.hydro().have_entropy) {
      const double entropy = particles_.entropy[i] + particles_.entropy_rate[i] * (time_ - mid_step_time(i));
      internal_energy = config::Eos::u_from_entropy(entropy, particles_.density[i]);
    }
}

std::vector<long long> Integrator::bin_counts() const {
  std::vector<long long> counts(integrate::Timeline::kMaxBin + 1, 0);
  long long* per_bin = counts.data();
  const std::size_t n = particles_.size();
#pragma omp parallel for schedule(static) reduction(+ : per_bin[:integrate::Timeline::kMaxBin + 1]) \
    if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) ++per_bin[particles_.time_bin[i]];
  MPI_Allreduce(MPI_IN_PLACE, counts.data(), static_cast<int>(counts.size()), MPI_LONG_LONG, MPI_SUM, comm_);
  return counts;
}

int Integrator::wake_up(std::size_t i, int wanted, Ticks next_sync, double& heating, double& work) {
  // The opening half kick gave a dt_old / 2 of the step; this one adds a (t - t_mid), so that
  // the step's kicks total a (t - t_begin), the time that passed (Durier & Dalla Vecchia 2012
  // section 3). Old bin kMaxBin: the smallest bin from `wanted` of which ti is a boundary.
  const double half = time_ - mid_step_time(i);
  half_kick(i, half);
  add_half_kick_energy(i, half, heating, work);
  return integrate::Timeline::allowed_bin(ti_current_, integrate::Timeline::kMaxBin, wanted, next_sync);
}

// One particle's half kick of length `half`: v and the entropy at the rates of its last force
// computation, as its acceleration. The kicks of a step run on the threads; their energy
// (add_half_kick_energy) is summed after them on one, in the particles' order, so that the
// energy log does not depend on the thread count.
void Integrator::half_kick(std::size_t i, double half) {
  frame_.kick(particles_.velocity[i], particles_.position[i],
              particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i], half);
  if constexpr (config::Eos::entropy_evolves)
    if (particles_.type[i] == kGasType) particles_.entropy[i] += particles_.entropy_rate[i] * half;
}

// The gas particle's share of the SPH heating and of the work against P_ext in that kick
// (docs/physics.md, "Energy budget").
void Integrator::add_half_kick_energy(std::size_t i, double half, double& heating, double& work) const {
  if (particles_.type[i] != kGasType) return;
  heating += particles_.mass[i] * particles_.heating_rate[i] * half;
  work += particles_.mass[i] * particles_.external_work_rate[i] * half;
}

// New bins and opening half kicks of the particles whose step ended now (all at the start)
// and of those a source woke: the criteria of particle_timestep (the signal speed raised by a
// kick of now, src/run/sources.cpp), at most MaxSizeTimestep, a larger bin only where ti is
// its boundary, no step past TimeMax; with TimestepLimiter 1, after a force computation, at
// most 2 bins above the gas neighbours' (and inactive neighbours woken to begin a step now).
void Integrator::begin_steps() {
  ScopedTimer timer(timers_.kick);
  const Ticks next_sync = timeline_.end();  // TimeMax (outputs are written between step ends)
  if (next_sync <= ti_current_) return;  // at TimeMax: no step begins
  const std::size_t n = particles_.size();
  const auto woken_by_source = [&](std::size_t i) { return source_woken_.size() == n && source_woken_[i] != 0; };
  // The criteria on the threads, with the smallest of the lowest index (as one thread finds
  // it) for the floor's check; each particle's wanted bin (kMaxBin + 1 at most) in `bin`.
  double smallest = timestep_.max_step();
  std::size_t limiting = n;
  std::vector<double> wanted(n, 0.0);
  std::vector<std::uint8_t> bin(particles_.time_bin.begin(), particles_.time_bin.end());
  std::vector<std::uint8_t> begins(n, 0);
#pragma omp parallel if (n >= kThreadedLoopFrom)
  {
    double own_smallest = timestep_.max_step();
    std::size_t own_limiting = n;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      if (!step_ended(i) && !woken_by_source(i)) continue;
      begins[i] = 1;
      const double criterion = criterion_timestep(i);
      wanted[i] = floored(criterion);
      bin[i] = static_cast<std::uint8_t>(timeline_.bin_for(wanted[i]));
      if (criterion < own_smallest) { own_smallest = criterion; own_limiting = i; }
    }
#pragma omp critical
    if (own_smallest < smallest || (own_smallest == smallest && own_limiting < limiting)) {
      smallest = own_smallest;
      limiting = own_limiting;
    }
  }
  check_min_step(smallest, limiting);
  double heating = 0, work = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!begins[i]) continue;
    const int wanted_bin = bin[i];
    if (wanted_bin > integrate::Timeline::kMaxBin) {
      const Vec3 x = particles_.position[i];
      throw Error("time step " + fmt(wanted[i]) + " of particle ID " + std::to_string(particles_.id[i]) + " at (" +
                  fmt(x.x) + ", " + fmt(x.y) + ", " + fmt(x.z) + ") at t = " + fmt(time_) +
                  " is below the timeline's smallest, MaxSizeTimestep / 2^" +
                  std::to_string(integrate::Timeline::kMaxBin) + "; set MinSizeTimestep to stop such runs sooner");
    }
    if (woken_by_source(i)) {  // inside its step (sources.cpp wakes no other)
      bin[i] = static_cast<std::uint8_t>(wake_up(i, wanted_bin, next_sync, heating, work));
    } else {
      const int old_bin = steps_begun_ ? particles_.time_bin[i] : integrate::Timeline::kMaxBin;
      bin[i] = static_cast<std::uint8_t>(integrate::Timeline::allowed_bin(ti_current_, old_bin, wanted_bin, next_sync));
    }
  }
  source_woken_.clear();
  // Saitoh & Makino's limiter: smaller bins for the gas beginning a step, wake-ups of the
  // inactive (src/run/timestep_limiter.cpp), from the pairs of this tick's force computation.
  if (timestep_.limited() && !ended_without_forces_) limit_bins(bin, begins, next_sync, heating, work);
  const auto opening_half = [&](std::size_t i) {
    return timeline_.time(ti_current_ + integrate::Timeline::bin_ticks(bin[i]) / 2) - time_;
  };
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    if (!begins[i]) continue;
    particles_.time_bin[i] = bin[i];
    particles_.step_begin[i] = ti_current_;
    half_kick(i, opening_half(i));
  }
  for (std::size_t i = 0; i < n; ++i)
    if (begins[i]) add_half_kick_energy(i, opening_half(i), heating, work);
  std::array<double, 2> sums{heating, work};
  MPI_Allreduce(MPI_IN_PLACE, sums.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
  energy_.sph_heating += sums[0];
  energy_.external_work += sums[1];
  steps_begun_ = true;
}

void Integrator::begin_run(bool steps_begun) {
  ti_current_ = timeline_.ticks_at_or_after(time_);
  steps_begun_ = steps_begun;
}

void Integrator::mark_all_active() {
  active_total_ = static_cast<long long>(total_particles_);
  all_active_ = true;
}

std::string Integrator::log_bins(RunLog& log) {
  const std::vector<long long> counts = bin_counts();
  if (all_active_) {
    log.time_bins(time_, counts, forces_per_bin_);
    forces_per_bin_.fill(0);
  }
  return RunLog::bin_line(counts, active_total_, static_cast<long long>(total_particles_));
}

}  // namespace gcturb::run
