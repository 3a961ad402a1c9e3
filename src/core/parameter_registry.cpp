// The engine's keys of the parameter file, and registry(): engine, potential and turbulence
// keys in one table. Gadget-2's keys keep Gadget-2's names, types and meaning (Springel 2005;
// Gadget-2 user guide §6); the keys Gadget-2 requires but gcturb can default get Gadget-2's
// usual values, so a thesis-era parameter file runs unchanged (docs/parameters.md).
#include <set>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "core/params.hpp"

namespace gcturb::params {

namespace {

KeySpec required_key(std::string_view name, ValueType type, std::string_view unit, Group group,
                     std::string_view allowed, std::string_view meaning) {
  return {name, type, "", true, unit, "", meaning, group, allowed};
}

KeySpec key(std::string_view name, ValueType type, std::string_view default_value,
            std::string_view unit, Group group, std::string_view allowed,
            std::string_view meaning) {
  return {name, type, default_value, false, unit, "", meaning, group, allowed};
}

}  // namespace

std::vector<KeySpec> engine_keys() {
  using enum ValueType;
  using G = Group;
  std::vector<KeySpec> keys = {
      // --- files and output ---------------------------------------------------------------
      required_key("InitCondFile", String, "path", G::Files, "",
                   "initial conditions, read in ICFormat (a multi-file IC is named without "
                   "its .0, .1, ... suffix, as in Gadget-2)"),
      required_key("OutputDir", String, "path", G::Files, "",
                   "directory of the snapshots, log files, restart files and "
                   "parameters-usedvalues"),
      key("SnapshotFileBase", String, "snapshot", "file name", G::Files, "",
          "snapshots are OutputDir/SnapshotFileBase_NNN (.hdf5 for SnapFormat 3)"),
      key("EnergyFile", String, "energy.txt", "file name", G::Files, "",
          "energy log (in OutputDir): kinetic, potential, thermal energy every "
          "TimeBetStatistics"),
      key("InfoFile", String, "info.txt", "file name", G::Files, "",
          "step log (in OutputDir): step number, time and timestep of every step"),
      key("TimingsFile", String, "timings.txt", "file name", G::Files, "",
          "timings log (in OutputDir): time spent on the force computation per step"),
      key("CpuFile", String, "cpu.txt", "file name", G::Files, "",
          "CPU log (in OutputDir): accumulated time per part of the code"),
      key("RestartFile", String, "restart", "file name", G::Files, "",
          "base name of the restart sets, OutputDir/RestartFile-N.<rank> and RestartFile-N.set"),
      key("OutputListFilename", String, "", "path", G::Files, "",
          "file of snapshot times, one per line; read when OutputListOn is 1"),
      key("OutputListOn", Integer, "0", "-", G::Files, "0,1",
          "1: snapshots at the times in OutputListFilename; 0: at TimeOfFirstSnapshot + n "
          "TimeBetSnapshot"),
      key("ICFormat", Integer, "1", "-", G::Files, "1,2,3",
          "format of the IC file: 1 Gadget format 1 (binary), 2 Gadget format 2 (format 1 with "
          "block labels), 3 HDF5"),
      key("SnapFormat", Integer, "3", "-", G::Files, "1,2,3",
          "format of the snapshots: 1 Gadget format 1 (binary), 2 Gadget format 2, 3 HDF5"),
      key("NumFilesPerSnapshot", Integer, "1", "-", G::Files, ">= 1, <= 65536",
          "number of files each snapshot is split into"),
      key("NumFilesWrittenInParallel", Integer, "1", "-", G::Files, ">= 1, <= 65536",
          "number of snapshot files written at the same time"),
      key("BufferSize", Integer, "30", "MB", G::Files, ">= 1, <= 65536",
          "Gadget-2's I/O buffer: a snapshot file reaches the rank that writes it in pieces of at most this many MB of particle records"),
      key("OutputAcceleration", Integer, "0", "-", G::Files, "0,1",
          "1: snapshots carry each particle's acceleration (Gadget-2's OUTPUTACCELERATION as a "
          "run-time switch)"),
      key("OutputPotential", Integer, "0", "-", G::Files, "0,1",
          "1: snapshots carry each particle's gravitational potential (Gadget-2's "
          "OUTPUTPOTENTIAL as a run-time switch)"),
      key("OutputInDoublePrecision", Integer, "0", "-", G::Files, "0,1",
          "1: snapshots hold 8-byte floats (GADGET-3/4's OUTPUT_IN_DOUBLEPRECISION); 0: 4-byte "
          "floats as Gadget-2 writes, which SPLASH's format-1 reader expects"),

      // --- times and run control ----------------------------------------------------------
      required_key("TimeBegin", Real, "code time", G::Times, "",
                   "time of the initial conditions"),
      required_key("TimeMax", Real, "code time", G::Times, "",
                   "time at which the run ends (>= TimeBegin; equal: compute the forces once "
                   "and write the first snapshot)"),
      required_key("TimeBetSnapshot", Real, "code time", G::Times, "",
                   "interval between snapshots (> 0 when OutputListOn is 0)"),
      required_key("TimeOfFirstSnapshot", Real, "code time", G::Times, "",
                   "time of the first snapshot (equal to TimeBegin: a snapshot of the initial "
                   "state)"),
      key("TimeBetStatistics", Real, "0", "code time", G::Times, ">= 0",
          "interval between lines of EnergyFile (0: every step)"),
      key("TimeLimitCPU", Real, "1e10", "s", G::Times, "> 0",
          "wall-clock limit of the run: it writes restart files and stops before reaching it"),
      key("CpuTimeBetRestartFile", Real, "3600", "s", G::Times, "> 0",
          "wall-clock interval between restart files"),
      key("ResubmitOn", Integer, "0", "-", G::Times, "0,1",
          "1: run ResubmitCommand when the run stops at TimeLimitCPU"),
      key("ResubmitCommand", String, "", "command", G::Times, "",
          "command that resubmits the job, run when ResubmitOn is 1"),

      // --- units --------------------------------------------------------------------------
      required_key("UnitLength_in_cm", Real, "cm", G::Units, "> 0", "code unit of length"),
      required_key("UnitMass_in_g", Real, "g", G::Units, "> 0", "code unit of mass"),
      required_key("UnitVelocity_in_cm_per_s", Real, "cm/s", G::Units, "> 0",
                   "code unit of velocity (code time: UnitLength_in_cm / "
                   "UnitVelocity_in_cm_per_s)"),
      key("GravityConstantInternal", Real, "0", "code units", G::Units, ">= 0",
          "G in code units (0: computed from the unit system and G = 6.67430e-8 cm^3/g/s^2)"),
      key("MeanMolecularWeight", Real, "2.0", "m_p", G::Units, "> 0",
          "mean mass per gas particle in proton masses, for number densities and temperatures "
          "(2: molecular hydrogen as in the thesis, c_s = 0.64 km/s at 100 K)"),

      // --- box ----------------------------------------------------------------------------
      key("BoxSize", Real3, "0", "code length", G::Box, ">= 0",
          "size of the box: one value (a cube) or three (x y z) (0: no box)"),
      key("PeriodicBoundariesOn", Integer, "0", "-", G::Box, "0,1",
          "1: periodic boundaries in the box BoxSize (which must then be > 0); 0: vacuum"),

      // --- accuracy of time integration and gravity ---------------------------------------
      key("TypeOfTimestepCriterion", Integer, "0", "-", G::Accuracy, "0",
          "timestep criterion: 0 dt = sqrt(2 ErrTolIntAccuracy eps / |a|) with eps the "
          "softening (Plummer-equivalent; with ADAPTIVE_GRAVSOFT=1 the gas's max(h, 2.8 SofteningGas) / 2.8) "
          "(Gadget-2's only one)"),
      key("ErrTolIntAccuracy", Real, "0.025", "-", G::Accuracy, "> 0",
          "eta of the timestep criterion dt = sqrt(2 eta eps / |a|)"),
      key("MaxSizeTimestep", Real, "0.01", "code time", G::Accuracy, "> 0",
          "largest timestep (MinSizeTimestep = MaxSizeTimestep: a fixed step of exactly this "
          "size)"),
      key("MinSizeTimestep", Real, "0", "code time", G::Accuracy, ">= 0",
          "smallest timestep, <= MaxSizeTimestep (0: no lower limit)"),
      key("NoStopBelowMinTimestep", Integer, "0", "-", G::Accuracy, "0,1",
          "0: a run stops when a particle's criterion falls below MinSizeTimestep (Gadget-2); 1: such "
          "a particle takes MinSizeTimestep (the bin of it with individual steps), the first "
          "crossing noted in info.txt (Gadget-2's NOSTOP_WHEN_BELOW_MINTIMESTEP)"),
      key("TimestepLimiter", Integer, "1", "-", G::Accuracy, "0,1",
          "with IndividualTimesteps 1: 1 Saitoh & Makino's (2009) limiter, no gas particle's step more "
          "than 4 times the smallest of its SPH neighbours', inactive neighbours woken (Durier & Dalla "
          "Vecchia 2012); 0 each particle's own criteria alone"),
      key("IndividualTimesteps", Integer, "0", "-", G::Accuracy, "0,1",
          "with MaxSizeTimestep > MinSizeTimestep: 1 individual (hierarchical) steps, each particle "
          "in a power-of-two bin MaxSizeTimestep / 2^k of its own criteria (Gadget-2); 0 one global "
          "step, the smallest particle's criterion"),
      key("SourceTimestep", Real, "0", "code time", G::Accuracy, ">= 0",
          "with IndividualTimesteps 1: the step the per-step sources count in (the thesis's fixed "
          "step): the turbulence driving's step mode injects every TurbStepsBetweenInjections x "
          "SourceTimestep and the NSC outflow acts every SourceTimestep, on every particle whatever "
          "its bin; required by those modules then (0: not given); ignored otherwise"),
      key("WatchdogOn", Integer, "1", "-", G::Accuracy, "0,1",
          "1: after every step check the energy budget, the speeds and for NaN/Inf, and stop the run "
          "with a message naming the particle (docs/physics.md, \"The watchdog\"); 0: no checks"),
      key("WatchdogEnergyTolerance", Real, "0.2", "-", G::Accuracy, ">= 0",
          "largest |Delta E - Delta(sources)| from one check to the next (a step; with individual steps "
          "a full synchronisation), as a fraction of E_kin + |E_pot| + "
          "|E_frame| + E_int (energy.txt; for isothermal gas E_int = sum m c_s^2); 0: no energy check"),
      key("WatchdogSpeedFactor", Real, "10", "-", G::Accuracy, ">= 0",
          "largest speed (inertial frame), in units of max(sqrt(2 max(|Phi|, |g| r)) at the particle, "
          "the largest gas sound speed, the largest turbulence kick of the job); 0: no speed check"),
      key("MaxRMSDisplacementFac", Real, "0.2", "-", G::Accuracy, "> 0",
          "largest step as this fraction of the mean particle spacing over the rms velocity "
          "(Gadget-2 applies it with the PM mesh)"),
      key("GravitySolver", String, "tree", "-", G::Accuracy, "tree,direct",
          "self-gravity by the octree (Gadget-2's criteria, quadrupoles; gcturb's choice) or by "
          "direct summation (exact, and bit for bit the same on any number of ranks: small N, "
          "reference runs)"),
      key("RankCountInvariant", Integer, "0", "-", G::Accuracy, "0,1",
          "1: results bit for bit the same on any number of ranks and threads, so a reference "
          "or a restart holds on any cluster size (docs/architecture.md): the tree is one octree "
          "of all particles replicated on every rank (its build does not shrink with the rank "
          "count; memory ~200 bytes per particle on every rank), SPH sums its neighbours in a "
          "global Morton order, and the global sums that change particles (net-force removal, "
          "the driving's amplitude and cube means, the mean gas mass of the h solve) are exact. "
          "Not the TreePM mesh. 0: the locally-essential-tree exchange and rank-local orders, "
          "whose results differ between rank counts at round-off, which chaos then amplifies"),
      key("ErrTolTheta", Real, "0.5", "-", G::Accuracy, "> 0",
          "opening angle of the Barnes-Hut criterion (used for the first force computation, "
          "and always with TypeOfOpeningCriterion 0)"),
      key("TypeOfOpeningCriterion", Integer, "1", "-", G::Accuracy, "0,1",
          "tree opening criterion: 0 Barnes-Hut (ErrTolTheta), 1 Gadget-2's relative "
          "criterion G M/r^2 (l/r)^2 <= ErrTolForceAcc |a_old|"),
      key("ErrTolForceAcc", Real, "0.005", "-", G::Accuracy, "> 0",
          "alpha of the relative opening criterion"),
      key("TreeQuadrupoles", Integer, "1", "-", G::Accuracy, "0,1",
          "1: accepted tree nodes act with their quadrupole moments (Springel et al. 2001 eq. 3); "
          "0: monopoles only, as Gadget-2. At the same ErrTolForceAcc the monopole tree's force "
          "error is 2-7x larger (docs/architecture.md, \"Gravity: time against error\")"),
      key("ASMTH", Real, "1.25", "mesh cells", G::Accuracy, "> 0",
          "TreePM (builds with PMGRID > 0): the force-split scale r_s in mesh cells; the mesh "
          "carries the long-range force filtered by exp(-k^2 r_s^2) (Springel 2005 eq. 20)"),
      key("RCUT", Real, "4.5", "r_s", G::Accuracy, "> 0",
          "TreePM (builds with PMGRID > 0): the tree's short-range force is cut off beyond "
          "RCUT r_s, where it is 1.7% of the pair force for RCUT 4.5 (Gadget-2's default)"),
      key("TreeRemoveNetForce", Integer, "1", "-", G::Accuracy, "0,1",
          "1: subtract sum m a / M from every particle's tree (or TreePM) self-gravity "
          "acceleration after each evaluation. The exact self-force sums to zero, so the "
          "residual is pure tree error; removing its uniform part makes total momentum exact to "
          "round-off and changes each force by far less than its own error. With individual "
          "time steps only where every particle has a new force (full synchronisations). 0: "
          "Gadget-2's behaviour (momentum conserved only to the force error)"),
      key("TreeDomainUpdateFrequency", Real, "0.1", "-", G::Accuracy, ">= 0",
          "the domain decomposition and tree are rebuilt when the force computations since the "
          "last rebuild exceed this fraction of the particle number (0: every step)"),

      // --- SPH ----------------------------------------------------------------------------
      key("DesNumNgb", Integer, "64", "-", G::Sph, ">= 1, <= 10000",
          "desired number of SPH neighbours within the smoothing length h"),
      key("MaxNumNgbDeviation", Real, "2", "-", G::Sph, "> 0",
          "allowed deviation from DesNumNgb of the neighbour number"),
      key("ArtBulkViscConst", Real, "0.75", "-", G::Sph, ">= 0",
          "alpha of the Monaghan-Balsara artificial viscosity"),
      key("BalsaraSwitch", Integer, "1", "-", G::Sph, "0,1",
          "1: the viscosity of a pair is scaled by the mean of the Balsara (1995) factors "
          "|div v| / (|div v| + |curl v| + 1e-4 c/h) of its particles, which switch it off in "
          "shear flows (Gadget-2). 0: plain Monaghan viscosity, the factors set to 1"),
      key("CourantFac", Real, "0.15", "-", G::Sph, "> 0",
          "Courant factor of the SPH timestep dt = 2 CourantFac h / v_signal (Gadget-2)"),
      key("InitGasTemp", Real, "0", "K", G::Sph, ">= 0",
          "initial temperature of gas particles whose IC internal energy is 0 (0: none)"),
      key("MinGasTemp", Real, "0", "K", G::Sph, ">= 0",
          "temperature floor of the gas (0: none)"),
      key("MinGasHsmlFractional", Real, "0", "-", G::Sph, ">= 0",
          "smallest smoothing length, as a fraction of the gas's spline softening length "
          "2.8 SofteningGas, as Gadget-2 (0: none)"),

      // --- gravitational softening (Plummer-equivalent; the spline reaches Newtonian at
      //     2.8 times this, Springel 2005) -----------------------------------------------
      key("SofteningGas", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 0 (gas) particles (0: Newtonian)"),
      key("SofteningHalo", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 1 (halo) particles (0: Newtonian)"),
      key("SofteningDisk", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 2 (disk) particles (0: Newtonian)"),
      key("SofteningBulge", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 3 (bulge) particles (0: Newtonian)"),
      key("SofteningStars", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 4 (stars) particles (0: Newtonian)"),
      key("SofteningBndry", Real, "0", "code length", G::Softening, ">= 0",
          "softening of type 5 (boundary) particles (0: Newtonian)"),

      // --- modules ------------------------------------------------------------------------
      {"ExternalPressure", Real, "1e-10", false, "erg/cm^3", "EXTERNALPRESSURE=1",
       "constant external pressure P_ext: SPH uses P - P_ext (thesis eq. 2.5, section 2.2.2; "
       "1e-10 is the thesis's Galactic Centre value)",
       G::Modules, ">= 0"},
      {"ExternalPressureDensityFloor", Real, "0.01", false, "-", "EXTERNALPRESSURE=1",
       "the P_ext part of the SPH force uses max(rho_i, this x rho_ext,i), rho_ext,i the density at "
       "which particle i's pressure equals P_ext (P_ext / c_s^2 for isothermal gas): bounds the push "
       "on an isolated particle (docs/physics.md, \"External pressure\"); 0: the thesis's unbounded term",
       G::Modules, ">= 0"},

      // --- accepted for compatibility with Gadget-2 parameter files ----------------------
      key("ComovingIntegrationOn", Integer, "0", "-", G::Compatibility, "0,1",
          "must be 0: gcturb integrates in physical coordinates; comoving integration is not "
          "supported"),
      key("Omega0", Real, "0", "-", G::Compatibility, "",
          "matter density parameter; used only with comoving integration, so no effect"),
      key("OmegaLambda", Real, "0", "-", G::Compatibility, "",
          "cosmological-constant density parameter; used only with comoving integration, so "
          "no effect"),
      key("OmegaBaryon", Real, "0", "-", G::Compatibility, "",
          "baryon density parameter; used only with comoving integration, so no effect"),
      key("HubbleParam", Real, "1", "100 km/s/Mpc", G::Compatibility, "",
          "Hubble constant; used only with comoving integration, so no effect"),
      key("SofteningGasMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 0; used only with comoving integration, so "
          "no effect"),
      key("SofteningHaloMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 1; used only with comoving integration, so "
          "no effect"),
      key("SofteningDiskMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 2; used only with comoving integration, so "
          "no effect"),
      key("SofteningBulgeMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 3; used only with comoving integration, so "
          "no effect"),
      key("SofteningStarsMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 4; used only with comoving integration, so "
          "no effect"),
      key("SofteningBndryMaxPhys", Real, "0", "code length", G::Compatibility, "",
          "largest physical softening of type 5; used only with comoving integration, so "
          "no effect"),
      key("PartAllocFactor", Real, "1.5", "-", G::Compatibility, "",
          "Gadget-2's particle storage per rank over the mean; no effect: gcturb allocates "
          "dynamically"),
      key("TreeAllocFactor", Real, "0.8", "-", G::Compatibility, "",
          "Gadget-2's tree nodes per particle; no effect: gcturb allocates dynamically"),
  };
  return keys;
}

const std::vector<KeySpec>& registry() {
  static const std::vector<KeySpec> all = [] {
    std::vector<KeySpec> keys = engine_keys();
    for (auto part : {potential_keys(), turbulence_keys()}) keys.insert(keys.end(), part.begin(), part.end());
    std::set<std::string_view> seen;
    for (const KeySpec& k : keys) {
      if (!seen.insert(k.name).second)
        throw Error("parameter registry: key " + std::string(k.name) + " is declared twice");
      if ((k.group == Group::Modules) != !k.module.empty())
        throw Error("parameter registry: key " + std::string(k.name) +
                    ": a key has a module exactly when it is in Group::Modules");
    }
    return keys;
  }();
  return all;
}

const KeySpec* find_key(std::string_view name) {
  for (const KeySpec& k : registry())
    if (k.name == name) return &k;
  return nullptr;
}

// --- docs/parameters.md ----------------------------------------------------------------------

namespace {

struct GroupPage {
  Group group;
  std::string_view title;
  std::string_view intro;
};

constexpr GroupPage group_pages[] = {
    {Group::Files, "Files and output",
     "A path (InitCondFile, OutputDir, OutputListFilename) is relative to the working directory; a file name "
     "is relative to OutputDir."},
    {Group::Times, "Times and run control", "Times are in code time units (UnitLength_in_cm / UnitVelocity_in_cm_per_s)."},
    {Group::Units, "Units", "The code units, in cgs; everything else in the file is in these units unless its unit says otherwise."},
    {Group::Box, "Box and boundaries", ""},
    {Group::Accuracy, "Accuracy: time integration and gravity", ""},
    {Group::Sph, "SPH", ""},
    {Group::Softening, "Gravitational softening",
     "Plummer-equivalent softening lengths, as Gadget-2 defines them: the spline-softened force is "
     "Newtonian beyond 2.8 times the value."},
    {Group::Modules, "Modules",
     "Each of these keys belongs to a compile-time module: a build without that module refuses the key "
     "(naming the SETUPs that provide it) rather than ignoring it. The module column is the make flag."},
    {Group::Compatibility, "Accepted for compatibility with Gadget-2 parameter files",
     "These keys are read and checked for type, so a Gadget-2 or thesis-era parameter file runs unchanged, "
     "but they do not change what gcturb does (except ComovingIntegrationOn, which must be 0)."},
};

std::string cell(std::string_view text) {
  std::string out;
  for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

std::string type_cell(ValueType t) {
  switch (t) {
    case ValueType::Integer: return "Integer";
    case ValueType::Real: return "Real";
    case ValueType::String: return "String";
    case ValueType::Real3: return "Real, or 3 Reals (x y z)";
  }
  return "?";
}

std::string default_cell(const KeySpec& k) {
  if (k.required) return "**required**";
  if (k.default_value.empty()) return "(empty)";
  std::string out = "`";  // appended, not operator+: GCC 12 -O3 warns falsely (-Wrestrict)
  out += k.default_value;
  out += '`';
  return out;
}

std::string allowed_cell(std::string_view allowed) {
  std::string out;
  for (std::size_t i = 0; i < allowed.size(); ++i) {
    out += allowed[i];
    if (allowed[i] == ',' && (i + 1 == allowed.size() || allowed[i + 1] != ' ')) out += ' ';
  }
  return cell(out);
}

}  // namespace

std::string parameters_markdown() {
  std::ostringstream md;
  md << "# Parameter file\n\n"
        "<!-- Generated from the key registry (src/core/parameter_registry.cpp, potentials/parameter_keys.cpp,\n"
        "     turbulence/parameter_keys.cpp) by `make docs` (`gcturb --parameters-markdown`). Do not edit by\n"
        "     hand: tests/unit/test_params.cpp checks that this page equals the generated one. -->\n\n"
        "gcturb reads a Gadget-2 style parameter file, given on the command line "
        "(`mpirun -np N gcturb file.param`):\n\n"
        "    % comment\n"
        "    Key    value    % comment\n\n"
        "- One key per line, then its value, separated by blanks. `%`, `#` and `;` start a comment "
        "anywhere on a line (`;` because Gadget-2's example files write `UnitLength_in_cm 3.085678e21 ;  "
        "1.0 kpc`); blank lines are ignored. Key names are case-sensitive, as in Gadget-2.\n"
        "- Types: an **Integer** is a whole number (`64`, not `64.0`); a **Real** is any finite number "
        "`strtod` reads completely (`1e-3`, `0.025`); a **String** is one word (a file name has no "
        "blanks). BoxSize takes one Real (a cube) or three (x y z).\n"
        "- The reader is strict, like Gadget-2, and checks the whole file before the run does any work. "
        "Each of these is an error whose message starts `file:line: Key:` (or `file:` for the whole "
        "file): an unknown key (with the nearest known key: \"did you mean TimeMax?\"), a key given twice, a "
        "key without a value, text after the value that is not a comment, a value that does not parse as "
        "its type or is outside the allowed values below, a missing required key (all of them are "
        "listed), and a key whose module this build does not contain (with the SETUPs that provide it). "
        "Every problem of the file is reported in one message, one line each, so one run shows them all. "
        "A UTF-8 byte order mark at the start of the file is skipped.\n"
        "- Ranges: the Allowed column gives each key's bounds (`>= 1, <= 10000`: both hold) or its only "
        "values; a key without an entry takes any value of its type. Whatever the column says, an Integer "
        "must fit a C int (-2147483648 to 2147483647: a larger value is refused, never wrapped), and a "
        "nonzero Real must be a normal double (`1e-400` or `1e-310` is refused rather than used as 0 or "
        "without precision). The memory a run needs for its particles, neighbour lists and turbulence cube "
        "library is estimated from the ICs' header and these keys before anything is written, and a run "
        "that cannot have it is refused naming the key or file.\n"
        "- Checks across keys: ComovingIntegrationOn must be 0; OutputListOn 1 needs "
        "OutputListFilename; TimeBetSnapshot > 0 when OutputListOn is 0; TimeMax >= TimeBegin; "
        "MinSizeTimestep <= MaxSizeTimestep; PeriodicBoundariesOn 1 needs BoxSize > 0; ResubmitOn 1 "
        "needs ResubmitCommand. With gas in the ICs (or the snapshot or restart set), before anything is "
        "written: DesNumNgb <= the number of gas particles, and DesNumNgb + MaxNumNgbDeviation above the "
        "neighbours a particle counts alone (4 pi/3 norm W(0): 10.7 for the cubic spline).\n"
        "- Every key that is not **required** may be left out: it takes the default below. A thesis-era "
        "(Gadget-2 fork) parameter file runs unchanged with a build that has the modules its keys need.\n"
        "- The run writes OutputDir/parameters-usedvalues as Gadget-2 does: every key of the build with "
        "the value in use (defaults filled in), the key padded to 35 columns; a key whose value is empty "
        "is written as a comment, so the file reads back as a parameter file.\n";
  for (const GroupPage& page : group_pages) {
    const bool modules = page.group == Group::Modules;
    md << "\n## " << page.title << "\n\n";
    if (!page.intro.empty()) md << page.intro << "\n\n";
    md << (modules ? "| Key | Module | Type | Default | Unit | Allowed | Meaning |\n|---|---|---|---|---|---|---|\n"
                   : "| Key | Type | Default | Unit | Allowed | Meaning |\n|---|---|---|---|---|---|\n");
    for (const KeySpec& k : registry()) {
      if (k.group != page.group) continue;
      md << "| `" << k.name << "` | ";
      if (modules) md << "`" << k.module << "` | ";
      md << type_cell(k.type) << " | " << default_cell(k) << " | " << cell(k.unit) << " | "
         << allowed_cell(k.allowed) << " | " << cell(k.meaning) << " |\n";
    }
  }
  return md.str();
}

}  // namespace gcturb::params
