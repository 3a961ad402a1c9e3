#include "run/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/error.hpp"
#include "core/memory_budget.hpp"
#include "core/threads.hpp"
#include "domain/decomposition.hpp"
#include "io/file_set.hpp"
#include "io/snapshot.hpp"
#include "run/run_helpers.hpp"

namespace gcturb {

using run_detail::fmt;
using run_detail::ScopedTimer;

namespace {
// The ICs are looked for before the modules are built: the turbulence driver builds its cube
// library at construction (minutes at 128^3), and a mistyped InitCondFile should not wait for
// it. Every rank looks, so that every rank throws the same error.
const params::ParameterSet& with_ics_found(const params::ParameterSet& p, Simulation::Start start) {
  if (start == Simulation::Start::InitialConditions)
    io::find_file_set(p.string("InitCondFile"), static_cast<int>(p.integer("ICFormat")));
  return p;
}
}  // namespace

Simulation::Simulation(params::ParameterSet params, MPI_Comm comm, Start start)
    : params_(std::move(params)),
      units_(Units::from_params(with_ics_found(params_, start))),
      comm_(comm),
      potential_(config::Potential::from_params(params_, units_)),
      frame_(config::Frame::from_params(params_, units_)),
      outflow_(config::Outflow::from_params(params_, units_)),
      driver_(config::Driver::from_params(params_, units_, comm)),
      forces_(params_, units_, potential_, comm, timers_),
      control_(params_, units_, potential_, frame_, forces_.hydro().external_pressure, timers_, comm),
      integrator_(params_, particles_, total_particles_, frame_, potential_, driver_, control_.outputs(), forces_,
                  energy_, timers_, comm),
      start_(start) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  check_output_names();
  if (start_ != Start::InitialConditions) return;  // from_restart() / from_snapshot() go on

  const io::IcInfo ic = io::read_initial_conditions(params_.string("InitCondFile"),
                                                    static_cast<int>(params_.integer("ICFormat")), particles_, comm_);
  total_particles_ = 0;
  for (auto n : ic.total) total_particles_ += n;
  control_.mass_table() = ic.mass_table;
  if (total_particles_ == 0) throw Error(params_.string("InitCondFile") + ": the ICs hold no particles");

  check_ic_units(ic);

  forces_.count_gas(particles_);
  check_neighbour_number(ic.first_file);
  // The density pass keeps every gas particle's neighbours: about 1.2 DesNumNgb 4-byte
  // entries each (sph/density.hpp), refused now rather than as std::bad_alloc in the first step.
  const std::uint64_t total_gas = forces_.hydro().total_gas;
  if (total_gas > 0)
    require_memory(1.2 * static_cast<double>(params_.integer("DesNumNgb")) * static_cast<double>(total_gas) *
                       sizeof(std::uint32_t),
                   params_.where("DesNumNgb") + ": DesNumNgb " + std::to_string(params_.integer("DesNumNgb")) +
                       ": the SPH neighbour lists",
                   std::to_string(total_gas) + " gas particles x 1.2 DesNumNgb x 4 bytes");
  // Adaptive steps divide by the softening: a present type with zero softening would give
  // dt = 0 at the first step, so say it now. Without self-gravity the gas's step is the
  // Courant step (Gadget-2's NOGRAVITY): the softening criterion applies to gas only when
  // SofteningGas > 0.
  if (!integrator_.timestep().fixed())
    for (int t = 0; t < kNumTypes; ++t)
      if (ic.total[t] > 0 && forces_.softening(t) == 0 && (t != kGasType || config::self_gravity))
        throw Error(params_.where(run::ForcePipeline::softening_key(t)) + ": " + run::ForcePipeline::softening_key(t) +
                    ": is 0 but the ICs hold " + std::to_string(ic.total[t]) + " " + kTypeNames[t] +
                    " particles and steps are adaptive (MaxSizeTimestep != MinSizeTimestep), whose criterion "
                    "sqrt(2 ErrTolIntAccuracy epsilon / |a|) needs epsilon > 0; set it, or use fixed steps");

  // Gadget-2: InitGasTemp > 0 sets the gas's thermal state from a temperature.
  if (const double t_init = params_.real("InitGasTemp"); t_init > 0) {
    const double u = config::Eos::u_from_kt(units_.isothermal_cs2(t_init));
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (particles_.type[i] == kGasType) particles_.internal_energy[i] = u;
  }
  sph::wrap_into_box(particles_.position, forces_.hydro().box);  // Gadget-2 wraps the ICs too
  const double time_begin = params_.real("TimeBegin");
  integrator_.set_start(time_begin, 0);
  if (std::abs(ic.time - time_begin) > 1e-12 * std::max(1.0, std::abs(time_begin)) && rank_ == 0 && ic.time != 0)
    std::printf("note: the ICs' header time %.10g differs from TimeBegin %.10g; the run starts at TimeBegin\n",
                ic.time, time_begin);
}

// The ICs' units must be the parameter file's: positions, velocities and masses are used as
// they are, so ICs written in Msun run with a 1e5 Msun mass unit would hold 1e5 times the
// mass. An HDF5 file says its units (/Units); format 1 and 2 cannot, and the log says what
// was assumed.
void Simulation::check_ic_units(const io::IcInfo& ic) {
  if (!ic.has_units) {
    control_.add_start_notes({"the ICs " + ic.first_file + " carry no units (format " + std::to_string(ic.format) +
                              "): assumed to be the parameter file's UnitLength_in_cm " + fmt(units_.length_cm) +
                              ", UnitMass_in_g " + fmt(units_.mass_g) + ", UnitVelocity_in_cm_per_s " +
                              fmt(units_.velocity_cm_per_s) + " (the snapshots' /Units say so)"});
    return;
  }
  const struct {
    const char* key;
    double in_file, in_params;
  } units[] = {{"UnitLength_in_cm", ic.unit_length_cm, units_.length_cm},
               {"UnitMass_in_g", ic.unit_mass_g, units_.mass_g},
               {"UnitVelocity_in_cm_per_s", ic.unit_velocity_cm_per_s, units_.velocity_cm_per_s}};
  const std::string where = params_.where("UnitMass_in_g");  // a required key: "file:line"
  const std::string parameter_file = where.substr(0, where.rfind(':'));
  std::string mismatch;
  for (const auto& u : units)
    if (std::abs(u.in_file - u.in_params) > 1e-6 * u.in_params)
      mismatch += std::string(mismatch.empty() ? "" : "; ") + u.key + " " + fmt(u.in_params) + " (" +
                  params_.where(u.key) + ") but " + fmt(u.in_file) + " in " + ic.first_file + "/Units";
  if (!mismatch.empty())
    throw Error(ic.first_file + ": the ICs were written in other units than the parameter file's: " + mismatch +
                ". Write the ICs in the parameter file's units (gcturb-ics --units-from " + parameter_file +
                ") or give the parameter file the ICs' units");
}

// A file name key (SnapshotFileBase, EnergyFile, ...) may name a file in a directory below
// OutputDir, which gcturb does not create: it must exist now, not at the first output.
void Simulation::check_output_names() const {
  const std::filesystem::path out = params_.string("OutputDir");
  for (const params::KeySpec& spec : params::registry()) {
    if (spec.type != params::ValueType::String || spec.unit != "file name" || !params_.entries.count(spec.name)) continue;
    const std::filesystem::path name = params_.string(spec.name);
    if (!name.has_parent_path()) continue;
    const std::filesystem::path directory = out / name.parent_path();
    std::error_code ec;
    if (!std::filesystem::is_directory(directory, ec))
      throw Error(params_.where(spec.name) + ": " + std::string(spec.name) + ": the directory '" + directory.string() +
                  "' does not exist (gcturb creates OutputDir, but not directories below it: create it first)");
  }
}

// The neighbour number's bounds that need the gas (docs/parameters.md, DesNumNgb), refused
// before OutputDir is written. A kernel cannot hold more particles than there are: with
// DesNumNgb above the gas count every h spans all the gas (or stops at its cap) and the
// densities resolve nothing. A particle alone counts (4 pi/3) norm shape(0) neighbours (thesis
// eq. 2.4 with rho = m W(0, h); 10.7 for the cubic spline), so the target's upper end
// DesNumNgb + MaxNumNgbDeviation must lie above that (sph/density.hpp says so only at the first
// density, after the outputs have begun).
void Simulation::check_neighbour_number(const std::string& gas_from) const {
  const std::uint64_t total_gas = forces_.hydro().total_gas;
  if (total_gas == 0) return;
  const long long des_num_ngb = params_.integer("DesNumNgb");
  if (static_cast<std::uint64_t>(des_num_ngb) > total_gas)
    throw Error(params_.where("DesNumNgb") + ": DesNumNgb " + std::to_string(des_num_ngb) + " is larger than the " +
                std::to_string(total_gas) + " gas particles of " + gas_from +
                ": a kernel cannot hold more neighbours than there are gas particles (set DesNumNgb <= " +
                std::to_string(total_gas) + ")");
  using Kernel = config::Kernel;
  const double alone = 4.0 * std::numbers::pi / 3.0 * Kernel::norm * Kernel::shape(0.0);
  const double deviation = params_.real("MaxNumNgbDeviation");
  if (!(static_cast<double>(des_num_ngb) + deviation > alone))
    throw Error(params_.where("MaxNumNgbDeviation") + ": DesNumNgb + MaxNumNgbDeviation = " +
                fmt(static_cast<double>(des_num_ngb) + deviation) + " (DesNumNgb from " + params_.where("DesNumNgb") +
                ") is not above the " + fmt(alone, 4) + " neighbours a particle counts alone with the " + Kernel::name +
                " kernel (thesis eq. 2.4): no smoothing length reaches it");
}

// What runs: the rank and particle count, the time steps, the gravity solver (info.txt).
std::vector<std::string> Simulation::what_runs() const {
  const int threads = omp_get_max_threads();
  std::vector<std::string> lines{"running on " + std::to_string(ranks_) + " MPI ranks x " + std::to_string(threads) +
                                     (threads == 1 ? " thread, " : " threads, ") + std::to_string(total_particles_) +
                                     " particles",
                                 integrator_.timestep().describe()};
  int cores = cores_available();  // the fewest of any rank
  MPI_Allreduce(MPI_IN_PLACE, &cores, 1, MPI_INT, MPI_MIN, comm_);
  if (cores > 0 && threads > cores)
    lines.push_back("note: " + std::to_string(threads) + " threads per rank (OMP_NUM_THREADS), but a rank may run on " +
                    "only " + std::to_string(cores) + (cores == 1 ? " core" : " cores") +
                    " (its CPU affinity: mpirun binds each rank to one core when it starts two or fewer), so its "
                    "threads share " + (cores == 1 ? "it" : "them") + "; start with mpirun --bind-to none, or --map-by "
                    "slot:PE=" + std::to_string(threads));
  if constexpr (config::self_gravity)
    lines.push_back(forces_.tree_gravity() ? "self-gravity by the octree (TypeOfOpeningCriterion " +
                                                 std::to_string(params_.integer("TypeOfOpeningCriterion")) +
                                                 ", ErrTolForceAcc " + fmt(params_.real("ErrTolForceAcc")) +
                                                 ", ErrTolTheta " + fmt(params_.real("ErrTolTheta")) +
                                                 (params_.integer("TreeQuadrupoles") ? ", quadrupoles)" : ", monopoles)")
                                           : "self-gravity by direct summation (GravitySolver direct)");
  return lines;
}

}  // namespace gcturb
