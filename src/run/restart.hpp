// Restarts as Gadget-2 users know them (docs/formats.md, "Restart files"):
//   gcturb run.param 1        continue from the newest complete restart set in OutputDir
//                             (OutputDir/RestartFile-N.<rank>, io/restart_set.hpp)
//   gcturb run.param 2 [N]    start from snapshot N in OutputDir (the last one written if N
//                             is not given), at the snapshot's time, numbering outputs on
// The state of a run besides its particles is the RunState below; Simulation's
// run_state()/restore() copy it out and in, and src/run/restart.cpp writes and reads it with
// the particles, the decomposition, the parameters and the modules' own state.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "core/run_log.hpp"

namespace gcturb {

// Everything of the time loop's state that is not a particle field.
struct RunState {
  double time = 0;
  long step = 0;
  std::int64_t fixed_index = 0;     // fixed steps: t = TimeBegin + fixed_index * dt
  std::uint64_t next_output = 0;    // index of the next output time in the schedule
  double next_output_time = 0;      // its time (+inf when the schedule is done)
  int snapshot_number = 0;          // number of the next snapshot file
  std::int64_t statistics_count = 0;
  bool have_old_acceleration = false;
  double injected_outflow = 0, injected_turbulence = 0;  // cumulative, all ranks
  long long forces_since_decomposition = 0, forces_total = 0;
  bool have_entropy = false;        // SPH: A was set from u after the first density
  double hydro_predict_dt = 0;      // SPH: how far v and A are predicted at the force time
  double hydro_step = 0;            // SPH: the step just ended (the viscosity limiter's)
  double sph_heating = 0, external_work = 0;  // cumulative, all ranks (energy.txt)
  double hydro_heating_rate = 0, hydro_external_work_rate = 0;  // of the forces in the store
  StepTimers timers;                // cumulative over every job of the run (cpu.txt)
  // Individual steps (format version 4): a set written at TimeMax comes before the bin lines
  // of the step that ended there (timebins.txt, timings.txt, cpu.txt), which only the
  // continued run can log, once it has begun the next steps (src/run/time_loop.cpp).
  bool log_step_end = false;
  double last_step = 0;             // that step's length (timings.txt's dt)
  // Individual steps (format version 5): the force evaluations of each bin since the last
  // timebins.txt line.
  std::array<long long, 31> forces_per_bin{};
  // (format version 6) This rank's work since the last timings.txt line (gravity
  // interactions, SPH pairs): a set written at TimeMax before that step's lines holds its work.
  std::array<double, 2> work{};

  // Every member with its record name, in file order: a new member is added here too.
  template <class F>
  void for_each_member(F&& f) {
    f("time", time); f("step", step); f("fixed_index", fixed_index); f("next_output", next_output);
    f("next_output_time", next_output_time); f("snapshot_number", snapshot_number);
    f("statistics_count", statistics_count); f("have_old_acceleration", have_old_acceleration);
    f("injected_outflow", injected_outflow); f("injected_turbulence", injected_turbulence);
    f("forces_since_decomposition", forces_since_decomposition); f("forces_total", forces_total);
    f("have_entropy", have_entropy); f("hydro_predict_dt", hydro_predict_dt); f("hydro_step", hydro_step);
    f("timers", timers); f("sph_heating", sph_heating); f("external_work", external_work);
    f("hydro_heating_rate", hydro_heating_rate); f("hydro_external_work_rate", hydro_external_work_rate);
    f("log_step_end", log_step_end); f("last_step", last_step); f("forces_per_bin", forces_per_bin);
    f("work", work);
  }
  // The format version that added a member (older files do not hold it: it keeps its default).
  static std::uint32_t version_added(std::string_view name) {
    if (name == "work") return 6;
    if (name == "forces_per_bin") return 5;
    return name == "log_step_end" || name == "last_step" ? 4 : 0;
  }
};

// The keys a restart may change (Gadget-2 begrun.c copies these from the new parameter
// file; MaxSizeTimestep and MinSizeTimestep are not among them here, because fixed steps are
// TimeBegin + n dt from the integer n). Any other key keeps the value the run started with.
bool may_change_on_restart(std::string_view key);

// The parameters of a restart: `now` (the file just read) with every key that must not
// change set back to the value in `stored` (the restart file's), and one warning per such key
// whose value differs. `stored_where` names the restart file in the warnings.
params::ParameterSet merge_restart_parameters(params::ParameterSet now,
                                              const std::vector<std::pair<std::string, std::string>>& stored,
                                              const std::string& stored_where, std::vector<std::string>& warnings);

// The number of the last snapshot OutputDir/SnapshotFileBase_NNN (any format, one file or a
// set), or -1 when there is none. Serial.
int last_snapshot_number(const std::string& output_dir, const std::string& base);

// Renames every snapshot file of number >= `first` (base_NNN, base_NNN.hdf5, base_NNN.K,
// base_NNN.K.hdf5) to NAME.bak-K with the smallest free K, so that a restarted run, which
// writes those numbers again, overwrites nothing. Returns the renamed files. Serial.
std::vector<std::string> move_aside_snapshots_from(const std::string& output_dir, const std::string& base, int first);

}  // namespace gcturb
