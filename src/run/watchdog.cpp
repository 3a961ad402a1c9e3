#include "run/watchdog.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.hpp"
#include "run/run_helpers.hpp"
#include "sph/external_pressure.hpp"

namespace gcturb::run {

namespace {

// The reduction of one check: sums, then (value, rank) pairs maximised with the lowest rank
// on ties, so that every rank knows which rank holds the particle to name.
enum Slot : int {
  kKinetic, kPotential, kFrame, kThermal, kNonFinite,                       // summed
  kSoundSpeed, kSoundSpeedRank, kCandidate, kCandidateRank, kFastest, kFastestRank, kBad, kBadRank,  // pairs
  kStartSpeed, kStartSpeedRank, kSlots
};
constexpr int kFirstPair = kSoundSpeed;

void reduce_slots(void* in, void* inout, int* len, MPI_Datatype*) {
  const double* a = static_cast<const double*>(in);
  double* b = static_cast<double*>(inout);
  for (int base = 0; base + kSlots <= *len; base += kSlots) {
    for (int k = 0; k < kFirstPair; ++k) b[base + k] += a[base + k];
    for (int k = kFirstPair; k < kSlots; k += 2)
      if (a[base + k] > b[base + k] || (a[base + k] == b[base + k] && a[base + k + 1] < b[base + k + 1])) {
        b[base + k] = a[base + k];
        b[base + k + 1] = a[base + k + 1];
      }
  }
}

// Six significant digits: a watchdog message quotes a dozen numbers.
template <class T>
std::string brief(const T& x) { return run_detail::fmt(x, 6); }

bool finite(const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// The speed gravity can give particle i: v^2 = 2 max(|Phi|, |g| r), the escape speed of a point
// mass either way; |g| r (r from the origin, the external potentials' centre) bounds it where
// the potential's zero is not at infinity (the NSC's logarithmic potential: thesis eq. 4.3).
double gravity_speed2(const ParticleStore& p, std::size_t i) {
  return 2 * std::max(std::abs(p.potential[i]), norm(p.gravity_acceleration[i]) * norm(p.position[i]));
}

// The message of the rank that holds the particle, on every rank.
std::string from_rank(const std::string& message, int owner, MPI_Comm comm) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  int size = rank == owner ? static_cast<int>(message.size()) : 0;
  MPI_Bcast(&size, 1, MPI_INT, owner, comm);
  std::string text = rank == owner ? message : std::string(static_cast<std::size_t>(size), ' ');
  MPI_Bcast(text.data(), size, MPI_CHAR, owner, comm);
  return text;
}

}  // namespace

WatchdogSettings WatchdogSettings::from_params(const params::ParameterSet& p) {
  WatchdogSettings s;
  s.on = p.integer("WatchdogOn") != 0;
  s.energy_tolerance = p.real("WatchdogEnergyTolerance");
  s.speed_factor = p.real("WatchdogSpeedFactor");
  return s;
}

Watchdog::Watchdog(WatchdogSettings settings, const config::Potential& potential, const config::Frame& frame,
                   const config::ExternalPressure& external_pressure)
    : settings_(settings), potential_(potential), frame_(frame), external_pressure_(external_pressure) {
  MPI_Op_create(&reduce_slots, 1, &reduce_op_);
}

Watchdog::~Watchdog() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized && reduce_op_ != MPI_OP_NULL) MPI_Op_free(&reduce_op_);
}

void Watchdog::save(io::RestartWriter& w) const {
  for_each_carried(*this, [&](const char* name, const auto& v) { w.value(std::string("watchdog.") + name, v); });
}

void Watchdog::load(io::RestartReader& r) {
  for_each_carried(*this, [&](const char* name, auto& v) { r.value(std::string("watchdog.") + name, v); });
}

// The particle, its speed and what changed its velocity in the step: |a| dt of gravity (self
// and external), of the SPH force split into the gas's own pressure and viscosity and P_ext
// (by their shares of the particle's own pressure factor f (P/rho^2 - P_ext/rhot^2), which
// carries the force on a particle without neighbours on all sides), and the injection's kick.
std::string Watchdog::describe(const ParticleStore& particles, std::size_t i, double dt, double kick) const {
  const Vec3& x = particles.position[i];
  const Vec3& v = particles.velocity[i];
  const Vec3 vin = frame_.inertial_velocity(v, x);
  std::string s = "particle ID " + std::to_string(particles.id[i]) + " (" + kTypeNames[particles.type[i]] +
                  ") at " + brief(x) + ", speed " + brief(norm(vin)) +
                  (config::Frame::present ? " in the inertial frame (" + brief(norm(v)) + " in the rotating frame)" : "") +
                  ", escape speed sqrt(2 max(|Phi|, |g| r)) " + brief(std::sqrt(gravity_speed2(particles, i)));
  const double gravity = norm(particles.gravity_acceleration[i]) * dt;
  double hydro = 0, pext = 0;
  if (i < particles.count_gas()) {
    const double a_hydro = norm(particles.hydro_acceleration[i]) * dt;
    const double rho = particles.density[i], f = particles.grad_h_factor[i];
    const double own = rho > 0 ? std::abs(f * particles.pressure[i] / (rho * rho)) : 0.0;
    const double ext = rho > 0 ? std::abs(sph::external_pressure_factor<config::Eos>(external_pressure_, f, rho,
                                                                                       particles.entropy[i]))
                               : 0.0;
    const double share = own + ext > 0 ? ext / (own + ext) : 0.0;
    hydro = a_hydro * (1 - share);
    pext = a_hydro * share;
    s += ", h " + brief(particles.smoothing_length[i]) + ", density " + brief(rho);
  }
  const std::array<std::pair<const char*, double>, 4> terms = {
      {{"gravity", gravity}, {"hydro", hydro}, {"P_ext", pext}, {"kick", kick}}};
  const auto* top = &terms[0];
  for (const auto& t : terms)
    if (!(t.second <= top->second)) top = &t;  // a NaN term is the one to name
  s += "; velocity change this step: gravity " + brief(gravity) + ", hydro " + brief(hydro) + ", P_ext " + brief(pext) +
       ", kick " + brief(kick) + "; dominant term: " + top->first;
  return s;
}

void Watchdog::check(const ParticleStore& particles, const WatchdogSources& sources, long step, double time,
                     double dt, MPI_Comm comm, RunLog* log) {
  if (!settings_.on) return;
  using Eos = config::Eos;
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::size_t n = particles.size(), n_gas = particles.count_gas();
  const double factor2 = settings_.speed_factor * settings_.speed_factor;
  const bool injected = sources.injected_turbulence != previous_turbulence_;
  const double kick = injected ? sources.last_kick_speed : 0.0;
  const bool first = !have_previous_;

  // The one pass: energies, the non-finite, the fastest particle beyond F x its escape speed.
  std::array<double, kSlots> local{};
  std::size_t first_bad = n, candidate = n, fastest = n;
  double candidate_speed2 = -1, fastest_speed2 = -1, sound_speed = 0, start_speed = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = particles.position[i];
    const Vec3& v = particles.velocity[i];
    const bool gas = i < n_gas;
    if (!finite(x) || !finite(v) || (gas && !std::isfinite(particles.entropy[i]))) {
      local[kNonFinite] += 1;
      if (first_bad == n) first_bad = i;
      continue;
    }
    const double m = particles.mass[i], phi = particles.potential[i];
    // Self-gravity counts each pair once (1/2), the external potential each particle once,
    // as RunControl::energy_budget (energy.txt column 3).
    double phi_external = 0;
    if constexpr (!config::self_gravity) phi_external = phi;
    else if constexpr (config::Potential::present) phi_external = potential_.potential(x);
    local[kKinetic] += 0.5 * m * norm2(v);
    local[kPotential] += 0.5 * m * (phi - phi_external) + m * phi_external;
    if constexpr (config::Frame::present) local[kFrame] += m * frame_.potential(x);
    if (gas) {
      local[kThermal] += m * particles.internal_energy[i];  // isothermal: sum m c_s^2, in the scale only
      if (particles.density[i] > 0 && particles.pressure[i] > 0)
        sound_speed = std::max(sound_speed, Eos::sound_speed(particles.pressure[i], particles.density[i]));
    }
    const double speed2 = norm2(frame_.inertial_velocity(v, x));
    if (speed2 > fastest_speed2) { fastest_speed2 = speed2; fastest = i; }
    if (first) {
      // The speed before this step, |v| less what the step's forces and kick added, of the
      // particles it changed little: |a| dt is the end of the step's, and a runaway's a changes
      // within the step (the far particle of docs/physics.md "External pressure": by a third).
      const double speed = std::sqrt(speed2);
      const double change = (norm(particles.gravity_acceleration[i]) + (gas ? norm(particles.hydro_acceleration[i]) : 0.0)) * dt + kick;
      if (change <= 0.5 * speed) start_speed = std::max(start_speed, speed - change);
    }
    if (speed2 > candidate_speed2 && speed2 > factor2 * 2 * std::abs(phi) &&
        speed2 > factor2 * gravity_speed2(particles, i)) {  // the cheap test first: |g| r only for the fast
      candidate_speed2 = speed2;
      candidate = i;
    }
  }
  const double me = static_cast<double>(rank);
  local[kSoundSpeed] = sound_speed;
  local[kCandidate] = candidate < n ? std::sqrt(candidate_speed2) : -1.0;
  local[kFastest] = fastest < n ? std::sqrt(fastest_speed2) : -1.0;
  local[kBad] = first_bad < n ? 1.0 : 0.0;
  local[kStartSpeed] = start_speed;
  local[kSoundSpeedRank] = local[kCandidateRank] = local[kFastestRank] = local[kBadRank] = local[kStartSpeedRank] = me;
  std::array<double, kSlots> all{};
  MPI_Allreduce(local.data(), all.data(), kSlots, MPI_DOUBLE, reduce_op_, comm);

  previous_turbulence_ = sources.injected_turbulence;
  max_sound_speed_ = std::max(max_sound_speed_, all[kSoundSpeed]);
  max_kick_speed_ = std::max(max_kick_speed_, sources.last_kick_speed);
  if (first) start_speed_ = all[kStartSpeed];
  const std::string where = "watchdog: step " + std::to_string(step) + ", t = " + brief(time) + ": ";
  const std::string keeps = ". The run stops here; the snapshots and restart sets written so far are kept";
  auto trip = [&](int owner, const std::string& own_text, const std::string& tail) {
    const std::string text = where + from_rank(own_text, owner, comm) + tail + keeps;
    if (log) log->info(text);
    throw Error(text);
  };

  // (c) NaN or Inf.
  if (all[kNonFinite] > 0) {
    std::string own;
    if (first_bad < n) {
      const std::size_t i = first_bad;
      const bool gas = i < n_gas;
      std::string fields;
      if (!finite(particles.position[i])) fields += " position " + brief(particles.position[i]);
      if (!finite(particles.velocity[i])) fields += " velocity " + brief(particles.velocity[i]);
      if (gas && !std::isfinite(particles.entropy[i])) fields += " entropy " + brief(particles.entropy[i]);
      own = brief(all[kNonFinite]) + " particles have a non-finite position, velocity or entropy; the first: particle ID " +
            std::to_string(particles.id[i]) + " (" + kTypeNames[particles.type[i]] + "):" + fields +
            "; its accelerations: gravity " + brief(particles.gravity_acceleration[i]) +
            (gas ? ", hydro " + brief(particles.hydro_acceleration[i]) + ", density " + brief(particles.density[i]) +
                       ", h " + brief(particles.smoothing_length[i])
                 : std::string());
    }
    trip(static_cast<int>(all[kBadRank]), own, " (WatchdogOn 0 turns the watchdog off)");
  }

  // (b) The speed limit.
  const double floor_speed = std::max({max_sound_speed_, max_kick_speed_, start_speed_});
  if (settings_.speed_factor > 0 && all[kCandidate] > settings_.speed_factor * floor_speed) {
    const int owner = static_cast<int>(all[kCandidateRank]);
    std::string own;
    if (rank == owner) {
      const double v_esc = std::sqrt(gravity_speed2(particles, candidate));
      own = describe(particles, candidate, dt, kick) + ". The limit: WatchdogSpeedFactor " + brief(settings_.speed_factor) +
            " x max(escape speed " + brief(v_esc) + ", largest sound speed " + brief(max_sound_speed_) +
            ", largest kick " + brief(max_kick_speed_) +
            ", largest speed at the start " + brief(start_speed_) + ") = " +
            brief(settings_.speed_factor * std::max(v_esc, floor_speed)) + " (code units)";
    }
    trip(owner, own, " (WatchdogSpeedFactor 0 turns this check off)");
  }

  // (a) The energy budget of the step.
  const double energy = all[kKinetic] + all[kPotential] + all[kFrame] + (Eos::isothermal ? 0.0 : all[kThermal]);
  const double budget = sources.injected_turbulence + sources.injected_outflow - sources.external_work -
                        (Eos::isothermal ? sources.sph_heating : 0.0);
  const double scale = all[kKinetic] + std::abs(all[kPotential]) + std::abs(all[kFrame]) + all[kThermal];
  if (settings_.energy_tolerance > 0 && have_previous_) {  // against the last check, whatever steps lie between
    const double change = energy - previous_energy_, accounted = budget - previous_sources_;
    const double residual = change - accounted;
    if (!(std::abs(residual) <= settings_.energy_tolerance * scale)) {
      const int owner = static_cast<int>(all[kFastestRank]);
      const std::string own = rank == owner && fastest < n ? "the fastest: " + describe(particles, fastest, dt, kick) : "";
      trip(owner,
           "the energy changed by " + brief(change) + " since the last check, but the modules account for " + brief(accounted) +
               " (turbulence, outflow, SPH heating, work against P_ext: energy.txt columns 30, 31, 33, 34); the "
               "residual " + brief(residual) + " is " + brief(std::abs(residual) / scale) + " of the energy scale " +
               brief(scale) + " (E_kin + |E_pot| + |E_frame| + E_int), above WatchdogEnergyTolerance " + brief(settings_.energy_tolerance) + "; " + own,
           "");
    }
  }
  have_previous_ = true;
  previous_energy_ = energy;
  previous_sources_ = budget;
}

}  // namespace gcturb::run
