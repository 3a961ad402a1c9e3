// The outputs of a run: the energy budget (energy.txt), snapshots at their times and the
// statistics cadence (docs/formats.md).
#include <algorithm>
#include <array>
#include <cstdio>
#include <limits>
#include <string>

#include "io/snapshot.hpp"
#include "run/run_control.hpp"
#include "run/run_helpers.hpp"

namespace gcturb::run {

using run_detail::fmt;
using run_detail::ScopedTimer;

EnergyBudget RunControl::energy_budget(const ParticleStore& particles, double time, const EnergyLedger& ledger) const {
  // Sums in this order: thermal[6], potential[6], kinetic[6], mass[6], external, frame.
  std::array<double, 4 * kNumTypes + 2> local{};
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const int t = particles.type[i];
    const double m = particles.mass[i];
    double phi_external = 0;
    if constexpr (config::Potential::present) phi_external = potential_.potential(particles.position[i]);
    if (t == kGasType) local[t] += m * particles.internal_energy[i];
    // Self-gravity counts each pair once (1/2); the external potential acts on each particle.
    local[kNumTypes + t] += 0.5 * m * (particles.potential[i] - phi_external) + m * phi_external;
    local[2 * kNumTypes + t] += 0.5 * m * norm2(particles.velocity[i]);
    local[3 * kNumTypes + t] += m;
    local[4 * kNumTypes] += m * phi_external;
    if constexpr (config::Frame::present) local[4 * kNumTypes + 1] += m * frame_.potential(particles.position[i]);
  }
  std::array<double, 4 * kNumTypes + 2> sum{};
  MPI_Allreduce(local.data(), sum.data(), static_cast<int>(sum.size()), MPI_DOUBLE, MPI_SUM, comm_);
  EnergyBudget e;
  e.time = time;
  for (int t = 0; t < kNumTypes; ++t) {
    e.thermal[t] = sum[t];
    e.potential[t] = sum[kNumTypes + t];
    e.kinetic[t] = sum[2 * kNumTypes + t];
    e.mass[t] = sum[3 * kNumTypes + t];
  }
  e.external_potential = sum[4 * kNumTypes];
  e.frame_potential = sum[4 * kNumTypes + 1];
  e.injected_outflow = ledger.injected_outflow;
  e.injected_turbulence = ledger.injected_turbulence;
  e.sph_heating = ledger.sph_heating;
  e.external_work = ledger.external_work;
  return e;
}

void RunControl::write_snapshot(const ParticleStore& particles, const io::PredictedValues& predicted, double time) {
  ScopedTimer timer(timers_.snapshot);
  CommPhaseScope phase(CommPhase::output);
  char number[16];
  std::snprintf(number, sizeof number, "_%03d", snapshot_number_);
  const std::string base = params_.string("OutputDir") + "/" + params_.string("SnapshotFileBase") + number;
  io::SnapshotMeta meta;
  meta.time = time;
  meta.box_size = params_.real3("BoxSize")[0];  // Gadget's header holds one side; /Parameters all three
  meta.write_acceleration = params_.integer("OutputAcceleration") != 0;
  meta.write_potential = params_.integer("OutputPotential") != 0;
  meta.mass_table = mass_table_;
  meta.double_precision = params_.integer("OutputInDoublePrecision") != 0;
  meta.parameters = params_.used_values();
  meta.unit_length_cm = units_.length_cm;
  meta.unit_mass_g = units_.mass_g;
  meta.unit_velocity_cm_per_s = units_.velocity_cm_per_s;
  meta.code_version = config::version;
  meta.build_flags = config::build_flags;
  meta.buffer_bytes = static_cast<std::size_t>(params_.integer("BufferSize")) << 20;
  const int format = static_cast<int>(params_.integer("SnapFormat"));
  const int files = static_cast<int>(params_.integer("NumFilesPerSnapshot"));
  io::write_snapshot(base, format, files, particles, meta, comm_, predicted);
  log_->info("wrote snapshot " + io::snapshot_file_name(base, format, files, 0) +
             (files > 1 ? " (and " + std::to_string(files - 1) + " more files)" : "") + " at t = " + fmt(time));
  ++snapshot_number_;
}

// Writes every snapshot whose time has been reached. With fixed steps an output time between
// two steps is written at the first step after it (the step is not changed), and the log says so.
void RunControl::write_outputs_due(double time, double dt, const std::function<bool(double)>& reached,
                                   const ParticleStore& particles, const io::PredictedValues& predicted) {
  const double tol = 1e-9 * std::max(dt, std::numeric_limits<double>::min());
  // Individual steps: an output on this step end's tick (those before it were written within
  // the step, Simulation::individual_step): compared on the timeline.
  auto due = [&] { return reached ? reached(outputs_.next_time()) : outputs_.next_time() <= time + tol; };
  while (!outputs_.done() && due()) {
    if (!reached && outputs_.next_time() < time - tol)
      log_->info("note: output time " + fmt(outputs_.next_time()) + " falls between fixed steps; written at t = " +
                 fmt(time));
    write_snapshot(particles, predicted, time);
    outputs_.advance();
  }
}

void RunControl::write_statistics_if_due(bool force, const ParticleStore& particles, double time,
                                         const EnergyLedger& ledger) {
  const double t0 = time_begin_;
  const bool due = force || statistics_every_ == 0 ||
                   time >= t0 + static_cast<double>(statistics_count_) * statistics_every_ -
                                1e-9 * statistics_every_;
  if (!due) return;
  log_->energy(energy_budget(particles, time, ledger));
  count_statistics_to(time);
}

void RunControl::count_statistics_to(double time) {
  const double t0 = time_begin_, every = statistics_every_;
  if (every > 0)
    while (t0 + static_cast<double>(statistics_count_) * every <= time + 1e-9 * every) ++statistics_count_;
}

}  // namespace gcturb::run
