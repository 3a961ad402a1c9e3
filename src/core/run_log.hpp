// The log files Gadget-2 writes in OutputDir (names from InfoFile, EnergyFile, TimingsFile,
// CpuFile) and the progress line on stdout. Only rank 0 writes; docs/formats.md gives the
// columns.
#pragma once

#include <array>
#include <cstdio>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "core/particles.hpp"

namespace gcturb {

// Energies of the whole system, Gadget-2's energy.txt quantities plus gcturb's additions.
struct EnergyBudget {
  double time = 0;
  std::array<double, kNumTypes> thermal{}, potential{}, kinetic{}, mass{};
  double external_potential = 0;   // part of potential: sum m Phi_ext
  double injected_turbulence = 0;  // cumulative energy added by turbulence kicks
  double injected_outflow = 0;     // cumulative energy added by the artificial outflow
  double frame_potential = 0;      // sum m Phi_frame, the rotating frame's centrifugal term:
                                   // kinetic + potential + this is the Jacobi integral
  double sph_heating = 0;          // cumulative sum m du/dt dt of the SPH energy equation
  double external_work = 0;        // cumulative work done by the gas against P_ext
  double total_thermal() const;
  double total_potential() const;
  double total_kinetic() const;
};

// Wall-clock seconds spent in each part of a step, cumulative over the run (cpu.txt).
struct StepTimers {
  double total = 0, gravity = 0, hydro = 0, domain = 0, potential = 0, drift = 0, kick = 0,
         snapshot = 0, sources = 0;
};

class RunLog {
 public:
  // Opens the four files on rank 0 (truncating: a fresh start; appending to them: a
  // restart, as Gadget-2 does), nothing elsewhere. A restart from restart files passes the
  // lengths the logs had when those were written (file_lengths()): a log of that path that is
  // longer is first cut back to it, so the steps the restart runs again are not logged twice
  // (the cut is noted in info.txt).
  RunLog(const params::ParameterSet& p, int rank, int ranks, bool append = false,
         const std::vector<std::pair<std::string, std::int64_t>>& cut_to = {});
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  // info.txt, and stdout
  void info(const std::string& line);
  // A warning that may repeat every step or injection: "warning: <line>" for the first
  // kWarningsInFull of its `kind`, then one line with the count at every power of ten, and
  // the total when the log closes, so a long run's log is not buried in copies.
  void warning(const std::string& kind, const std::string& line);
  static constexpr long kWarningsInFull = 3;
  void begin_step(long step, double time, double dt);
  void energy(const EnergyBudget& e);
  // `work_balance`: max over ranks / mean of the step's gravity interactions and SPH pairs
  // (Gadget-2's "work-load balance" line, from counts instead of times). `bins`, with
  // individual steps: the line of the bins' occupation after the step (below).
  void timings(long step, double time, double dt, long long forces_this_step, long long forces_total,
               const std::array<double, 2>& work_balance, const std::string& bins = "");
  // Individual steps: "bins: active A of N (A/N); k:n_k ..." for timings.txt, from the
  // particles per bin (index k) after the new bins and the active count of the step.
  static std::string bin_line(const std::vector<long long>& counts, long long active, long long total);
  // Individual steps, at each full synchronisation: a line of timebins.txt in OutputDir, the
  // time, the particles in each bin 0 .. counts.size() - 1, then each bin's force
  // evaluations since the previous line (opened at the first line).
  void time_bins(double time, const std::vector<long long>& counts, std::span<const long long> forces_per_bin);
  void cpu(long step, double time, const StepTimers& t);
  // The progress line on stdout: step, time, dt, wall seconds per step, time to TimeMax.
  void progress(long step, double time, double dt, double wall_per_step, double eta_seconds,
                const std::string& extra);
  bool writes() const { return rank_ == 0; }
  bool appends() const { return append_; }  // a restarted run continues the files
  // Rank 0: each file's path and its length once flushed; elsewhere nothing.
  std::vector<std::pair<std::string, std::int64_t>> file_lengths();

 private:
  bool append_ = false;
  int rank_, ranks_;
  std::array<std::string, 5> paths_;  // info, energy, timings, cpu, timebins
  std::FILE *info_ = nullptr, *energy_ = nullptr, *timings_ = nullptr, *cpu_ = nullptr, *bins_ = nullptr;
  std::map<std::string, long> warnings_;  // how often each kind was seen
};

// "1h 02m", "3m 12s", "42 s"
std::string format_duration(double seconds);

}  // namespace gcturb
