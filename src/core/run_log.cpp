#include "core/run_log.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>

#include "core/error.hpp"

namespace gcturb {

double EnergyBudget::total_thermal() const { return std::accumulate(thermal.begin(), thermal.end(), 0.0); }
double EnergyBudget::total_potential() const { return std::accumulate(potential.begin(), potential.end(), 0.0); }
double EnergyBudget::total_kinetic() const { return std::accumulate(kinetic.begin(), kinetic.end(), 0.0); }

namespace {

std::FILE* open_log(const std::string& path, const char* key, bool append) {
  std::FILE* f = std::fopen(path.c_str(), append ? "a" : "w");
  if (!f) throw Error(path + ": cannot write this log file (" + key + "): " + std::strerror(errno));
  return f;
}

}  // namespace

RunLog::RunLog(const params::ParameterSet& p, int rank, int ranks, bool append,
               const std::vector<std::pair<std::string, std::int64_t>>& cut_to)
    : append_(append), rank_(rank), ranks_(ranks) {
  if (rank_ != 0) return;
  constexpr const char* keys[] = {"InfoFile", "EnergyFile", "TimingsFile", "CpuFile"};
  std::vector<std::string> cuts;
  for (std::size_t i = 0; i < paths_.size(); ++i) {
    // timebins.txt of individual steps has no key of Gadget-2's
    paths_[i] = p.string("OutputDir") + "/" + (i < 4 ? p.string(keys[i]) : std::string("timebins.txt"));
    for (const auto& [path, length] : cut_to) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(path, ec);
      if (!append || path != paths_[i] || ec || length < 0 || size <= static_cast<std::uintmax_t>(length)) continue;
      std::filesystem::resize_file(path, static_cast<std::uintmax_t>(length), ec);
      if (ec) throw Error(path + ": cannot cut this log back to where the restart set was written: " + ec.message());
      cuts.push_back("cut " + path + " back from " + std::to_string(size) + " to " + std::to_string(length) +
                     " bytes, where the restart set was written (this run logs the later steps again)");
    }
  }
  info_ = open_log(paths_[0], keys[0], append);
  energy_ = open_log(paths_[1], keys[1], append);
  timings_ = open_log(paths_[2], keys[2], append);
  cpu_ = open_log(paths_[3], keys[3], append);
  for (const std::string& c : cuts) info(c);
}

std::vector<std::pair<std::string, std::int64_t>> RunLog::file_lengths() {
  std::vector<std::pair<std::string, std::int64_t>> lengths;
  if (rank_ != 0) return lengths;
  std::FILE* const files[] = {info_, energy_, timings_, cpu_, bins_};
  for (std::size_t i = 0; i < paths_.size(); ++i) {
    if (!files[i]) continue;  // timebins.txt: only once written
    std::fflush(files[i]);
    std::error_code ec;
    const auto size = std::filesystem::file_size(paths_[i], ec);
    lengths.emplace_back(paths_[i], ec ? std::int64_t{-1} : static_cast<std::int64_t>(size));
  }
  return lengths;
}

RunLog::~RunLog() {
  for (const auto& [kind, seen] : warnings_)
    if (seen > kWarningsInFull && info_) info("warning: " + kind + ": " + std::to_string(seen) + " times in all");
  for (std::FILE* f : {info_, energy_, timings_, cpu_, bins_})
    if (f) std::fclose(f);
}

void RunLog::info(const std::string& line) {
  if (rank_ != 0) return;
  std::fprintf(info_, "%s\n", line.c_str());
  std::fflush(info_);
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
}

void RunLog::warning(const std::string& kind, const std::string& line) {
  const long seen = ++warnings_[kind];
  if (seen <= kWarningsInFull) {
    info("warning: " + line);
    return;
  }
  long power = 10;
  while (power < seen) power *= 10;
  if (seen == power)
    info("warning: " + kind + ": " + std::to_string(seen) + " times so far (the first " +
         std::to_string(kWarningsInFull) + " in full above; the count again at every power of ten)");
}

void RunLog::begin_step(long step, double time, double dt) {
  if (rank_ != 0) return;
  std::fprintf(info_, "Begin Step %ld, Time: %.10g, Systemstep: %.10g\n", step, time, dt);
}

// Gadget-2's energy.txt: time, Eint, Epot, Ekin, then (Eint, Epot, Ekin) of each of the six
// types, then the mass of each type: 28 columns. gcturb appends six: the external-potential
// part of Epot, the cumulative energy injected by turbulence and by the outflow, the
// rotating frame's centrifugal energy (0 in an inertial frame), and the cumulative SPH
// heating and work against P_ext, which close the budget (docs/physics.md, "Energy budget").
void RunLog::energy(const EnergyBudget& e) {
  if (rank_ != 0) return;
  std::fprintf(energy_, "%.10g %.10g %.10g %.10g", e.time, e.total_thermal(), e.total_potential(),
               e.total_kinetic());
  for (int t = 0; t < kNumTypes; ++t)
    std::fprintf(energy_, " %.10g %.10g %.10g", e.thermal[t], e.potential[t], e.kinetic[t]);
  for (int t = 0; t < kNumTypes; ++t) std::fprintf(energy_, " %.10g", e.mass[t]);
  std::fprintf(energy_, " %.10g %.10g %.10g %.10g %.10g %.10g\n", e.external_potential, e.injected_turbulence,
               e.injected_outflow, e.frame_potential, e.sph_heating, e.external_work);
  std::fflush(energy_);
}

void RunLog::timings(long step, double time, double dt, long long forces_this_step, long long forces_total,
                     const std::array<double, 2>& work_balance, const std::string& bins) {
  if (rank_ != 0) return;
  std::fprintf(timings_,
               "Step= %ld  t= %.10g  dt= %.10g\nNf= %lld  total-Nf= %lld\nwork-load balance: %.4g  SPH pairs %.4g\n",
               step, time, dt, forces_this_step, forces_total, work_balance[0], work_balance[1]);
  if (!bins.empty()) std::fprintf(timings_, "%s\n", bins.c_str());
  std::fprintf(timings_, "\n");
}

std::string RunLog::bin_line(const std::vector<long long>& counts, long long active, long long total) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "bins: active %lld of %lld (%.4g);", active, total,
                total > 0 ? static_cast<double>(active) / static_cast<double>(total) : 0.0);
  std::string line = buf;
  for (std::size_t k = 0; k < counts.size(); ++k)
    if (counts[k] > 0) {
      std::snprintf(buf, sizeof buf, " %zu:%lld", k, counts[k]);
      line.append(buf);
    }
  return line;
}

void RunLog::time_bins(double time, const std::vector<long long>& counts, std::span<const long long> forces_per_bin) {
  if (rank_ != 0) return;
  if (!bins_) bins_ = open_log(paths_[4], "timebins.txt", append_);
  std::fprintf(bins_, "%.10g", time);
  for (long long n : counts) std::fprintf(bins_, " %lld", n);
  for (long long n : forces_per_bin) std::fprintf(bins_, " %lld", n);
  std::fprintf(bins_, "\n");
  std::fflush(bins_);
}

// Gadget-2's cpu.txt: a line "Step N, Time: t, CPUs: P", then cumulative wall seconds:
// total gravity hydro domain potential drift kick snapshot sources.
void RunLog::cpu(long step, double time, const StepTimers& t) {
  if (rank_ != 0) return;
  std::fprintf(cpu_, "Step %ld, Time: %.10g, CPUs: %d\n", step, time, ranks_);
  std::fprintf(cpu_, "%10.2f %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f %10.2f\n", t.total, t.gravity,
               t.hydro, t.domain, t.potential, t.drift, t.kick, t.snapshot, t.sources);
}

void RunLog::progress(long step, double time, double dt, double wall_per_step, double eta_seconds,
                      const std::string& extra) {
  if (rank_ != 0) return;
  std::printf("step %6ld  t %-12.6g dt %-11.4g %8.3g s/step  to TimeMax %s%s\n", step, time, dt, wall_per_step,
              format_duration(eta_seconds).c_str(), extra.c_str());
  std::fflush(stdout);
  // The per-step logs are flushed here, at most once a second, not at every step.
  for (std::FILE* f : {info_, timings_, cpu_}) std::fflush(f);
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buf[64];
  const long s = std::lround(seconds);
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%ldh %02ldm", s / 3600, (s % 3600) / 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%ldm %02lds", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%.3g s", seconds);
  return buf;
}

}  // namespace gcturb
