// The parameter-file reader: a thesis-era Gadget-2 file parses, defaults fill in, every kind
// of bad input is refused with "file:line: Key: ...", the used-values file reads back, and
// docs/parameters.md is exactly what the registry generates.
#include <gtest/gtest.h>

#include <algorithm>
#include <mpi.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/params.hpp"

namespace fs = std::filesystem;
using namespace gcturb;
using namespace gcturb::params;

namespace {

// A build without any optional module, and one with all three the thesis keys need; the
// SETUP table is made up so the messages can be checked exactly.
BuildInfo plain_build() {
  return {"generic",
          {"POTENTIAL=none", "FRAME=inertial", "SELFGRAVITY=1", "PMGRID=0", "EOS=adiabatic",
           "EXTERNALPRESSURE=0", "DRIVING=0", "OUTFLOW=0", "KERNEL=cubic"},
          {{"generic", {"POTENTIAL=none", "FRAME=inertial"}},
           {"cmz", {"POTENTIAL=zhao_bar", "FRAME=rotating", "EOS=isothermal", "EXTERNALPRESSURE=1", "DRIVING=1"}},
           {"ring", {"POTENTIAL=zhao_bar", "FRAME=rotating", "DRIVING=1"}},
           {"cnd", {"POTENTIAL=smbh_nsc", "DRIVING=1", "OUTFLOW=1"}}}};
}

BuildInfo thesis_build() {
  BuildInfo b = plain_build();
  b.setup = "cmz";
  b.modules = {"POTENTIAL=zhao_bar", "FRAME=rotating", "SELFGRAVITY=1", "PMGRID=0", "EOS=isothermal",
               "EXTERNALPRESSURE=1", "DRIVING=1", "OUTFLOW=0", "KERNEL=cubic"};
  return b;
}

// Only the keys without a default.
const std::string required_only =
    "InitCondFile        ics/cmz.dat\n"
    "OutputDir           output\n"
    "TimeBegin           0.0\n"
    "TimeMax             100.0\n"
    "TimeBetSnapshot     1.0\n"
    "TimeOfFirstSnapshot 0.0\n"
    "UnitLength_in_cm         3.085678e18\n"
    "UnitMass_in_g            1.989e33\n"
    "UnitVelocity_in_cm_per_s 1e5\n";

// A parameter file as the thesis's Gadget-2 fork ran it: every Gadget-2 key, the five extra
// keys, Gadget-2's comment style and layout (values in pc, Msun, km/s).
const std::string thesis_file = R"(%  Relevant files

InitCondFile  	   ./ICs/cmz_ics.dat
OutputDir          ./output/

EnergyFile         energy.txt
InfoFile           info.txt
TimingsFile        timings.txt
CpuFile            cpu.txt

RestartFile        restart
SnapshotFileBase   snapshot

OutputListFilename parameterfiles/output_list.txt

% CPU time -limit

TimeLimitCPU      1800000  % = 500 hours
ResubmitOn        0
ResubmitCommand   my-scriptfile


% Code options

ICFormat                 1
SnapFormat               1
ComovingIntegrationOn    0

TypeOfTimestepCriterion  0
OutputListOn             0
PeriodicBoundariesOn     0

%  Caracteristics of run

TimeBegin           0.0        % Begin of the simulation
TimeMax	            100.0      % End of the simulation

Omega0	              0
OmegaLambda           0
OmegaBaryon           0
HubbleParam         1.0
BoxSize               0

% Output frequency

TimeBetSnapshot        0.5
TimeOfFirstSnapshot    0

CpuTimeBetRestartFile     36000.0    ; here in seconds
TimeBetStatistics         0.002

NumFilesPerSnapshot       1
NumFilesWrittenInParallel 1


% Accuracy of time integration

ErrTolIntAccuracy      0.025

MaxRMSDisplacementFac  0.2

CourantFac             0.15

MaxSizeTimestep       0.001
MinSizeTimestep       0.001


% Tree algorithm, force accuracy, domain update frequency

ErrTolTheta            0.5
TypeOfOpeningCriterion 1
ErrTolForceAcc         0.005


TreeDomainUpdateFrequency    0.1


%  Further parameters of SPH

DesNumNgb              64
MaxNumNgbDeviation     2
ArtBulkViscConst       0.75
InitGasTemp            100          # always ignored if set to 0
MinGasTemp             10


% Memory allocation

PartAllocFactor       1.6
TreeAllocFactor       0.8
BufferSize            100          % in MByte


% System of units

UnitLength_in_cm         3.085678e18        ;  1.0 pc
UnitMass_in_g            1.989e33           ;  solar mass
UnitVelocity_in_cm_per_s 1e5                ;  1 km/sec
GravityConstantInternal  0


% Softening lengths

MinGasHsmlFractional 0.25

SofteningGas       0.001
SofteningHalo      0.001
SofteningDisk      0.4
SofteningBulge     0.8
SofteningStars     0
SofteningBndry     0

SofteningGasMaxPhys       0.001
SofteningHaloMaxPhys      0.001
SofteningDiskMaxPhys      0.4
SofteningBulgeMaxPhys     0.8
SofteningStarsMaxPhys     0
SofteningBndryMaxPhys     0

% The thesis code's keys
TurbEnergyIn          1e47          % erg per injection
DensityDepenTurb      1
OutTestTurbFile       turb_test.txt
ExternalPressure      1e-10         % erg/cm^3
OmegaBar              40            % km/s/kpc
)";

}  // namespace

TEST(Params, ThesisEraGadgetFileParses) {
  const ParameterSet p = parse_parameter_text(thesis_file, "cmz.param", thesis_build());
  EXPECT_EQ(p.string("InitCondFile"), "./ICs/cmz_ics.dat");
  EXPECT_EQ(p.string("OutputDir"), "./output/");
  EXPECT_EQ(p.string("OutputListFilename"), "parameterfiles/output_list.txt");
  EXPECT_EQ(p.real("TimeLimitCPU"), 1800000.0);
  EXPECT_EQ(p.integer("SnapFormat"), 1);
  EXPECT_EQ(p.real("TimeMax"), 100.0);
  EXPECT_EQ(p.real("MaxSizeTimestep"), 0.001);
  EXPECT_EQ(p.real("MinSizeTimestep"), 0.001);
  EXPECT_EQ(p.integer("DesNumNgb"), 64);
  EXPECT_EQ(p.real("MaxNumNgbDeviation"), 2.0);
  EXPECT_EQ(p.integer("BufferSize"), 100);
  EXPECT_EQ(p.real("UnitLength_in_cm"), 3.085678e18);
  EXPECT_EQ(p.real("SofteningBulge"), 0.8);
  EXPECT_EQ(p.real("TurbEnergyIn"), 1e47);
  EXPECT_EQ(p.integer("DensityDepenTurb"), 1);
  EXPECT_EQ(p.string("OutTestTurbFile"), "turb_test.txt");
  EXPECT_EQ(p.real("ExternalPressure"), 1e-10);
  EXPECT_EQ(p.real("OmegaBar"), 40.0);
  const std::array<double, 3> box = p.real3("BoxSize");
  EXPECT_EQ(box, (std::array<double, 3>{0, 0, 0}));
  EXPECT_TRUE(p.given("OmegaBar"));
  EXPECT_EQ(p.where("TimeMax"), "cmz.param:36");
  EXPECT_EQ(p.where("InitCondFile"), "cmz.param:3");
  // Every Gadget-2 and thesis key is in the file; only gcturb's own keys take defaults: the
  // output switches, the mean molecular weight, the Balsara switch, the choice of individual
  // time steps, their limiter and the step floor, TreeQuadrupoles, RankCountInvariant, the Zhao bar's parameters, the watchdog's and the P_ext
  // density floor's keys, and the driving's Turb* keys (hard-coded in the thesis code; their
  // defaults are the thesis's values).
  std::set<std::string> defaulted;
  for (const auto& [key, value] : p.used_values())
    if (!p.given(key) && key.rfind("Turb", 0) != 0) defaulted.insert(key);
  EXPECT_EQ(defaulted, (std::set<std::string>{"MeanMolecularWeight", "OutputAcceleration", "OutputPotential",
                                              "IndividualTimesteps", "TimestepLimiter", "SourceTimestep",
                                              "NoStopBelowMinTimestep",
                                              "OutputInDoublePrecision", "GravitySolver", "BarAlpha", "BarB20", "BarB22",
                                              "BarRho0", "BarR0", "BarCoreRadius", "BarBlackHoleMass",
                                              "BarBlackHoleSoftening", "BarTimestepFactor", "ASMTH", "RCUT", "BalsaraSwitch",
                                              "TreeQuadrupoles", "TreeRemoveNetForce", "RankCountInvariant", "ExternalPressureDensityFloor", "WatchdogOn",
                                              "WatchdogEnergyTolerance", "WatchdogSpeedFactor"}));
}

TEST(Params, DefaultsFillIn) {
  const ParameterSet p = parse_parameter_text(required_only, "min.param", plain_build());
  EXPECT_EQ(p.string("SnapshotFileBase"), "snapshot");
  EXPECT_EQ(p.string("EnergyFile"), "energy.txt");
  EXPECT_EQ(p.string("RestartFile"), "restart");
  EXPECT_EQ(p.string("OutputListFilename"), "");
  EXPECT_EQ(p.string("ResubmitCommand"), "");
  EXPECT_EQ(p.integer("ICFormat"), 1);
  EXPECT_EQ(p.integer("SnapFormat"), 3);
  EXPECT_EQ(p.real("TimeLimitCPU"), 1e10);
  EXPECT_EQ(p.real("CpuTimeBetRestartFile"), 3600.0);
  EXPECT_EQ(p.real("ErrTolIntAccuracy"), 0.025);
  EXPECT_EQ(p.real("MaxSizeTimestep"), 0.01);
  EXPECT_EQ(p.real("ErrTolTheta"), 0.5);
  EXPECT_EQ(p.integer("TypeOfOpeningCriterion"), 1);
  EXPECT_EQ(p.real("ErrTolForceAcc"), 0.005);
  EXPECT_EQ(p.integer("DesNumNgb"), 64);
  EXPECT_EQ(p.real("ArtBulkViscConst"), 0.75);
  EXPECT_EQ(p.real("MeanMolecularWeight"), 2.0);
  EXPECT_EQ(p.real("GravityConstantInternal"), 0.0);
  EXPECT_EQ(p.real("HubbleParam"), 1.0);
  EXPECT_EQ(p.real("SofteningGas"), 0.0);
  EXPECT_EQ(p.integer("BufferSize"), 30);
  EXPECT_EQ(p.real3("BoxSize"), (std::array<double, 3>{0, 0, 0}));
  EXPECT_FALSE(p.given("SnapFormat"));
  EXPECT_EQ(p.where("SnapFormat"), "default");
  EXPECT_TRUE(p.given("TimeMax"));
  EXPECT_EQ(p.where("TimeMax"), "min.param:4");

  // The modules this build lacks have no keys in the set; their defaults are not "used".
  for (const auto& [key, value] : p.used_values())
    for (const char* absent : {"TurbEnergyIn", "DensityDepenTurb", "OutTestTurbFile", "ExternalPressure", "OmegaBar"})
      EXPECT_NE(key, absent);
  EXPECT_FALSE(p.given("OmegaBar"));
  // With the modules, their defaults are the thesis's fiducial values.
  const ParameterSet t = parse_parameter_text(required_only, "min.param", thesis_build());
  EXPECT_EQ(t.real("TurbEnergyIn"), 1e47);
  EXPECT_EQ(t.integer("DensityDepenTurb"), 1);  // sqrt(G rho), the fiducial CMZ run (thesis eq. 2.10)
  EXPECT_EQ(t.string("OutTestTurbFile"), "turb.txt");
  EXPECT_EQ(t.real("ExternalPressure"), 1e-10);
  EXPECT_EQ(t.real("OmegaBar"), 40.0);
}

// --- each kind of error -----------------------------------------------------------------------

namespace {

// The message of the Error that parsing `text` throws ("" when it parses).
std::string error_of(const std::string& text, const BuildInfo& build = plain_build()) {
  try {
    parse_parameter_text(text, "run.param", build);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// `text` with its one occurrence of `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

}  // namespace

TEST(ParamsErrors, UnreadableFile) {
  const std::string missing = "/nonexistent-dir/run.param";
  try {
    read_parameter_file(missing, plain_build());
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(starts_with(e.what(), missing + ": cannot read the parameter file")) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  try {
    read_parameter_file(fs::temp_directory_path().string(), plain_build());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(ParamsErrors, UnknownKeyWithSuggestion) {
  EXPECT_EQ(error_of(required_only + "TimeMaxx 3\n"), "run.param:10: TimeMaxx: unknown key (did you mean TimeMax?)");
  EXPECT_EQ(error_of("ErrTolForceAc 0.005\n" + required_only),
            "run.param:1: ErrTolForceAc: unknown key (did you mean ErrTolForceAcc?)");
  // Case counts less than any other edit.
  EXPECT_EQ(nearest_key("timemax"), "TimeMax");
  EXPECT_EQ(nearest_key("MaxSizeTimeStep"), "MaxSizeTimestep");
  EXPECT_EQ(nearest_key("SofteningHallo"), "SofteningHalo");
  // Nothing close: no guess.
  EXPECT_EQ(error_of(required_only + "Frobnicate 1\n"),
            "run.param:10: Frobnicate: unknown key (docs/parameters.md lists every key gcturb accepts)");
}

// A typo fails with file:line:key in well under a second, and the
// reader writes nothing (into OutputDir or anywhere).
TEST(ParamsErrors, TypoInAFileFailsFastAndWritesNothing) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const fs::path dir = fs::temp_directory_path() / ("gcturb_test_params_" + std::to_string(getpid()) + "_" + std::to_string(rank));
  fs::create_directories(dir);
  const fs::path file = dir / "typo.param";
  std::ofstream(file) << replaced(thesis_file, "OutputDir          ./output/",
                                            "OutputDir " + (dir / "out").string())
                      << "DesNumNbg 64\n";
  const auto start = std::chrono::steady_clock::now();
  std::string message;
  try {
    read_parameter_file(file.string(), thesis_build());
  } catch (const Error& e) {
    message = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(message, file.string() + ":126: DesNumNbg: unknown key (did you mean DesNumNgb?)");
  EXPECT_LT(seconds, 0.1) << "reading a typo'd parameter file took " << seconds << " s";
  std::printf("typo'd 126-line parameter file refused in %.2g s\n", seconds);
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

TEST(ParamsErrors, DuplicateKeyNamesTheFirstLine) {
  EXPECT_EQ(error_of(required_only + "\n% again\nTimeMax 200\n"), "run.param:12: TimeMax: given twice (first on line 4)");
}

TEST(ParamsErrors, KeyWithoutValue) {
  EXPECT_EQ(error_of(required_only + "DesNumNgb   % forgot\n"), "run.param:10: DesNumNgb: no value (it takes a whole number)");
  EXPECT_EQ(error_of(required_only + "SnapshotFileBase\n"), "run.param:10: SnapshotFileBase: no value (it takes a word)");
}

TEST(ParamsErrors, TrailingTextThatIsNotAComment) {
  EXPECT_EQ(error_of(required_only + "DesNumNgb 64 neighbours\n"),
            "run.param:10: DesNumNgb: unexpected text 'neighbours' after the value '64' (a comment starts with %, # or ;)");
  EXPECT_EQ(error_of(required_only + "ResubmitCommand ./resub.sh now\n"),
            "run.param:10: ResubmitCommand: unexpected text 'now' after the value './resub.sh' (a comment starts "
            "with %, # or ;)");
}

TEST(ParamsErrors, ValueThatDoesNotParse) {
  EXPECT_EQ(error_of(required_only + "DesNumNgb 64.5\n"), "run.param:10: DesNumNgb: '64.5' is not a whole number");
  EXPECT_EQ(error_of(required_only + "DesNumNgb 1e2\n"), "run.param:10: DesNumNgb: '1e2' is not a whole number");
  EXPECT_EQ(error_of(required_only + "DesNumNgb 99999999999999999999\n"),
            "run.param:10: DesNumNgb: '99999999999999999999' is not a whole number");
  EXPECT_EQ(error_of(required_only + "ErrTolTheta 0.5x\n"), "run.param:10: ErrTolTheta: '0.5x' is not a finite real number");
  EXPECT_EQ(error_of(required_only + "ErrTolTheta half\n"), "run.param:10: ErrTolTheta: 'half' is not a finite real number");
  EXPECT_EQ(error_of(required_only + "ErrTolTheta inf\n"), "run.param:10: ErrTolTheta: 'inf' is not a finite real number");
  EXPECT_EQ(error_of(required_only + "ErrTolTheta nan\n"), "run.param:10: ErrTolTheta: 'nan' is not a finite real number");
  EXPECT_EQ(error_of(required_only + "ErrTolTheta 1e999\n"), "run.param:10: ErrTolTheta: '1e999' is not a finite real number");
}

TEST(ParamsErrors, WhatDoesParse) {
  const ParameterSet p =
      parse_parameter_text(required_only + "ErrTolTheta .7\r\nDesNumNgb\t+48# tab and hash\nCourantFac 2e-1%x\nMinGasTemp 100.;Gadget-2 style\n", "x", plain_build());
  EXPECT_EQ(p.real("ErrTolTheta"), 0.7);
  EXPECT_EQ(p.integer("DesNumNgb"), 48);
  EXPECT_EQ(p.real("CourantFac"), 0.2);
  EXPECT_EQ(p.real("MinGasTemp"), 100.0);
}

TEST(ParamsErrors, ValueOutsideItsRange) {
  EXPECT_EQ(error_of(required_only + "DesNumNgb 0\n"), "run.param:10: DesNumNgb: must be >= 1, not 0");
  EXPECT_EQ(error_of(required_only + "ErrTolForceAcc -0.005\n"), "run.param:10: ErrTolForceAcc: must be > 0, not -0.005");
  EXPECT_TRUE(starts_with(error_of(required_only + "ICFormat 4\n"),
                          "run.param:10: ICFormat: must be one of 1, 2, 3, not 4 (format of the IC file: 1 Gadget format 1"));
  EXPECT_TRUE(starts_with(error_of(replaced(required_only, "1e5", "0")),
                          "run.param:9: UnitVelocity_in_cm_per_s: must be > 0, not 0"));
  EXPECT_TRUE(starts_with(error_of(required_only + "DensityDepenTurb 3\n", thesis_build()),
                          "run.param:10: DensityDepenTurb: must be one of 0, 1, 2, not 3"));
}

// Upper bounds ("<= 10000") and the rules every key obeys whatever its Allowed column: an
// Integer fits a C int (never wrapped), a nonzero Real is a normal double.
TEST(ParamsErrors, UpperBoundsIntegerWidthAndUnderflow) {
  EXPECT_EQ(error_of(required_only + "DesNumNgb 10001\n"), "run.param:10: DesNumNgb: must be <= 10000, not 10001");
  EXPECT_EQ(parse_parameter_text(required_only + "DesNumNgb 10000\n", "x", plain_build()).integer("DesNumNgb"), 10000);
  EXPECT_EQ(error_of(required_only + "NumFilesPerSnapshot 4294967297\n"),
            "run.param:10: NumFilesPerSnapshot: '4294967297' does not fit an Integer key (a C int: -2147483648 to "
            "2147483647)");
  EXPECT_TRUE(starts_with(error_of(required_only + "BufferSize 2147483648\n"), "run.param:10: BufferSize: '2147483648' does not fit"));
  // INT_MIN itself is read exactly (then refused by the key's range, which names it).
  EXPECT_EQ(error_of(required_only + "BufferSize -2147483648\n"), "run.param:10: BufferSize: must be >= 1, not -2147483648");
  for (const char* tiny : {"1e-400", "1e-310", "4.9e-324", "-1e-320"})
    EXPECT_TRUE(starts_with(error_of(required_only + "SofteningGas " + tiny + "\n"),
                            "run.param:10: SofteningGas: '" + std::string(tiny) + "' is below the smallest normal double"))
        << tiny;
  for (const char* zero : {"0", "0.0", "0e-400", "-0"})
    EXPECT_EQ(parse_parameter_text(required_only + "SofteningGas " + zero + "\n", "x", plain_build()).real("SofteningGas"), 0.0)
        << zero;
  EXPECT_EQ(parse_parameter_text(required_only + "SofteningGas 2.3e-308\n", "x", plain_build()).real("SofteningGas"), 2.3e-308);
}

// Every problem of a file in one message, one per line, in file order, with their count.
TEST(ParamsErrors, AllProblemsOfAFileAreReportedAtOnce) {
  std::string text = required_only;
  for (int k = 0; k < 7; ++k) text += "NoSuchKey" + std::to_string(k) + " 1\n";
  text += "DesNumNgb 0\nErrTolTheta x\n";
  text = replaced(text, "TimeMax             100.0\n", "");
  std::string expected;
  for (int k = 0; k < 7; ++k)
    expected += "run.param:" + std::to_string(9 + k) + ": NoSuchKey" + std::to_string(k) +
                ": unknown key (docs/parameters.md lists every key gcturb accepts)\n";
  expected += "run.param:16: DesNumNgb: must be >= 1, not 0\nrun.param:17: ErrTolTheta: 'x' is not a finite real number\n"
              "run.param: missing required key (no default): TimeMax\n(10 problems in run.param)";
  EXPECT_EQ(error_of(text), expected);
}

// A UTF-8 byte order mark is not part of the first key.
TEST(Params, ByteOrderMarkIsSkipped) {
  const ParameterSet p = parse_parameter_text("\xEF\xBB\xBF" + required_only, "x", plain_build());
  EXPECT_EQ(p.string("InitCondFile"), "ics/cmz.dat");
  EXPECT_EQ(error_of("\xEF\xBB\xBFTimeMaxx 1\n" + required_only),
            "run.param:1: TimeMaxx: unknown key (did you mean TimeMax?)");
}

TEST(ParamsErrors, MissingRequiredKeysAreAllListed) {
  std::string text = replaced(required_only, "TimeMax             100.0\n", "");
  text = replaced(text, "UnitMass_in_g            1.989e33\n", "");
  EXPECT_EQ(error_of(text), "run.param: missing required keys (no default): TimeMax, UnitMass_in_g");
  EXPECT_EQ(error_of(""),
            "run.param: missing required keys (no default): InitCondFile, OutputDir, TimeBegin, TimeMax, "
            "TimeBetSnapshot, TimeOfFirstSnapshot, UnitLength_in_cm, UnitMass_in_g, UnitVelocity_in_cm_per_s");
}

TEST(ParamsErrors, KeyOfAModuleThisBuildLacksNamesTheSetups) {
  EXPECT_EQ(error_of(required_only + "OmegaBar 63\n"),
            "run.param:10: OmegaBar: this key belongs to the module FRAME=rotating, which this build does not "
            "contain (SETUP=generic). The SETUPs that provide it: cmz, ring. Rebuild with `make SETUP=cmz`, or add "
            "FRAME=rotating to the make line: `make SETUP=generic FRAME=rotating`");
  EXPECT_EQ(error_of("TurbEnergyIn 1e47\n" + required_only),
            "run.param:1: TurbEnergyIn: this key belongs to the module DRIVING=1, which this build does not contain "
            "(SETUP=generic). The SETUPs that provide it: cmz, ring, cnd. Rebuild with `make SETUP=cmz`, or add "
            "DRIVING=1 to the make line: `make SETUP=generic DRIVING=1`");
  BuildInfo lonely = plain_build();
  lonely.setups = {{"generic", {"POTENTIAL=none"}}};
  EXPECT_EQ(error_of(required_only + "ExternalPressure 1e-10\n", lonely),
            "run.param:10: ExternalPressure: this key belongs to the module EXTERNALPRESSURE=1, which this build "
            "does not contain (SETUP=generic). No SETUP provides it; add EXTERNALPRESSURE=1 to the make line: `make "
            "SETUP=generic EXTERNALPRESSURE=1`");
  // The module check comes before the value check: the message is about the build.
  EXPECT_NE(error_of(required_only + "OmegaBar fast\n").find("module FRAME=rotating"), std::string::npos);
}

TEST(ParamsErrors, ComovingIntegrationIsRefused) {
  EXPECT_EQ(error_of(required_only + "ComovingIntegrationOn 1\n"),
            "run.param:10: ComovingIntegrationOn: gcturb integrates in physical coordinates; comoving integration "
            "is not supported");
  EXPECT_EQ(error_of(required_only + "ComovingIntegrationOn 0\n"), "");
}

TEST(ParamsErrors, OutputListNeedsItsFile) {
  EXPECT_EQ(error_of(required_only + "OutputListOn 1\n"),
            "run.param:10: OutputListOn: 1 needs OutputListFilename, the file of snapshot times");
  EXPECT_EQ(error_of(required_only + "OutputListOn 1\nOutputListFilename times.txt\n"), "");
  // With an output list, TimeBetSnapshot is not used and may be 0.
  EXPECT_EQ(error_of(replaced(required_only, "TimeBetSnapshot     1.0", "TimeBetSnapshot 0") +
                     "OutputListOn 1\nOutputListFilename times.txt\n"),
            "");
  EXPECT_EQ(error_of(replaced(required_only, "TimeBetSnapshot     1.0", "TimeBetSnapshot 0")),
            "run.param:5: TimeBetSnapshot: must be > 0 (snapshots every TimeBetSnapshot; or use OutputListOn 1), not 0");
}

TEST(ParamsErrors, ChecksAcrossKeys) {
  EXPECT_EQ(error_of(replaced(required_only, "TimeMax             100.0", "TimeMax -1")),
            "run.param:4: TimeMax: ends before TimeBegin 0.0");
  EXPECT_EQ(error_of(required_only + "MinSizeTimestep 0.1\n"),
            "run.param:10: MinSizeTimestep: MinSizeTimestep 0.1 exceeds MaxSizeTimestep 0.01");
  EXPECT_EQ(error_of(required_only + "PeriodicBoundariesOn 1\n"),
            "run.param:10: PeriodicBoundariesOn: periodic boundaries need a BoxSize > 0, not 0");
  EXPECT_EQ(error_of(required_only + "PeriodicBoundariesOn 1\nBoxSize 100 100 0\n"),
            "run.param:10: PeriodicBoundariesOn: periodic boundaries need a BoxSize > 0, not 100 100 0");
  EXPECT_EQ(error_of(required_only + "PeriodicBoundariesOn 1\nBoxSize 100\n"), "");
  EXPECT_EQ(error_of(required_only + "ResubmitOn 1\n"),
            "run.param:10: ResubmitOn: 1 needs ResubmitCommand, the command that resubmits the job");
}

TEST(Params, BoxSizeTakesOneOrThreeValues) {
  EXPECT_EQ(parse_parameter_text(required_only + "BoxSize 512\n", "x", plain_build()).real3("BoxSize"),
            (std::array<double, 3>{512, 512, 512}));
  const ParameterSet p = parse_parameter_text(required_only + "BoxSize 100 200 50 % x y z\n", "x", plain_build());
  EXPECT_EQ(p.real3("BoxSize"), (std::array<double, 3>{100, 200, 50}));
  EXPECT_EQ(p.entries.at("BoxSize").value, "100 200 50");
  EXPECT_EQ(error_of(required_only + "BoxSize 100 200\n"),
            "run.param:10: BoxSize: takes one value (a cube) or three (x y z), not 2: '100 200'");
  EXPECT_EQ(error_of(required_only + "BoxSize 1 2 3 4\n"),
            "run.param:10: BoxSize: takes one value (a cube) or three (x y z), not 4: '1 2 3 4'");
  EXPECT_EQ(error_of(required_only + "BoxSize 1 -2 3\n"), "run.param:10: BoxSize: must be >= 0, not -2");
  EXPECT_EQ(error_of(required_only + "BoxSize 1 two 3\n"), "run.param:10: BoxSize: 'two' is not a finite real number");
}

// --- the accessors ------------------------------------------------------------------------------

TEST(Params, AskingWronglyIsAProgrammingError) {
  const ParameterSet p = parse_parameter_text(required_only, "x", plain_build());
  auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message([&] { p.real("TimeMaximum"); }),
            "ParameterSet: 'TimeMaximum' is not a key of the parameter registry (a programming error: add it to "
            "the registry or correct the name)");
  EXPECT_EQ(message([&] { p.integer("TimeMax"); }),
            "ParameterSet: TimeMax is a Real key, asked for as Integer (a programming error: use the accessor of its "
            "type)");
  EXPECT_NE(message([&] { p.real("BoxSize"); }).find("BoxSize is a Real3 key"), std::string::npos);
  EXPECT_NE(message([&] { p.string("DesNumNgb"); }).find("asked for as String"), std::string::npos);
  EXPECT_EQ(message([&] { p.real("OmegaBar"); }),
            "ParameterSet: OmegaBar has no value: its module FRAME=rotating is not in this build, so no code of that "
            "module should ask (a programming error)");
  EXPECT_NE(message([&] { p.given("Nope"); }).find("not a key"), std::string::npos);
  EXPECT_NE(message([&] { p.where("Nope"); }).find("not a key"), std::string::npos);
  EXPECT_NE(message([&] { ParameterSet{}.real("TimeMax"); }).find("not made by read_parameter_file"), std::string::npos);
}

TEST(Params, UsedValuesFileHasGadgetLayoutAndReadsBack) {
  const ParameterSet p = parse_parameter_text(required_only + "BoxSize 1 2 3\n", "min.param", thesis_build());
  const auto used = p.used_values();
  // Every key of the engine and of this build's modules, none of the others.
  const BuildInfo build = thesis_build();
  const auto in_build = [&](const KeySpec& k) {
    return k.module.empty() || std::find(build.modules.begin(), build.modules.end(), k.module) != build.modules.end();
  };
  std::vector<std::string_view> expected;
  for (const KeySpec& k : registry())
    if (in_build(k)) expected.push_back(k.name);
  ASSERT_EQ(used.size(), expected.size());
  EXPECT_EQ(used.front(), (std::pair<std::string, std::string>{"InitCondFile", "ics/cmz.dat"}));
  for (std::size_t i = 0; i < used.size(); ++i) EXPECT_EQ(used[i].first, expected[i]);

  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const fs::path file = fs::temp_directory_path() /
                        ("gcturb_usedvalues_" + std::to_string(getpid()) + "_" + std::to_string(rank));
  p.write_used_values(file.string());
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  // "%-35s%s\n" as Gadget-2's begrun.c writes it.
  EXPECT_NE(s.find("\nTimeMax                            100.0\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\nSnapFormat                         3\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\nBoxSize                            1 2 3\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\nOmegaBar                           40\n"), std::string::npos) << s;
  EXPECT_NE(s.find("\n% OutputListFilename               (empty)\n"), std::string::npos) << s;
  // It is a parameter file of this build, giving the same values.
  const ParameterSet again = read_parameter_file(file.string(), thesis_build());
  EXPECT_EQ(again.used_values(), used);
  fs::remove(file);

  try {
    p.write_used_values("/nonexistent-dir/parameters-usedvalues");
    FAIL();
  } catch (const Error& e) {
    EXPECT_TRUE(starts_with(e.what(), "/nonexistent-dir/parameters-usedvalues.tmp: cannot write")) << e.what();
  }
}

// --- the registry and its documentation --------------------------------------------------------

TEST(Registry, EveryKeyIsDocumentedAndItsDefaultPasses) {
  const std::set<std::string> flags = {"POTENTIAL", "FRAME", "SELFGRAVITY", "PMGRID", "EOS",
                                       "EXTERNALPRESSURE", "DRIVING", "OUTFLOW", "KERNEL"};
  std::set<std::string_view> names;
  std::string all_defaults;
  for (const KeySpec& k : registry()) {
    SCOPED_TRACE(std::string(k.name));
    EXPECT_TRUE(names.insert(k.name).second) << "declared twice";
    EXPECT_FALSE(k.unit.empty());
    EXPECT_FALSE(k.meaning.empty());
    EXPECT_EQ(k.meaning.find('\n'), std::string_view::npos) << "the meaning is one line";
    if (k.required) {
      EXPECT_TRUE(k.default_value.empty());
    }
    EXPECT_EQ(k.group == Group::Modules, !k.module.empty());
    if (!k.module.empty()) {
      const auto eq = k.module.find('=');
      ASSERT_NE(eq, std::string_view::npos);
      EXPECT_TRUE(flags.count(std::string(k.module.substr(0, eq)))) << k.module << " is not a make flag";
    }
    const auto& modules = thesis_build().modules;
    const bool in_build = k.module.empty() || std::find(modules.begin(), modules.end(), k.module) != modules.end();
    if (!k.required && !k.default_value.empty() && in_build)
      all_defaults += std::string(k.name) + " " + std::string(k.default_value) + "\n";
  }
  // Giving every default explicitly parses (each default passes its own type and range check).
  const ParameterSet p = parse_parameter_text(required_only + all_defaults, "defaults.param", thesis_build());
  EXPECT_EQ(p.used_values(), parse_parameter_text(required_only, "x", thesis_build()).used_values());
  // The keys the task lists, by group.
  for (const char* key : {"InitCondFile", "OutputDir", "TimeBegin", "TimeMax", "TimeBetSnapshot",
                          "TimeOfFirstSnapshot", "UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"})
    EXPECT_TRUE(find_key(key) != nullptr && find_key(key)->required) << key;
  EXPECT_EQ(find_key("TurbEnergyIn")->module, "DRIVING=1");
  EXPECT_EQ(find_key("DensityDepenTurb")->module, "DRIVING=1");
  EXPECT_EQ(find_key("OutTestTurbFile")->module, "DRIVING=1");
  EXPECT_EQ(find_key("ExternalPressure")->module, "EXTERNALPRESSURE=1");
  EXPECT_EQ(find_key("OmegaBar")->module, "FRAME=rotating");
  EXPECT_EQ(find_key("NoSuchKey"), nullptr);
  EXPECT_EQ(registry().size(), 125u) << "a key was added or removed: update this count";
}

// docs/parameters.md is the generated page, byte for byte (the tests run from the repo root).
// Regenerate it with `make docs`, or GCTURB_UPDATE_DOCS=1 build/generic/tests/test_params.
TEST(Registry, DocsPageIsTheGeneratedOne) {
  const std::string generated = parameters_markdown();
  const char* update = std::getenv("GCTURB_UPDATE_DOCS");
  if (update != nullptr && std::string(update) == "1") std::ofstream("docs/parameters.md", std::ios::binary) << generated;
  std::ifstream in("docs/parameters.md", std::ios::binary);
  ASSERT_TRUE(in) << "docs/parameters.md not found: run the tests from the repository root";
  std::stringstream committed;
  committed << in.rdbuf();
  EXPECT_TRUE(committed.str() == generated)
      << "docs/parameters.md differs from the key registry: regenerate it with `make docs` (or "
         "GCTURB_UPDATE_DOCS=1 build/generic/tests/test_params) and commit it";
  for (const KeySpec& k : registry())
    EXPECT_NE(generated.find("| `" + std::string(k.name) + "` |"), std::string::npos) << k.name;
}

TEST(BuildInfo, CurrentBuildSpellsTheMakefileFlags) {
  const BuildInfo b = current_build();
  EXPECT_EQ(b.setup, GCTURB_SETUP_NAME);
  ASSERT_EQ(b.modules.size(), 10u);
  // GCTURB_BUILD_FLAGS is the Makefile's "SETUP=x POTENTIAL=y ..." line: every flag
  // current_build() reconstructs from the numeric macros must be spelled the same there.
  std::set<std::string> words;
  std::istringstream flags(GCTURB_BUILD_FLAGS);
  for (std::string w; flags >> w;) words.insert(w);
  for (const std::string& m : b.modules) EXPECT_TRUE(words.count(m)) << m << " not in " << GCTURB_BUILD_FLAGS;
  bool has_own_setup = false;
  for (const auto& [name, setup_flags] : b.setups) has_own_setup |= name == b.setup;
  EXPECT_TRUE(has_own_setup) << "setups.inc lacks SETUP=" << b.setup;
  // A generic build refuses the thesis keys, naming a SETUP from the real table when one has them.
  if (b.setup == "generic") {
    EXPECT_NE(error_of(required_only + "OmegaBar 40\n", b).find("SETUP=generic"), std::string::npos);
  }
}
