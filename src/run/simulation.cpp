#include "run/simulation.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "core/memory_budget.hpp"
#include "domain/decomposition.hpp"
#include "gravity/direct_summation.hpp"
#include "gravity/net_force.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity_mpi.hpp"
#include "io/file_set.hpp"
#include "io/snapshot.hpp"
#include "sph/forces.hpp"

namespace gcturb {

namespace {

constexpr const char* kSofteningKeys[kNumTypes] = {"SofteningGas",   "SofteningHalo",  "SofteningDisk",
                                                   "SofteningBulge", "SofteningStars", "SofteningBndry"};

// Wall-clock accumulation into one of the StepTimers fields.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& sink) : sink_(sink), start_(MPI_Wtime()) {}
  ~ScopedTimer() { sink_ += MPI_Wtime() - start_; }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& sink_;
  double start_;
};

std::string fmt(double x) {
  std::ostringstream o;
  o.precision(10);
  o << x;
  return o.str();
}

}  // namespace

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
      timestep_(integrate::Timestep::from_params(params_)),
      outputs_(integrate::OutputSchedule::from_params(params_)),
      start_(start) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  for (int t = 0; t < kNumTypes; ++t) {
    softening_[t] = params_.real(kSofteningKeys[t]);
    if (softening_[t] < 0)
      throw Error(params_.where(kSofteningKeys[t]) + ": " + kSofteningKeys[t] + ": must not be negative");
  }
  check_output_names();
  setup_hydro();
  // TreePM hook: the mesh of PMGRID > 0 builds (periodic boxes need it with self-gravity)
  if constexpr (config::self_gravity) pm_ = gravity::pm_from_parameters(params_, config::pm_grid);
  domain_update_frequency_ = params_.real("TreeDomainUpdateFrequency");
  tree_gravity_ = params_.string("GravitySolver") == "tree";
  remove_net_force_ = params_.integer("TreeRemoveNetForce") != 0;
  tree_options_.criterion.type = params_.integer("TypeOfOpeningCriterion") == 0
                                     ? gravity::OpeningCriterion::Type::BarnesHut
                                     : gravity::OpeningCriterion::Type::Relative;
  tree_options_.criterion.error_tol_theta = params_.real("ErrTolTheta");
  tree_options_.criterion.error_tol_force_acc = params_.real("ErrTolForceAcc");
  statistics_every_ = params_.real("TimeBetStatistics");
  if (statistics_every_ < 0)
    throw Error(params_.where("TimeBetStatistics") + ": TimeBetStatistics: must not be negative");
  if (start_ != Start::InitialConditions) return;  // from_restart() / from_snapshot() go on

  const io::IcInfo ic = io::read_initial_conditions(params_.string("InitCondFile"),
                                                    static_cast<int>(params_.integer("ICFormat")), particles_, comm_);
  total_particles_ = 0;
  for (auto n : ic.total) total_particles_ += n;
  mass_table_ = ic.mass_table;
  if (total_particles_ == 0) throw Error(params_.string("InitCondFile") + ": the ICs hold no particles");

  check_ic_units(ic);

  count_gas();
  // The density pass keeps every gas particle's neighbours: about 1.2 DesNumNgb 4-byte
  // entries each (sph/density.hpp), refused now rather than as std::bad_alloc in the first step.
  if (hydro_.total_gas > 0)
    require_memory(1.2 * static_cast<double>(params_.integer("DesNumNgb")) * static_cast<double>(hydro_.total_gas) *
                       sizeof(std::uint32_t),
                   params_.where("DesNumNgb") + ": DesNumNgb " + std::to_string(params_.integer("DesNumNgb")) +
                       ": the SPH neighbour lists",
                   std::to_string(hydro_.total_gas) + " gas particles x 1.2 DesNumNgb x 4 bytes");
  // Adaptive steps divide by the softening: a present type with zero softening would give
  // dt = 0 at the first step, so say it now. Without self-gravity the gas's step is the
  // Courant step (Gadget-2's NOGRAVITY): the softening criterion applies to gas only when
  // SofteningGas > 0.
  if (!timestep_.fixed())
    for (int t = 0; t < kNumTypes; ++t)
      if (ic.total[t] > 0 && softening_[t] == 0 && (t != kGasType || config::self_gravity))
        throw Error(params_.where(kSofteningKeys[t]) + ": " + kSofteningKeys[t] +
                    ": is 0 but the ICs hold " + std::to_string(ic.total[t]) + " " + kTypeNames[t] +
                    " particles and steps are adaptive (MaxSizeTimestep != MinSizeTimestep), whose criterion "
                    "sqrt(2 ErrTolIntAccuracy epsilon / |a|) needs epsilon > 0; set it, or use fixed steps");

  // Gadget-2: InitGasTemp > 0 sets the gas's thermal state from a temperature.
  if (const double t_init = params_.real("InitGasTemp"); t_init > 0) {
    const double u = config::Eos::u_from_kt(units_.isothermal_cs2(t_init));
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (particles_.type[i] == kGasType) particles_.internal_energy[i] = u;
  }
  sph::wrap_into_box(particles_.position, hydro_.box);  // Gadget-2 wraps the ICs too
  time_ = params_.real("TimeBegin");
  if (std::abs(ic.time - time_) > 1e-12 * std::max(1.0, std::abs(time_)) && rank_ == 0 && ic.time != 0)
    std::printf("note: the ICs' header time %.10g differs from TimeBegin %.10g; the run starts at TimeBegin\n",
                ic.time, time_);
}

// The ICs' units must be the parameter file's: positions, velocities and masses are used as
// they are, so ICs written in Msun run with a 1e5 Msun mass unit would hold 1e5 times the
// mass. An HDF5 file says its units (/Units); format 1 and 2 cannot, and the log says what
// was assumed.
void Simulation::check_ic_units(const io::IcInfo& ic) {
  if (!ic.has_units) {
    start_notes_.push_back("the ICs " + ic.first_file + " carry no units (format " + std::to_string(ic.format) +
                           "): assumed to be the parameter file's UnitLength_in_cm " + fmt(units_.length_cm) +
                           ", UnitMass_in_g " + fmt(units_.mass_g) + ", UnitVelocity_in_cm_per_s " +
                           fmt(units_.velocity_cm_per_s) + " (the snapshots' /Units say so)");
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

void Simulation::count_gas() {
  auto local = static_cast<std::uint64_t>(std::count(particles_.type.begin(), particles_.type.end(), kGasType));
  MPI_Allreduce(&local, &hydro_.total_gas, 1, MPI_UINT64_T, MPI_SUM, comm_);
}

void Simulation::decompose() {
  ScopedTimer timer(timers_.domain);
  // Balance the tree's cost (interactions per particle) once it is known, counts before.
  const bool costed = tree_gravity_ && have_old_acceleration_;
  decomposition_ = domain::decompose(particles_, costed ? particles_.gravity_cost : std::vector<double>{}, comm_);
  forces_since_decomposition_ = 0;
}

// Gadget-2 re-decomposes once forces for TreeDomainUpdateFrequency x N particles have been
// computed since the last decomposition (with a global step: every
// ceil(TreeDomainUpdateFrequency) steps); in between, drifted particles only move to the
// owner of their new key.
void Simulation::update_domain() {
  if (ranks_ == 1 && !decomposition_.first_key.empty()) {
    // One rank owns everything: the first decomposition ordered the particles (gas first);
    // re-keying them every step would only cost time.
  } else if (static_cast<double>(forces_since_decomposition_) >=
      domain_update_frequency_ * static_cast<double>(total_particles_)) {
    decompose();
  } else {
    ScopedTimer timer(timers_.domain);
    domain::exchange(particles_, decomposition_, comm_);
  }
  spline_support_.resize(particles_.size());
  for (std::size_t i = 0; i < particles_.size(); ++i)
    spline_support_[i] = gravity::kSplineSupportPerPlummer * softening_[particles_.type[i]];
  if constexpr (config::adaptive_gravsoft)  // ADAPTIVE_GRAVSOFT hook
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (particles_.type[i] == kGasType)
        spline_support_[i] = gravity::adaptive_gas_support(particles_.smoothing_length[i], softening_[kGasType]);
}

void Simulation::compute_forces() {
  update_domain();
  {
    ScopedTimer timer(timers_.hydro);
    compute_hydro();
  }
  {
    ScopedTimer timer(timers_.gravity);
    if constexpr (config::self_gravity) {
      if (tree_gravity_) {
        // Gadget-2's relative criterion needs |a_old|; the first computation uses Barnes-Hut.
        static const std::vector<double> none;
        const auto& old = have_old_acceleration_ ? particles_.old_self_gravity : none;
        const auto cost = pm_ ? gravity::treepm_gravity_mpi(particles_, spline_support_, old, units_.G, tree_options_,
                                                            *pm_, comm_)  // TreePM hook
                              : gravity::tree_gravity_mpi(particles_, spline_support_, old, units_.G, tree_options_,
                                                          comm_);
        for (std::size_t i = 0; i < particles_.size(); ++i) particles_.gravity_cost[i] = cost[i];
        // TreeRemoveNetForce hook: the tree's net self-force is pure error (net_force.hpp)
        if (remove_net_force_) gravity::remove_net_force(particles_.mass, particles_.gravity_acceleration, comm_);
      } else {
        gravity::direct_summation(particles_, spline_support_, units_.G, comm_);
      }
      for (std::size_t i = 0; i < particles_.size(); ++i)
        particles_.old_self_gravity[i] = norm(particles_.gravity_acceleration[i]);
      have_old_acceleration_ = true;
    } else {
      std::fill(particles_.gravity_acceleration.begin(), particles_.gravity_acceleration.end(), Vec3{});
      std::fill(particles_.potential.begin(), particles_.potential.end(), 0.0);
    }
  }
  if constexpr (config::Potential::present) {
    ScopedTimer timer(timers_.potential);
    for (std::size_t i = 0; i < particles_.size(); ++i) {
      particles_.gravity_acceleration[i] += potential_.acceleration(particles_.position[i]);
      particles_.potential[i] += potential_.potential(particles_.position[i]);
    }
  }
  forces_since_decomposition_ += static_cast<long long>(total_particles_);
  forces_total_ += static_cast<long long>(total_particles_);
}

void Simulation::kick(double dt) {
  ScopedTimer timer(timers_.kick);
  for (std::size_t i = 0; i < particles_.size(); ++i)
    frame_.kick(particles_.velocity[i], particles_.position[i],
                particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i], dt);
  // The energy the SPH forces of this kick take from the orbits (docs/physics.md, "Energy
  // budget"): each half kick integrates the rates of the forces it applies.
  sph_heating_ += hydro_.heating_rate * dt;
  external_work_ += hydro_.external_work_rate * dt;
  // Entropy formulation: A advances with the viscous dA/dt in the same half kicks.
  if constexpr (config::Eos::entropy_evolves)
    for (std::size_t i = 0, n = particles_.count_gas(); i < n; ++i)
      particles_.entropy[i] += particles_.entropy_rate[i] * dt;
}

void Simulation::drift(double dt) {
  ScopedTimer timer(timers_.drift);
  for (std::size_t i = 0; i < particles_.size(); ++i) particles_.position[i] += particles_.velocity[i] * dt;
  sph::wrap_into_box(particles_.position, hydro_.box);  // periodic boxes only
}

// The smallest step any particle asks for (Springel 2005 eq. 34, and the potential's limit).
double Simulation::adaptive_step() const {
  double local = timestep_.max_step();
  std::size_t limiting = particles_.size();
  const std::size_t n_gas = particles_.count_gas();
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const double eps = softening_[particles_.type[i]];
    double dt = i < n_gas && eps == 0  // gas without self-gravity: the Courant step alone
                    ? std::numeric_limits<double>::infinity()
                    : timestep_.acceleration_criterion(
                          eps, norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i]));
    if (i < n_gas)  // Gadget-2's Courant criterion from the signal velocity
      dt = std::min(dt, sph::courant_timestep(hydro_.parameters.courant_fac, particles_.smoothing_length[i],
                                              particles_.max_signal_velocity[i]));
    if constexpr (config::Potential::present)
      dt = std::min(dt, potential_.timestep(particles_.position[i], particles_.velocity[i]));
    if (dt < local) { local = dt; limiting = i; }
  }
  double global = local;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, MPI_MIN, comm_);
  if (global < timestep_.min_step() && local == global && limiting < particles_.size()) {
    const std::size_t i = limiting;
    const Vec3 x = particles_.position[i];
    throw Error("time step " + fmt(global) + " below MinSizeTimestep " + fmt(timestep_.min_step()) + " at t = " +
                fmt(time_) + ", asked for by particle ID " + std::to_string(particles_.id[i]) + " (" +
                kTypeNames[particles_.type[i]] + ") at (" + fmt(x.x) + ", " + fmt(x.y) + ", " + fmt(x.z) +
                ") with |a| = " + fmt(norm(particles_.gravity_acceleration[i] + particles_.hydro_acceleration[i])) +
                (i < n_gas ? ", h = " + fmt(particles_.smoothing_length[i]) + ", v_signal = " +
                                 fmt(particles_.max_signal_velocity[i])
                           : std::string()));
  }
  if (global < timestep_.min_step()) {
    // Another rank holds the particle and throws; wait for its abort rather than go on.
    MPI_Barrier(comm_);
  }
  return global;
}

EnergyBudget Simulation::energy_budget() const {
  // Sums in this order: thermal[6], potential[6], kinetic[6], mass[6], external, frame.
  std::array<double, 4 * kNumTypes + 2> local{};
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    const int t = particles_.type[i];
    const double m = particles_.mass[i];
    double phi_external = 0;
    if constexpr (config::Potential::present) phi_external = potential_.potential(particles_.position[i]);
    if (t == kGasType) local[t] += m * particles_.internal_energy[i];
    // Self-gravity counts each pair once (1/2); the external potential acts on each particle.
    local[kNumTypes + t] += 0.5 * m * (particles_.potential[i] - phi_external) + m * phi_external;
    local[2 * kNumTypes + t] += 0.5 * m * norm2(particles_.velocity[i]);
    local[3 * kNumTypes + t] += m;
    local[4 * kNumTypes] += m * phi_external;
    if constexpr (config::Frame::present) local[4 * kNumTypes + 1] += m * frame_.potential(particles_.position[i]);
  }
  std::array<double, 4 * kNumTypes + 2> sum{};
  MPI_Allreduce(local.data(), sum.data(), static_cast<int>(sum.size()), MPI_DOUBLE, MPI_SUM, comm_);
  EnergyBudget e;
  e.time = time_;
  for (int t = 0; t < kNumTypes; ++t) {
    e.thermal[t] = sum[t];
    e.potential[t] = sum[kNumTypes + t];
    e.kinetic[t] = sum[2 * kNumTypes + t];
    e.mass[t] = sum[3 * kNumTypes + t];
  }
  e.external_potential = sum[4 * kNumTypes];
  e.frame_potential = sum[4 * kNumTypes + 1];
  e.injected_outflow = injected_outflow_;
  e.injected_turbulence = injected_turbulence_;
  e.sph_heating = sph_heating_;
  e.external_work = external_work_;
  return e;
}

void Simulation::write_snapshot() {
  ScopedTimer timer(timers_.snapshot);
  char number[16];
  std::snprintf(number, sizeof number, "_%03d", snapshot_number_);
  const std::string base = params_.string("OutputDir") + "/" + params_.string("SnapshotFileBase") + number;
  io::SnapshotMeta meta;
  meta.time = time_;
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
  const int format = static_cast<int>(params_.integer("SnapFormat"));
  const int files = static_cast<int>(params_.integer("NumFilesPerSnapshot"));
  io::write_snapshot(base, format, files, particles_, meta, comm_);
  log_->info("wrote snapshot " + io::snapshot_file_name(base, format, files, 0) +
             (files > 1 ? " (and " + std::to_string(files - 1) + " more files)" : "") + " at t = " + fmt(time_));
  ++snapshot_number_;
}

// Writes every snapshot whose time has been reached. With fixed steps an output time between
// two steps is written at the first step after it (the step is not changed), and the log says so.
void Simulation::write_outputs_due(double dt) {
  const double tol = 1e-9 * std::max(dt, std::numeric_limits<double>::min());
  while (!outputs_.done() && outputs_.next_time() <= time_ + tol) {
    if (outputs_.next_time() < time_ - tol)
      log_->info("note: output time " + fmt(outputs_.next_time()) + " falls between fixed steps; written at t = " +
                 fmt(time_));
    write_snapshot();
    outputs_.advance();
  }
}

void Simulation::write_statistics_if_due(bool force) {
  const double t0 = timestep_.time_begin();
  const bool due = force || statistics_every_ == 0 ||
                   time_ >= t0 + static_cast<double>(statistics_count_) * statistics_every_ -
                                1e-9 * statistics_every_;
  if (!due) return;
  log_->energy(energy_budget());
  if (statistics_every_ > 0)
    while (t0 + static_cast<double>(statistics_count_) * statistics_every_ <= time_ + 1e-9 * statistics_every_)
      ++statistics_count_;
}

Simulation::End Simulation::run() {
  wall_start_ = MPI_Wtime();
  const std::filesystem::path out = params_.string("OutputDir");
  if (rank_ == 0) {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec || !std::filesystem::is_directory(out))
      throw Error(params_.where("OutputDir") + ": OutputDir: cannot create directory '" + out.string() +
                  "': " + (ec ? ec.message() : "a file of that name exists"));
    output_lock_ = io::OutputDirLock(out.string());
    params_.write_used_values((out / "parameters-usedvalues").string());
  }
  MPI_Barrier(comm_);
  log_ = std::make_unique<RunLog>(params_, rank_, ranks_, start_ != Start::InitialConditions, log_lengths_);
  log_->info(std::string("gcturb ") + config::version + ", " + config::build_flags);
  for (const std::string& note : start_notes_) log_->info(note);
  log_->info("running on " + std::to_string(ranks_) + " MPI ranks, " + std::to_string(total_particles_) +
             " particles");
  log_->info(timestep_.describe());
  if constexpr (config::self_gravity)
    log_->info(tree_gravity_ ? "self-gravity by the octree (TypeOfOpeningCriterion " +
                                   std::to_string(params_.integer("TypeOfOpeningCriterion")) + ", ErrTolForceAcc " +
                                   fmt(params_.real("ErrTolForceAcc")) + ", ErrTolTheta " +
                                   fmt(params_.real("ErrTolTheta")) + ", quadrupoles)"
                             : "self-gravity by direct summation (GravitySolver direct)");

  if (start_ == Start::RestartFiles) {
    // The restart files hold the forces of the current positions: the loop goes straight on.
    log_->info("continuing from the restart files at step " + std::to_string(step_) + ", t = " + fmt(time_));
  } else {
    forces_since_decomposition_ = std::numeric_limits<long long>::max();  // decompose first
    compute_forces();
    write_statistics_if_due(true);
    write_outputs_due(timestep_.fixed() ? timestep_.fixed_step() : timestep_.max_step());
  }

  const double t_max = timestep_.time_max();
  const double time_limit = params_.real("TimeLimitCPU");
  double wall_last = MPI_Wtime(), wall_recent = 0;
  while (time_ < t_max) {
    const double step_wall_start = MPI_Wtime();
    double t_next;
    if (timestep_.fixed()) {
      t_next = timestep_.fixed_time(fixed_index_ + 1);
    } else {
      // Shorten the step to end exactly on the next output time or TimeMax.
      double dt = adaptive_step();
      double target = t_max;
      if (!outputs_.done()) target = std::min(target, outputs_.next_time());
      t_next = time_ + dt >= target * (1 - 1e-12) ? target : time_ + dt;
      if (t_next <= time_) t_next = target;
    }
    const double dt = t_next - time_;
    log_->begin_step(step_, time_, dt);

    kick(0.5 * dt);
    drift(dt);
    time_ = t_next;
    hydro_.predict_dt = 0.5 * dt;
    hydro_.step = dt;
    compute_forces();
    kick(0.5 * dt);
    sync_internal_energy();
    if constexpr (config::Outflow::present) {
      // Thesis eq. 4.7, on the synchronised velocities after the kick.
      ScopedTimer timer(timers_.sources);
      double added = outflow_.apply(particles_, units_), total = 0;
      MPI_Allreduce(&added, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
      injected_outflow_ += total;
    }
    ++step_;
    if constexpr (config::Driver::present) {
      // Turbulence driving hook (thesis eq. 4.4): on the synchronised x and v, every N_t steps.
      ScopedTimer timer(timers_.sources);
      injected_turbulence_ += driver_.drive(particles_, step_, time_, comm_, *log_);
    }
    ++fixed_index_;
    watchdog_.check(particles_, {injected_turbulence_, injected_outflow_, sph_heating_, external_work_, driver_.last_kick_speed()},
                    step_, time_, dt, comm_, log_.get());  // before the step's outputs (src/run/watchdog.hpp)

    write_statistics_if_due(time_ >= t_max);
    write_outputs_due(dt);
    const double now = MPI_Wtime();
    timers_.total = wall_earlier_jobs_ + (now - wall_start_);
    const double wall_step = now - step_wall_start;
    wall_recent = step_ == 1 ? wall_step : 0.9 * wall_recent + 0.1 * wall_step;
    log_->timings(step_, time_, dt, static_cast<long long>(total_particles_), forces_total_, 1.0);
    log_->cpu(step_, time_, timers_);
    if (now - wall_last > 1.0 || time_ >= t_max || step_ <= 1) {
      log_->progress(step_, time_, dt, wall_recent, (t_max - time_) / dt * wall_recent, hydro_progress());
      wall_last = now;
    }
    // TimeLimitCPU: Gadget-2 stops at 85% of it so that restart files can still be written.
    double elapsed = now - wall_start_;
    MPI_Bcast(&elapsed, 1, MPI_DOUBLE, 0, comm_);
    if (elapsed > 0.85 * time_limit && time_ < t_max) {
      log_->info("stopping at t = " + fmt(time_) + ": 85% of TimeLimitCPU (" + fmt(time_limit) +
                 " s) used; continue with start flag 1");
      write_restart_files();
      // Gadget-2's ResubmitOn: the restart files are in place, so the job may follow itself.
      if (params_.integer("ResubmitOn") != 0 && rank_ == 0) {
        log_->info("ResubmitOn: running " + params_.string("ResubmitCommand"));
        if (std::system(params_.string("ResubmitCommand").c_str()) != 0)
          log_->info("warning: ResubmitCommand did not exit with status 0");
      }
      return End::StoppedAtTimeLimit;
    }
    if (time_ < t_max && elapsed - elapsed_at_last_restart_ >= params_.real("CpuTimeBetRestartFile")) {
      write_restart_files();
      elapsed_at_last_restart_ = elapsed;
    }
  }
  if (time_ >= t_max) {
    write_restart_files();  // Gadget-2 too: a restart may go on past TimeMax
    log_->info("reached TimeMax " + fmt(t_max) + " after " + std::to_string(step_) + " steps in " +
               format_duration(MPI_Wtime() - wall_start_));
  }
  return End::ReachedTimeMax;
}

}  // namespace gcturb
