// Individual (hierarchical) time steps, Gadget-2's scheme (Springel 2005 section 5): each
// particle kicks and computes forces on its own power-of-two step (integrate/timeline.hpp);
// every particle is drifted to every step end. Between its half kicks a particle's velocity
// is the one half its step ahead of its step's beginning (the leapfrog's mid-step velocity),
// which is also what drifts it; SPH predicts v and A of every gas particle to the force time
// from there (hydro_stage.cpp), so inactive neighbours enter with predicted values and
// their last h, rho, f and P.
//
// One step: drift all to the next step end of any particle, stopping at the snapshots' and the
// sources' times on the way (src/run/sources.cpp); forces of the active particles (those whose
// step ends there), their closing half kicks, the sources due then; at a full synchronisation
// the statistics (src/run/time_loop.cpp); then the new bins and opening half kicks of the
// particles whose step ended and of those a source woke (begin_steps). A source that wakes
// particles ends the step at its tick, with no forces.
#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "run/run_helpers.hpp"
#include "run/simulation.hpp"

namespace gcturb {

using run_detail::fmt;
using run_detail::ScopedTimer;
using Ticks = integrate::Timeline::Ticks;

bool Simulation::step_ended(std::size_t i) const {
  return !steps_begun_ ||
         particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]) == ti_current_;
}

// The middle of particle i's current step, where its velocity is between its half kicks.
double Simulation::mid_step_time(std::size_t i) const {
  return timeline_.time(particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]) / 2);
}

Vec3 Simulation::predicted_velocity(std::size_t i) const {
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
run::ActiveSet Simulation::mark_active() {
  const std::size_t n = particles_.size(), n_gas = particles_.count_gas();
  active_.assign(n, 0);
  std::array<long long, integrate::Timeline::kMaxBin + 1> active_per_bin{};
  for (std::size_t i = 0; i < n; ++i)
    if (step_ended(i)) {
      active_[i] = 1;
      ++active_per_bin[particles_.time_bin[i]];
    }
  MPI_Allreduce(MPI_IN_PLACE, active_per_bin.data(), static_cast<int>(active_per_bin.size()), MPI_LONG_LONG,
                MPI_SUM, comm_);
  active_total_ = 0;
  for (std::size_t k = 0; k < active_per_bin.size(); ++k) {
    active_total_ += active_per_bin[k];
    if (steps_begun_) forces_per_bin_[k] += active_per_bin[k];
  }
  all_active_ = active_total_ == static_cast<long long>(total_particles_);
  run::Hydro& hydro = forces_.hydro();
  hydro.predict_dt_of.assign(n_gas, 0.0);
  hydro.step_of.clear();  // the viscosity limiter's steps: each particle's own once it has one
  if (steps_begun_) {
    hydro.step_of.resize(n_gas);
    for (std::size_t i = 0; i < n_gas; ++i) {
      hydro.predict_dt_of[i] = timeline_.time(ti_current_) - mid_step_time(i);
      hydro.step_of[i] = static_cast<double>(integrate::Timeline::bin_ticks(particles_.time_bin[i])) * timeline_.tick();
    }
  }
  return {active_, all_active_, active_total_};
}

double Simulation::hierarchical_step() {
  Ticks local = timeline_.end();
  for (std::size_t i = 0; i < particles_.size(); ++i)
    local = std::min(local, particles_.step_begin[i] + integrate::Timeline::bin_ticks(particles_.time_bin[i]));
  Ticks ti_next = local;
  MPI_Allreduce(&local, &ti_next, 1, MPI_INT64_T, MPI_MIN, comm_);
  // TimeMax exactly at the timeline's end (the loop stops there).
  const double time_before = time_;

  // Snapshots and sources before the step end act at their own times, every particle drifted
  // to them (Gadget-2 run.c for the snapshots): they do not shorten anyone's step, unless a
  // source wakes particles. Those at the step end come after the closing kicks (sources) and
  // after the sources (write_outputs_due).
  ended_without_forces_ = false;
  for (;;) {
    const integrate::OutputSchedule& outputs = control_.outputs();
    const Ticks ti_out = outputs.done() ? timeline_.end() : timeline_.ticks_at_or_after(outputs.next_time());
    const Ticks ti_source = next_source_tick();
    const Ticks ti = std::min(ti_out, ti_source);
    if (ti >= ti_next) break;
    drift(timeline_.time(ti) - time_);
    time_ = timeline_.time(ti);
    ti_current_ = ti;
    if (ti_source == ti && apply_sources_now()) {
      ti_next = ti;
      ended_without_forces_ = true;
    }
    if (ti_out == ti) {
      write_snapshot();
      control_.outputs().advance();
    }
    if (ended_without_forces_) {
      control_.log().begin_step(step_, time_before, time_ - time_before);
      active_.assign(particles_.size(), 0);
      active_total_ = 0;
      all_active_ = false;
      return time_ - time_before;
    }
  }
  const double t_next = ti_next == timeline_.end() ? timestep_.time_max() : timeline_.time(ti_next);
  const double dt = t_next - time_before;
  control_.log().begin_step(step_, time_before, dt);
  drift(t_next - time_);
  time_ = t_next;
  ti_current_ = ti_next;
  forces_.hydro().step = dt;
  compute_forces();  // marks the active particles and counts them per bin (mark_active)

  {
    // Closing half kicks: from each active particle's mid-step to now (Springel 2005 eq. 23).
    ScopedTimer timer(timers_.kick);
    const std::size_t n_gas = particles_.count_gas();
    double heating = 0, work = 0;
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      if (!active_[i]) continue;
      half_kick(i, time_ - mid_step_time(i), n_gas, heating, work);
    }
    std::array<double, 2> sums{heating, work};
    MPI_Allreduce(MPI_IN_PLACE, sums.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
    energy_.sph_heating += sums[0];
    energy_.external_work += sums[1];
    forces_.sync_internal_energy(particles_);
  }
  if (sources_due_now()) {
    apply_sources_now();
  } else {
    source_woken_.clear();  // of a source inside the step: the particles may have moved ranks
  }
  return dt;
}

// What a snapshot shows with individual steps (Gadget-2 io.c): each particle's velocity and
// entropy predicted from its mid-step to now with its last accelerations and rates (a
// particle whose step ends now has had its closing kick already); the store is unchanged.
ParticleStore Simulation::predicted_particles() const {
  ParticleStore p = particles_;
  const std::size_t n_gas = p.count_gas();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (step_ended(i)) continue;
    const double since_mid = time_ - mid_step_time(i);
    p.velocity[i] = predicted_velocity(i);
    if constexpr (config::Eos::entropy_evolves)
      if (i < n_gas && forces_.hydro().have_entropy) {
        p.entropy[i] += p.entropy_rate[i] * since_mid;
        p.internal_energy[i] = config::Eos::u_from_entropy(p.entropy[i], p.density[i]);
      }
  }
  return p;
}

std::vector<long long> Simulation::bin_counts() const {
  std::vector<long long> counts(integrate::Timeline::kMaxBin + 1, 0);
  for (std::size_t i = 0; i < particles_.size(); ++i) ++counts[particles_.time_bin[i]];
  MPI_Allreduce(MPI_IN_PLACE, counts.data(), static_cast<int>(counts.size()), MPI_LONG_LONG, MPI_SUM, comm_);
  return counts;
}

int Simulation::wake_up(std::size_t i, int wanted, Ticks next_sync, double& heating, double& work) {
  // The opening half kick gave a dt_old / 2 of the step; this one adds a (t - t_mid), so that
  // the step's kicks total a (t - t_begin), the time that passed (Durier & Dalla Vecchia 2012
  // section 3). Old bin kMaxBin: the smallest bin from `wanted` of which ti is a boundary.
  half_kick(i, time_ - mid_step_time(i), particles_.count_gas(), heating, work);
  return integrate::Timeline::allowed_bin(ti_current_, integrate::Timeline::kMaxBin, wanted, next_sync);
}

// One particle's half kick of length `half`: v, the entropy, and its share of the SPH heating
// and the work against P_ext (docs/physics.md, "Energy budget"), at the rates of its last
// force computation, as its acceleration.
void Simulation::half_kick(std::size_t i, double half, std::size_t n_gas, double& heating, double& work) {
  frame_.kick(particles_.velocity[i], particles_.position[i],
              particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i], half);
  if (i >= n_gas) return;
  if constexpr (config::Eos::entropy_evolves) particles_.entropy[i] += particles_.entropy_rate[i] * half;
  heating += particles_.mass[i] * particles_.heating_rate[i] * half;
  work += particles_.mass[i] * particles_.external_work_rate[i] * half;
}

// New bins and opening half kicks of the particles whose step ended now (all at the start)
// and of those a source woke: the criteria of particle_timestep (the signal speed raised by a
// kick of now, src/run/sources.cpp), at most MaxSizeTimestep, a larger bin only where ti is
// its boundary, no step past TimeMax; with TimestepLimiter 1, after a force computation, at
// most 2 bins above the gas neighbours' (and inactive neighbours woken to begin a step now).
void Simulation::begin_steps() {
  ScopedTimer timer(timers_.kick);
  const Ticks next_sync = timeline_.end();  // TimeMax (outputs are written between step ends)
  if (next_sync <= ti_current_) return;  // at TimeMax: no step begins
  const std::size_t n = particles_.size(), n_gas = particles_.count_gas();
  double smallest = timestep_.max_step();
  std::size_t limiting = n;
  std::vector<double> wanted(n, 0.0);
  const auto woken_by_source = [&](std::size_t i) { return source_woken_.size() == n && source_woken_[i] != 0; };
  for (std::size_t i = 0; i < n; ++i) {
    if (!step_ended(i) && !woken_by_source(i)) continue;
    wanted[i] = particle_timestep(i);
    if (wanted[i] < smallest) { smallest = wanted[i]; limiting = i; }
  }
  check_min_step(smallest, limiting);
  double heating = 0, work = 0;
  std::vector<std::uint8_t> bin(particles_.time_bin.begin(), particles_.time_bin.end());
  std::vector<std::uint8_t> begins(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!step_ended(i) && !woken_by_source(i)) continue;
    const int wanted_bin = timeline_.bin_for(wanted[i]);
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
    begins[i] = 1;
  }
  source_woken_.clear();
  // Saitoh & Makino's limiter: smaller bins for the gas beginning a step, wake-ups of the
  // inactive (src/run/timestep_limiter.cpp), from the pairs of this tick's force computation.
  if (timestep_.limited() && !ended_without_forces_) limit_bins(bin, begins, next_sync, heating, work);
  for (std::size_t i = 0; i < n; ++i) {
    if (!begins[i]) continue;
    particles_.time_bin[i] = bin[i];
    particles_.step_begin[i] = ti_current_;
    const double half = timeline_.time(ti_current_ + integrate::Timeline::bin_ticks(bin[i]) / 2) - time_;
    half_kick(i, half, n_gas, heating, work);
  }
  std::array<double, 2> sums{heating, work};
  MPI_Allreduce(MPI_IN_PLACE, sums.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
  energy_.sph_heating += sums[0];
  energy_.external_work += sums[1];
  steps_begun_ = true;
}

}  // namespace gcturb
