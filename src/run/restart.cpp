// Restart files and the two restart start flags (restart.hpp; docs/formats.md, "Restart
// files"). RunControl writes the sets (write_restart_set) and restores its own state; the
// members of Simulation defined here are its restart hooks: write_restart_files(),
// from_restart(), from_snapshot(), run_state(), restore().
//
// One file per rank, records in this order (io/restart_file.hpp is the container; the files
// of one write are a set, io/restart_set.hpp):
//   header      code_version, build_flags, modules, rank, ranks, set_id, time, step, parameters
//   state.*     the RunState
//   run.*       MassTable, total particle count, rank 0's log files and their lengths
//   driver.*    the turbulence driver's own records (Driver::save), then outflow.* (Outflow::save)
//   watchdog.*  the watchdog's baseline (Watchdog::save) and the time of its last check
//               (format version 3; a version-2 file has none, io/restart_file.hpp)
//   domain.*    the decomposition (box, first_key per rank, key per particle)
//   particles.* the count, the element size of every field, then every field of
//               ParticleStore::for_each_field in its order (format version 4 adds the last
//               two, the du/dt rates; a file of version 3 or 2 ends before them, and they
//               are read as 0)
// A restart on another number of ranks than wrote the files redistributes them: rank r reads
// files r, r + ranks, ... and the first step decomposes afresh (Gadget-2 refuses; a job that
// is resubmitted on fewer or more nodes should not need a snapshot restart for that). The
// decomposition is deterministic (domain/decomposition.hpp) and direct summation does not
// depend on the rank count, so even then the run continues bit for bit with GravitySolver
// direct; the tree's sums do depend on the particle order, which the new decomposition sets.
#include "run/restart.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "domain/collective_error.hpp"
#include "io/restart_file.hpp"
#include "io/restart_set.hpp"
#include "io/snapshot.hpp"
#include "run/run_control.hpp"
#include "run/run_helpers.hpp"
#include "run/simulation.hpp"

namespace gcturb {

namespace {

// Gadget-2 begrun.c (RestartFlag 1) takes these from the new parameter file; the output and
// log names and the ICs (not read on a restart) may change too, and so may the watchdog's
// checks (docs/physics.md, "The watchdog"): they stop a run, they do not change its state, and a
// run stopped by one is continued with that check changed.
constexpr std::string_view kMayChange[] = {
    "InitCondFile", "ICFormat", "OutputDir", "SnapshotFileBase", "EnergyFile", "InfoFile", "TimingsFile",
    "CpuFile", "RestartFile", "OutputListFilename", "OutputListOn", "SnapFormat", "NumFilesPerSnapshot",
    "NumFilesWrittenInParallel", "OutputAcceleration", "OutputPotential", "OutputInDoublePrecision",
    "TimeMax", "TimeBetSnapshot", "TimeOfFirstSnapshot", "TimeBetStatistics", "TimeLimitCPU",
    "CpuTimeBetRestartFile", "ResubmitOn", "ResubmitCommand", "ErrTolIntAccuracy", "MaxRMSDisplacementFac",
    "ErrTolForceAcc", "TreeQuadrupoles", "TreeRemoveNetForce", "RankCountInvariant", "TypeOfTimestepCriterion", "TypeOfOpeningCriterion", "TreeDomainUpdateFrequency",
    "MaxNumNgbDeviation", "ArtBulkViscConst", "CourantFac", "PartAllocFactor", "TreeAllocFactor", "BufferSize",
    "WatchdogOn", "WatchdogEnergyTolerance", "WatchdogSpeedFactor"};

using run_detail::fmt;
std::string exact(double x) { return number_text(x, 17); }  // reads back to the same double

std::string modules_line() {
  std::string s;
  for (const std::string& m : current_build().modules) s += (s.empty() ? "" : " ") + m;
  return s;
}

std::string parameter_text(const params::ParameterSet& p) {
  std::string s;
  for (const auto& [key, value] : p.used_values()) s += key + "\t" + value + "\n";
  return s;
}

std::vector<std::pair<std::string, std::string>> parameters_from_text(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> kv;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    if (tab != std::string::npos) kv.emplace_back(line.substr(0, tab), line.substr(tab + 1));
  }
  return kv;
}

std::vector<double> numbers(const std::string& s) {
  std::istringstream in(s);
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  return v;
}

bool same_value(params::ValueType type, const std::string& a, const std::string& b) {
  if (type == params::ValueType::String) return a == b;
  std::vector<double> x = numbers(a), y = numbers(b);
  if (type == params::ValueType::Real3) {
    if (x.size() == 1) x.assign(3, x[0]);
    if (y.size() == 1) y.assign(3, y[0]);
  }
  return x == y;
}

std::vector<std::uint32_t> field_sizes(const ParticleStore& p) {
  std::vector<std::uint32_t> sizes;
  p.for_each_field([&](const auto& v) {
    sizes.push_back(static_cast<std::uint32_t>(sizeof(typename std::decay_t<decltype(v)>::value_type)));
  });
  return sizes;
}

// What the first records of a file say.
struct FileHeader {
  std::string version;
  int rank = 0, ranks = 0;
  std::uint64_t set_id = 0;
  double time = 0;
  std::int64_t step = 0;
  std::string parameters;
};

FileHeader read_header(io::RestartReader& r, int expected_rank) {
  FileHeader h;
  h.version = r.text("code_version");
  const std::string flags = r.text("build_flags");
  const std::string modules = r.text("modules");
  if (modules != modules_line())
    r.fail("written by a gcturb built with other modules (" + flags + ", version " + h.version +
           "); this binary is built with " + config::build_flags +
           ": continue with a binary built with the first flags, or start this build from a snapshot "
           "(start flag 2)");
  r.value("rank", h.rank);
  r.value("ranks", h.ranks);
  r.value("set_id", h.set_id);
  r.value("time", h.time);
  r.value("step", h.step);
  h.parameters = r.text("parameters");
  if (h.rank != expected_rank || h.ranks < 1)
    r.fail("holds the restart of rank " + std::to_string(h.rank) + " of " + std::to_string(h.ranks) +
           ", not of rank " + std::to_string(expected_rank) + " (a renamed file?)");
  return h;
}

// "path\tbytes" lines of the log files (RunLog::file_lengths) and back.
std::string log_lengths_text(const std::vector<std::pair<std::string, std::int64_t>>& logs) {
  std::string s;
  for (const auto& [path, bytes] : logs) s += path + "\t" + std::to_string(bytes) + "\n";
  return s;
}

std::vector<std::pair<std::string, std::int64_t>> log_lengths_from_text(const std::string& text) {
  std::vector<std::pair<std::string, std::int64_t>> logs;
  for (const auto& [path, bytes] : parameters_from_text(text)) logs.emplace_back(path, std::stoll(bytes));
  return logs;
}

// The number NNN of a snapshot file name base_NNN[.K][.hdf5], or -1.
int snapshot_number_of(const std::string& name, const std::string& base) {
  if (name.size() <= base.size() + 1 || name.compare(0, base.size(), base) != 0 || name[base.size()] != '_')
    return -1;
  std::size_t i = base.size() + 1, j = i;
  while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
  if (j == i || j - i > 9) return -1;
  std::string rest = name.substr(j);
  if (rest.ends_with(".hdf5")) rest.resize(rest.size() - 5);
  if (!rest.empty() && (rest[0] != '.' || rest.size() < 2 ||
                        rest.find_first_not_of("0123456789", 1) != std::string::npos))
    return -1;
  return std::stoi(name.substr(i, j - i));
}

template <class Module>
concept RestartState = requires(Module& m, const Module& c, io::RestartWriter& w, io::RestartReader& r) {
  c.save(w);
  m.load(r);
};
static_assert(RestartState<config::Driver> && RestartState<config::Outflow>,
              "a driver or outflow module must say what a restart keeps: save(RestartWriter&), load(RestartReader&)");

}  // namespace

bool may_change_on_restart(std::string_view key) {
  return std::find(std::begin(kMayChange), std::end(kMayChange), key) != std::end(kMayChange);
}

params::ParameterSet merge_restart_parameters(params::ParameterSet now,
                                              const std::vector<std::pair<std::string, std::string>>& stored,
                                              const std::string& stored_where, std::vector<std::string>& warnings) {
  for (const auto& [key, old_value] : stored) {
    const params::KeySpec* spec = params::find_key(key);
    const auto it = now.entries.find(key);
    if (spec == nullptr || it == now.entries.end() || may_change_on_restart(key)) continue;
    if (same_value(spec->type, it->second.value, old_value)) continue;
    warnings.push_back("warning: " + now.where(key) + ": " + key + " is '" + it->second.value + "' here but '" +
                       old_value + "' in the restart files; a restart keeps the value the run started with "
                       "(only output, log, time-limit and accuracy keys such as TimeMax may change)");
    it->second = params::ParameterSet::Entry{old_value, stored_where, 0};
  }
  return now;
}

int last_snapshot_number(const std::string& output_dir, const std::string& base) {
  int last = -1;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(output_dir, ec))
    last = std::max(last, snapshot_number_of(e.path().filename().string(), base));
  return last;
}

std::vector<std::string> move_aside_snapshots_from(const std::string& output_dir, const std::string& base,
                                                   int first) {
  std::vector<std::string> moved;
  std::vector<std::filesystem::path> victims;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(output_dir, ec))
    if (snapshot_number_of(e.path().filename().string(), base) >= first) victims.push_back(e.path());
  std::sort(victims.begin(), victims.end());
  for (const auto& p : victims) {
    std::string target;
    for (int k = 1;; ++k)
      if (target = p.string() + ".bak-" + std::to_string(k); !std::filesystem::exists(target, ec)) break;
    std::filesystem::rename(p, target, ec);
    if (ec) throw Error(p.string() + ": cannot move it aside to " + target + " before the restarted run writes " +
                        "this snapshot number again: " + ec.message());
    moved.push_back(p.string() + " -> " + target);
  }
  return moved;
}

// ---------------------------------------------------------------- RunControl's restart sets

void run::RunControl::save(RunState& s) const {
  s.next_output = outputs_.next();
  s.next_output_time = outputs_.done() ? std::numeric_limits<double>::infinity() : outputs_.next_time();
  s.snapshot_number = snapshot_number_;
  s.statistics_count = statistics_count_;
  s.timers = timers_;
}

void run::RunControl::restore(const RunState& s, double time) {
  snapshot_number_ = s.snapshot_number;
  statistics_count_ = s.statistics_count;
  timers_ = s.timers;
  wall_earlier_jobs_ = s.timers.total;
  // The outputs already written: by index when the schedule is the one the files were written
  // with; else (TimeBetSnapshot or the list changed) every time up to the restart's time.
  const auto& times = outputs_.times();
  if (s.next_output <= times.size() &&
      (s.next_output == times.size() ? std::isinf(s.next_output_time) : times[s.next_output] == s.next_output_time)) {
    while (outputs_.next() < s.next_output) outputs_.advance();
  } else {
    while (!outputs_.done() && outputs_.next_time() <= time) outputs_.advance();
  }
}

void run::RunControl::load_log_lengths(io::RestartReader& r) {
  log_lengths_ = log_lengths_from_text(r.text("run.logs"));
}

void run::RunControl::load_watchdog(io::RestartReader& r, double time, std::vector<std::string>& notes) {
  if (r.version() >= 3) {
    watchdog_.load(r);
    r.value("watchdog.last_check_time", watchdog_time_);
  } else {
    watchdog_time_ = time;
    notes.push_back("note: " + r.path() + " is of restart format version " + std::to_string(r.version()) +
                    ", which holds no watchdog baseline: the first step of this job is not energy-checked "
                    "(docs/physics.md, \"The watchdog\")");
  }
}

void run::RunControl::begin_after_snapshot(int number, double time) {
  snapshot_number_ = number + 1;
  const double tol = 1e-12 * std::max(1.0, std::abs(time));
  while (!outputs_.done() && outputs_.next_time() <= time + tol) outputs_.advance();
}

void run::RunControl::recount_statistics(double time) {
  // Count the statistics lines as if the new spacing had been used from TimeBegin.
  statistics_count_ = 0;
  count_statistics_to(time);
}

namespace {

void write_run_state(io::RestartWriter& w, RunState s) {
  s.for_each_member([&](const char* name, const auto& v) { w.value(std::string("state.") + name, v); });
}

RunState read_run_state(io::RestartReader& r) {
  RunState s;
  s.for_each_member([&](const char* name, auto& v) {
    if (r.version() >= RunState::version_added(name)) r.value(std::string("state.") + name, v);
  });
  return s;
}

// The fields a particle record of a file of format version `version` holds: every field of
// ParticleStore::for_each_field, but for version 3 and older not the last two (the du/dt rates).
std::size_t fields_in_version(std::uint32_t version, std::size_t fields) {
  return version >= 4 ? fields : fields - 2;
}

}  // namespace

void run::RunControl::write_restart_set(const RestartRecords& r) {
  const std::string dir = params_.string("OutputDir"), base = params_.string("RestartFile");
  const long step = r.state.step;
  const double time = r.state.time;
  // The set's number, one above any set file there is (finished or not), and one identity for
  // the whole set, so that a file of another write is recognised.
  std::uint64_t ids[2] = {0, 0};  // set, set_id
  if (rank_ == 0) {
    ids[0] = io::list_restart_sets(dir, base).highest + 1;
    const auto now = std::chrono::system_clock::now().time_since_epoch().count();
    ids[1] = io::fnv1a(&now, sizeof now, io::fnv1a(&step, sizeof step, io::kFnvOffset));
  }
  MPI_Bcast(ids, 2, MPI_UINT64_T, 0, comm_);
  const std::uint64_t set = ids[0], set_id = ids[1];
  io::restart_write_kill_point(io::kBeforeWrite);

  const std::string path = io::restart_set_file(dir, base, set, rank_);
  std::string problem;
  std::unique_ptr<io::RestartWriter> w;
  try {
    w = std::make_unique<io::RestartWriter>(path);
    w->text("code_version", config::version);
    w->text("build_flags", config::build_flags);
    w->text("modules", modules_line());
    w->value("rank", rank_);
    w->value("ranks", ranks_);
    w->value("set_id", set_id);
    w->value("time", time);
    w->value("step", static_cast<std::int64_t>(step));
    w->text("parameters", parameter_text(params_));
    write_run_state(*w, r.state);
    w->value("run.mass_table", mass_table_);
    w->value("run.total_particles", r.total_particles);
    // Where the logs stand: a restart from this set cuts off the rows of the steps it runs again.
    w->text("run.logs", log_lengths_text(log_->file_lengths()));
    w->text("driver.name", config::Driver::name);
    r.driver.save(*w);
    w->text("outflow.name", config::Outflow::name);
    r.outflow.save(*w);
    watchdog_.save(*w);
    w->value("watchdog.last_check_time", watchdog_time_);
    io::restart_write_kill_point(io::kRecordsHalfWritten);
    w->value("domain.box", r.decomposition.box);
    w->array("domain.first_key", r.decomposition.first_key);
    w->array("domain.key", r.decomposition.key);
    w->value("particles.count", static_cast<std::uint64_t>(r.particles.size()));
    w->array("particles.field_sizes", field_sizes(r.particles));
    int k = 0;
    r.particles.for_each_field([&](const auto& v) { w->array("particles." + std::to_string(k++), v); });
    io::restart_write_kill_point(io::kBeforeTrailer);
    w->finish();
  } catch (const Error& e) {
    problem = e.what();
  }
  domain::throw_if_any_rank(problem, comm_);  // the current set stays current; the temporaries go
  const io::RestartManifest manifest{.set = set, .set_id = set_id, .ranks = ranks_,
                                     .step = static_cast<std::int64_t>(step), .time = time};
  io::commit_restart_set(*w, dir, base, manifest, restart_set_, comm_);
  log_->info("wrote restart set " + io::restart_set_manifest(dir, base, set) + " (" +
             io::restart_set_file(dir, base, set, 0) +
             (ranks_ > 1 ? " to ." + std::to_string(ranks_ - 1) : std::string()) + ") at step " +
             std::to_string(step) + ", t = " + fmt(time) +
             (restart_set_ > 0 ? "; the previous set " + std::to_string(restart_set_) + " is kept" : std::string()));
  restart_set_ = set;
}

// Rank 0 renames the snapshots numbered snapshot_number_ and up; every rank learns of a failure.
void run::RunControl::move_aside_later_snapshots() {
  std::string problem;
  if (rank_ == 0) {
    try {
      for (const std::string& m : move_aside_snapshots_from(params_.string("OutputDir"),
                                                            params_.string("SnapshotFileBase"), snapshot_number_))
        start_notes_.push_back("moved aside a snapshot this run writes again: " + m);
    } catch (const Error& e) {
      problem = e.what();
    }
  }
  domain::throw_if_any_rank(problem, comm_);
}

// ---------------------------------------------------------------- Simulation's hooks

RunState Simulation::run_state() const {
  RunState s;
  s.injected_outflow = energy_.injected_outflow;
  s.injected_turbulence = energy_.injected_turbulence;
  s.sph_heating = energy_.sph_heating;
  s.external_work = energy_.external_work;
  s.log_step_end = log_step_end_;
  s.last_step = last_step_;
  integrator_.save(s);
  control_.save(s);
  forces_.save(s);
  return s;
}

void Simulation::restore(const RunState& s) {
  integrator_.restore(s);
  energy_.injected_outflow = s.injected_outflow;
  energy_.injected_turbulence = s.injected_turbulence;
  energy_.sph_heating = s.sph_heating;
  energy_.external_work = s.external_work;
  forces_.restore(s);
  log_step_end_ = s.log_step_end;
  last_step_ = s.last_step;
  control_.restore(s, integrator_.time());
}

void Simulation::write_restart_files() {
  control_.write_restart_set(
      {particles_, run_state(), total_particles_, driver_, outflow_, forces_.decomposition()});
}

std::unique_ptr<Simulation> Simulation::from_restart(params::ParameterSet params, MPI_Comm comm) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const std::string dir = params.string("OutputDir"), base = params.string("RestartFile");

  // The committed sets, newest first (rank 0 lists them; OutputDir is shared).
  std::vector<std::uint64_t> sets;
  io::RestartSetListing listing;
  if (rank == 0) {
    listing = io::list_restart_sets(dir, base);
    sets = listing.committed;
  }
  auto n_sets = static_cast<unsigned long long>(sets.size());
  MPI_Bcast(&n_sets, 1, MPI_UNSIGNED_LONG_LONG, 0, comm);
  sets.resize(n_sets);
  MPI_Bcast(sets.data(), static_cast<int>(n_sets), MPI_UINT64_T, 0, comm);
  if (sets.empty())
    throw Error(params.where("OutputDir") + ": OutputDir '" + dir + "' holds no complete restart set " + base +
                "-N.set to continue from (start flag 1)" +
                (listing.unfinished.empty() ? std::string() : "; only the files of an unfinished write: " +
                                                                  listing.unfinished.front() + " ..."));

  // The newest set whose every file reads back whole and belongs to it; a damaged newer set is
  // passed over, saying why.
  std::vector<std::unique_ptr<io::RestartReader>> readers;  // this rank's files, in order
  std::vector<FileHeader> headers;
  std::vector<int> owned;
  std::vector<std::string> passed_over;
  std::uint64_t set = 0;
  int files = 0;
  auto name = [&](int f) { return io::restart_set_file(dir, base, set, f); };
  for (const std::uint64_t candidate : sets) {
    set = candidate;
    readers.clear();
    headers.clear();
    std::string problem;
    io::RestartManifest manifest;
    try {
      if (rank == 0) manifest = io::read_restart_manifest(io::restart_set_manifest(dir, base, set));
    } catch (const Error& e) {
      problem = e.what();
    }
    try {
      domain::throw_if_any_rank(problem, comm);
      MPI_Bcast(&manifest.ranks, 1, MPI_INT, 0, comm);
      MPI_Bcast(&manifest.set_id, 1, MPI_UINT64_T, 0, comm);
      files = manifest.ranks;
      // Rank r owns files r, r + ranks, ...; a rank without one reads file r % files for the
      // state every file holds.
      owned.clear();
      for (int f = rank; f < files; f += ranks) owned.push_back(f);
      const std::vector<int> to_read = owned.empty() ? std::vector<int>{rank % files} : owned;
      try {
        for (int f : to_read) {
          readers.push_back(std::make_unique<io::RestartReader>(name(f)));
          headers.push_back(read_header(*readers.back(), f));
          if (headers.back().ranks != files || headers.back().set_id != manifest.set_id)
            readers.back()->fail("(step " + std::to_string(headers.back().step) + ", t = " +
                                 fmt(headers.back().time) + ") is not of the set its manifest " +
                                 io::restart_set_manifest(dir, base, set) + " describes");
        }
      } catch (const Error& e) {
        problem = e.what();
      }
      domain::throw_if_any_rank(problem, comm);
      break;
    } catch (const Error& e) {
      passed_over.push_back(e.what());
      if (passed_over.size() == sets.size()) {
        std::string all = "no restart set in " + dir + " can be continued from:";
        for (const std::string& why : passed_over) all += "\n  " + why;
        throw Error(passed_over.size() == 1 ? passed_over[0] : all);
      }
    }
  }

  // The parameters: the new file's, with the keys that must not change as they were.
  std::vector<std::string> warnings;
  params::ParameterSet merged = merge_restart_parameters(std::move(params), parameters_from_text(headers[0].parameters),
                                                         readers[0]->path(), warnings);
  const bool statistics_spacing_changed = [&] {
    for (const auto& [key, value] : parameters_from_text(headers[0].parameters))
      if (key == "TimeBetStatistics") return !same_value(params::ValueType::Real, value, merged.entries.at(key).value);
    return false;
  }();
  auto sim = std::unique_ptr<Simulation>(new Simulation(std::move(merged), comm, Start::RestartFiles));
  std::vector<std::string> start_notes = std::move(warnings);

  const bool same_ranks = files == ranks;
  std::string problem;
  try {
    for (std::size_t i = 0; i < readers.size(); ++i) {
      io::RestartReader& r = *readers[i];
      const bool mine = std::find(owned.begin(), owned.end(), headers[i].rank) != owned.end();
      if (i == 0) {
        sim->restore(read_run_state(r));
        r.value("run.mass_table", sim->control_.mass_table());
        r.value("run.total_particles", sim->total_particles_);
        sim->control_.load_log_lengths(r);
        if (r.text("driver.name") != config::Driver::name) r.fail("written with another turbulence driver");
        sim->driver_.load(r);
        if (r.text("outflow.name") != config::Outflow::name) r.fail("written with another outflow module");
        sim->outflow_.load(r);
        sim->control_.load_watchdog(r, sim->integrator_.time(), start_notes);
        if (same_ranks) {
          r.value("domain.box", sim->forces_.decomposition().box);
          r.array("domain.first_key", sim->forces_.decomposition().first_key);
          r.array("domain.key", sim->forces_.decomposition().key);
        }
      }
      if (!mine) continue;
      r.skip_to("particles.count");
      std::uint64_t count = 0;
      r.value("particles.count", count);
      std::vector<std::uint32_t> sizes, expected = field_sizes(sim->particles_);
      r.array("particles.field_sizes", sizes);
      expected.resize(fields_in_version(r.version(), expected.size()));
      if (sizes != expected)
        r.fail("its particles have other fields than those of this gcturb (version " + std::string(config::version) +
               "; the file's: " + headers[i].version + "); start from a snapshot instead (start flag 2)");
      std::size_t k = 0;
      sim->particles_.for_each_field([&](auto& v) {
        std::remove_reference_t<decltype(v)> part;
        const std::string field = "particles." + std::to_string(k);
        if (k++ < expected.size()) r.array(field, part);
        else part.resize(count);  // a field the file's version does not hold
        if (part.size() != count)
          r.fail("record '" + field + "' holds " + std::to_string(part.size()) + " particles, not " +
                 std::to_string(count));
        v.insert(v.end(), part.begin(), part.end());
      });
    }
  } catch (const Error& e) {
    problem = e.what();
  }
  domain::throw_if_any_rank(problem, comm);

  auto local = static_cast<unsigned long long>(sim->particles_.size()), total = 0ull;
  MPI_Allreduce(&local, &total, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, comm);
  if (total != sim->total_particles_)
    throw Error(name(0) + ": the restart set holds " + std::to_string(total) + " particles, its header says " +
                std::to_string(sim->total_particles_));
  sim->forces_.count_gas(sim->particles_);
  sim->check_neighbour_number("the restart set " + io::restart_set_manifest(dir, base, set));
  if (!same_ranks) {
    sim->forces_.decomposition() = {};
    sim->forces_.decompose_at_next_update();  // decompose at the first step
    start_notes.push_back("the restart files were written by " + std::to_string(files) +
                          " ranks; they are redistributed over " + std::to_string(ranks));
  }
  if (statistics_spacing_changed) sim->control_.recount_statistics(sim->integrator_.time());
  sim->control_.add_start_notes(start_notes);
  sim->control_.move_aside_later_snapshots();
  sim->control_.set_restart_set(set);
  std::vector<std::string> notes{"restart from set " + io::restart_set_manifest(dir, base, set) + " (" + name(0) +
                                 (files > 1 ? " to ." + std::to_string(files - 1) : std::string()) + ", step " +
                                 std::to_string(sim->integrator_.step()) + ", t = " + fmt(sim->integrator_.time()) + ")"};
  for (const std::string& why : passed_over)
    notes.push_back("warning: a newer restart set is not usable, so an older one is taken: " + why);
  // What a crashed write left: its temporaries and the files of sets it did not commit.
  if (rank == 0) {
    for (const std::string& path : listing.unfinished) {
      std::error_code ec;
      std::filesystem::remove(path, ec);
      if (ec) problem = path + ": cannot remove this file of an unfinished restart write: " + ec.message();
      else notes.push_back("removed " + path + ", a file of a restart write that did not finish");
    }
  }
  domain::throw_if_any_rank(problem, comm);
  sim->control_.add_start_notes(notes, true);
  return sim;
}

std::unique_ptr<Simulation> Simulation::from_snapshot(params::ParameterSet params, MPI_Comm comm, int number) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  const std::string dir = params.string("OutputDir"), base = params.string("SnapshotFileBase");
  if (number < 0) {
    if (rank == 0) number = last_snapshot_number(dir, base);
    MPI_Bcast(&number, 1, MPI_INT, 0, comm);
    if (number < 0)
      throw Error(params.where("OutputDir") + ": OutputDir '" + dir + "' holds no snapshot " + base +
                  "_NNN to start from (start flag 2)");
  }
  char suffix[16];
  std::snprintf(suffix, sizeof suffix, "_%03d", number);
  const std::string path = dir + "/" + base + suffix;
  ParticleStore particles;
  const int format = static_cast<int>(params.integer("SnapFormat"));
  const io::IcInfo snap = io::read_initial_conditions(path, format, particles, comm);
  const double t = snap.time;
  if (t > params.real("TimeMax"))
    throw Error(path + ": the snapshot's time " + fmt(t) + " is past TimeMax " + fmt(params.real("TimeMax")) +
                " (" + params.where("TimeMax") + ")");

  // Time from the header. Fixed steps stay on their grid TimeBegin + n dt when the snapshot
  // lies on it (so the steps are those of a run that never stopped); otherwise the run
  // begins at the snapshot's time, as Gadget-2 sets TimeBegin to it.
  std::vector<std::string> notes{"start from snapshot " + path + " at t = " + fmt(t)};
  if constexpr (config::Driver::present)
    notes.push_back("note: a snapshot holds no driving state, so the turbulence driving starts its sequence again "
                    "at injection 0 with the random draws of t = 0, and the turbulence log gets a second sequence; "
                    "restart files (start flag 1) continue the sequence (docs/formats.md)");
  std::int64_t index = 0;
  const integrate::Timestep steps = integrate::Timestep::from_params(params);
  const double k = steps.fixed() ? std::round((t - steps.time_begin()) / steps.fixed_step()) : -1;
  if (k >= 0 && steps.fixed_time(static_cast<std::int64_t>(k)) == t) {
    index = static_cast<std::int64_t>(k);
  } else if (t != params.real("TimeBegin")) {
    params.entries.at("TimeBegin") = params::ParameterSet::Entry{exact(t), path, 0};
    notes.push_back("TimeBegin is the snapshot's time " + exact(t));
  }
  auto sim = std::unique_ptr<Simulation>(new Simulation(std::move(params), comm, Start::Snapshot));
  sim->particles_ = std::move(particles);
  sim->control_.mass_table() = snap.mass_table;
  sim->total_particles_ = 0;
  for (auto n : snap.total) sim->total_particles_ += n;
  sim->forces_.count_gas(sim->particles_);
  sim->check_neighbour_number(path);
  sph::wrap_into_box(sim->particles_.position, sim->forces_.hydro().box);
  sim->integrator_.set_start(t, index);
  sim->control_.begin_after_snapshot(number, t);
  sim->control_.add_start_notes(notes);
  sim->control_.move_aside_later_snapshots();
  return sim;
}

}  // namespace gcturb
