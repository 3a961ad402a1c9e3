// The SPH stage of the force pipeline (docs/physics.md; thesis section 2.2):
// Gadget-2's entropy formulation on the library in src/sph, under MPI through the halo of
// sph::GhostExchange. ForcePipeline::compute() calls it before gravity, so that the
// velocities and entropies it predicts to the force time use the previous accelerations.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "domain/collective_error.hpp"
#include "domain/exact_sum.hpp"
#include "run/run_helpers.hpp"
#include "run/force_pipeline.hpp"
#include "sph/neighbour_tree.hpp"
#include "sph/density.hpp"
#include "sph/forces.hpp"

namespace gcturb::run {

namespace {

// Runs f on every rank; an Error on any rank becomes the same Error on all (no rank is left
// waiting in the next collective).
template <class F>
void collectively(MPI_Comm comm, F&& f) {
  std::string message;
  try {
    f();
  } catch (const Error& e) {
    message = e.what();
  }
  domain::throw_if_any_rank(message, comm);
}

}  // namespace

void ForcePipeline::setup_hydro(const params::ParameterSet& params, const Units& units) {
  hydro_.parameters = sph::sph_parameters(params);
  hydro_.external_pressure = config::ExternalPressure::from_params(params, units);
  const bool periodic = params.integer("PeriodicBoundariesOn") != 0;
  // Periodic self-gravity needs the TreePM mesh: gravity::pm_from_parameters refuses it in
  // PMGRID = 0 builds.
  hydro_.box.periodic = periodic;
  hydro_.box.length = params.real3("BoxSize");
  if (periodic)
    for (int k = 0; k < 3; ++k)
      if (!(hydro_.box.length[static_cast<std::size_t>(k)] > 0))
        throw Error(params.where("BoxSize") + ": BoxSize: PeriodicBoundariesOn 1 needs a box side > 0 in x, y and z");
  hydro_.ghosts = sph::GhostExchange(hydro_.box, comm_);
  // The SPH passes use OpenMP's count (core/threads.hpp: OMP_NUM_THREADS, 1 when not set, for
  // a run); results do not depend on it.
  hydro_.threads = omp_get_max_threads();
}

void ForcePipeline::count_gas(const ParticleStore& particles) {
  auto local = static_cast<std::uint64_t>(std::count(particles.type.begin(), particles.type.end(), kGasType));
  MPI_Allreduce(&local, &hydro_.total_gas, 1, MPI_UINT64_T, MPI_SUM, comm_);
}

void ForcePipeline::compute_hydro(ParticleStore& particles, const ActiveSet& active_set, double time,
                                  bool pairs_only) {
  if (hydro_.total_gas == 0) return;
  using Kernel = config::Kernel;
  using Eos = config::Eos;
  sph::GasSet& gas = hydro_.gas;
  const std::size_t n_gas = particles.count_gas();

  // Inputs at the force time: the store holds v and A of the last half kick; Gadget-2
  // predicts both a further half step with the last accelerations.
  const double dt_pred = hydro_.predict_dt;
  auto load = [&] {
    sph::load_local_gas(particles, gas);
    // Individual steps: each particle from its own mid-step (src/run/hierarchy.cpp).
    const bool own = !hydro_.predict_dt_of.empty();
#pragma omp parallel for schedule(static) if (n_gas >= kThreadedLoopFrom)
    for (std::size_t i = 0; i < n_gas; ++i) {
      const double dt_i = own ? hydro_.predict_dt_of[i] : dt_pred;
      gas.velocity[i] += dt_i * (particles.gravity_acceleration[i] + particles.hydro_acceleration[i]);
      if (hydro_.have_entropy) gas.entropy[i] += dt_i * particles.entropy_rate[i];
    }
  };

  // Global quantities, so that no result depends on the rank count: the mean gas mass of
  // eq. 2.4, the gas's bounding box (the cap on h, and a first h when the ICs give none).
  // (The sum on one thread, in the particles' order: the same bits on any thread count.)
  std::array<double, 2> mass_count{};  // summed
  std::array<double, 6> bounds;         // -lo x y z, hi x y z: maximised
  bounds.fill(std::numeric_limits<double>::lowest());
  for (std::size_t i = 0; i < n_gas; ++i) mass_count[0] += particles.mass[i];
  double* bound = bounds.data();
#pragma omp parallel for schedule(static) reduction(max : bound[:6]) if (n_gas >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n_gas; ++i)
    for (std::size_t k = 0; k < 3; ++k) {
      bound[k] = std::max(bound[k], -particles.position[i][static_cast<int>(k)]);
      bound[3 + k] = std::max(bound[3 + k], particles.position[i][static_cast<int>(k)]);
    }
  mass_count[1] = static_cast<double>(n_gas);
  if (rank_invariant_) {  // the mean mass enters every h: the same bits on any rank count
    domain::ExactSum total;
    for (std::size_t i = 0; i < n_gas; ++i) total.add(particles.mass[i]);
    mass_count[0] = domain::exact_global_sums(std::span<domain::ExactSum>(&total, 1), comm_)[0];
    MPI_Allreduce(MPI_IN_PLACE, mass_count.data() + 1, 1, MPI_DOUBLE, MPI_SUM, comm_);
  } else {
    MPI_Allreduce(MPI_IN_PLACE, mass_count.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
  }
  MPI_Allreduce(MPI_IN_PLACE, bounds.data(), 6, MPI_DOUBLE, MPI_MAX, comm_);
  double volume = 1, diagonal2 = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double extent = hydro_.box.periodic ? hydro_.box.length[k] : bounds[3 + k] + bounds[k];
    volume *= extent;
    diagonal2 += extent * extent;
  }
  sph::DensityConfig dcfg = hydro_.parameters.density;
  dcfg.threads = hydro_.threads;
  dcfg.canonical_order = rank_invariant_;
  // Individual steps: the passes solve the active gas; the inactive keep h, rho, f, div v and
  // curl v from the store (their last solve) and enter as neighbours with those.
  const std::span<const std::uint8_t> active = active_set.first(n_gas);
  dcfg.active = active;
  dcfg.mean_mass = mass_count[0] / mass_count[1];
  // Open box: h never needs to exceed twice the diagonal of the gas (every particle is then
  // inside every kernel); periodic: the finder's limit, below the box side.
  if (!hydro_.box.periodic) dcfg.max_smoothing_length = 2.0 * std::sqrt(diagonal2);
  // First h for particles with none: the h of uniform gas of the mean density, the same
  // on every rank count (the grid's local estimate would not be).
  dcfg.initial_smoothing_length =
      volume > 0 ? std::cbrt(3.0 * dcfg.des_num_ngb * volume / (4.0 * std::numbers::pi * mass_count[1]))
                 : (diagonal2 > 0 ? std::sqrt(diagonal2) : 1.0);

  // Density with a halo wide enough for every local h (redone wider where one outgrew it).
  load();
  std::optional<sph::NeighbourTree> grid;
  // RankCountInvariant: the finder's keys in the global gas cube with ties by ID, so that its
  // searches return candidates in one global order (sph/neighbour_tree.hpp, KeyFrame).
  std::optional<sph::KeyFrame> frame;
  if (rank_invariant_) {
    frame.emplace();
    double side = 0;
    for (int k = 0; k < 3; ++k) {
      const double lower = hydro_.box.periodic ? 0.0 : -bounds[static_cast<std::size_t>(k)];
      frame->origin[k] = lower;
      side = std::max(side, hydro_.box.periodic ? hydro_.box.length[static_cast<std::size_t>(k)]
                                                : bounds[3 + static_cast<std::size_t>(k)] - lower);
    }
    frame->side = side > 0 ? side : 1.0;
  }
  sph::DensityReport density;
  hydro_.ghosts.import(gas, dcfg.initial_smoothing_length, active);
  for (int attempt = 0;; ++attempt) {
    collectively(comm_, [&] {
      if (frame) frame->id = gas.id;  // the ghosts' too: after every import
      grid.emplace(gas.position, hydro_.box, hydro_.threads, 32, 64, frame ? &*frame : nullptr);
      density = sph::compute_density<Kernel>(gas, *grid, dcfg, hydro_.lists);
    });
    if (hydro_.ghosts.margin_sufficient(gas)) break;
    if (attempt >= 20)
      throw Error("SPH: the halo of imported gas did not cover the smoothing lengths after 20 widenings");
    hydro_.ghosts.widen(gas);
    load();  // the same first h as the first attempt: results do not depend on the retries
    hydro_.ghosts.reimport(gas);
  }

  // Entropy formulation: A from u once the first density is known (Gadget-2's init.c).
  if (!hydro_.have_entropy) {
    for (std::size_t i = 0; i < n_gas; ++i)
      gas.entropy[i] = Eos::entropy_from_u(particles.internal_energy[i], gas.density[i]);
  }
  hydro_.ghosts.refresh(gas, hydro_.lists);
  if (pairs_only) {
    collectively(comm_, [&] { sph::find_force_partners(gas, hydro_.lists, *grid, active, hydro_.threads); });
    return;
  }

  sph::ForceConfig fcfg = hydro_.parameters.force;
  fcfg.threads = hydro_.threads;
  fcfg.canonical_order = rank_invariant_;
  // Gadget-2's viscosity limiter with the step that just ended (none before the first step).
  // Individual steps: the local particles' own steps; imported neighbours 0, so that a pair
  // with one takes the local particle's (their steps are not exchanged).
  if (hydro_.step_of.empty()) {
    hydro_.step_lengths.assign(gas.size(), hydro_.step);
  } else {
    hydro_.step_lengths.assign(hydro_.step_of.begin(), hydro_.step_of.end());
    hydro_.step_lengths.resize(gas.size(), 0.0);
  }
  fcfg.timestep = hydro_.step_lengths;
  fcfg.active = active;
  collectively(comm_, [&] {
    work_[1] += static_cast<double>(
        sph::compute_forces<Kernel, Eos>(gas, hydro_.lists, *grid, fcfg, hydro_.external_pressure).pairs);
  });

  sph::store_density(gas, particles);
  // The du/dt rates of the particles solved now; the inactive keep those of their last solve,
  // which their half kicks integrate (src/run/hierarchy.cpp).
  sph::store_forces(gas, particles, active);
  std::array<double, 2> rates{};  // sum_i m_i du_i/dt: heating, work against P_ext
  for (std::size_t i = 0; i < n_gas; ++i) {
    rates[0] += gas.mass[i] * gas.heating_rate[i];
    rates[1] += gas.mass[i] * gas.external_work_rate[i];
  }
  MPI_Allreduce(MPI_IN_PLACE, rates.data(), 2, MPI_DOUBLE, MPI_SUM, comm_);
  hydro_.heating_rate = rates[0];
  hydro_.external_work_rate = rates[1];
  if (!hydro_.have_entropy) {
    for (std::size_t i = 0; i < n_gas; ++i) particles.entropy[i] = gas.entropy[i];
    hydro_.have_entropy = true;
    sync_internal_energy(particles);
  }

  // Diagnostics for the progress line and the log.
  std::array<double, 3> stats{n_gas ? -density.min_h : std::numeric_limits<double>::lowest(), density.max_density,
                              static_cast<double>(density.at_max_h)};
  MPI_Allreduce(MPI_IN_PLACE, stats.data(), 2, MPI_DOUBLE, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, stats.data() + 2, 1, MPI_DOUBLE, MPI_SUM, comm_);
  hydro_.min_h = -stats[0];
  hydro_.max_density = stats[1];
  if (stats[2] > 0 && !hydro_.isolated_reported && log_) {
    log_->info("note: " + std::to_string(static_cast<long long>(stats[2])) +
               " gas particles have fewer than DesNumNgb - MaxNumNgbDeviation neighbours even at the largest "
               "useful h (isolated: " +
               (hydro_.box.periodic ? std::string("h must stay below the smallest periodic box side")
                                    : std::string("h is capped at twice the gas's bounding-box diagonal")) +
               "): they keep that h and the density it gives (from t = " + std::to_string(time) + ")");
    hydro_.isolated_reported = true;
  }
}

// The pairs of a continuation from restart files written at TimeMax, where every step had
// ended and none begun: the density pass on the stored positions from the stored h, which it
// keeps (the h of the force computation at that time, solved then), gives the pairs that
// computation had, r_ij < max(h_i, h_j), and the limiter needs nothing else of it
// (src/run/timestep_limiter.cpp). The particles are left as they are.
void ForcePipeline::find_pairs(ParticleStore& particles) {
  run_detail::ScopedTimer timer(timers_.hydro);
  CommPhaseScope phase(CommPhase::halo);
  compute_hydro(particles, ActiveSet::everyone(0), 0, true);
}

// u = A rho^(gamma-1)/(gamma-1) (Gadget-2), for the energy log and the snapshots' U block;
// isothermal gas keeps u = c_s^2 = A.
void ForcePipeline::sync_internal_energy(ParticleStore& particles) const {
  if (!hydro_.have_entropy) return;
  const std::size_t n = particles.count_gas();
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i)
    particles.internal_energy[i] = config::Eos::u_from_entropy(particles.entropy[i], particles.density[i]);
}

std::string ForcePipeline::hydro_progress() const {
  if (hydro_.total_gas == 0) return "";
  char buf[96];
  std::snprintf(buf, sizeof buf, "  h_min %.4g rho_max %.4g", hydro_.min_h, hydro_.max_density);
  return buf;
}

}  // namespace gcturb::run
