// The restart-file container (io/restart_file.hpp) and the restart helpers of
// run/restart.hpp: records read back bit for bit; every single damaged byte and every
// truncation is refused with the file's name; a committed set keeps the one named to keep
// (io/restart_set.hpp), a failed write leaves the sets untouched; keys that must not change
// keep their old values.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "core/build_info.hpp"
#include "core/error.hpp"
#include "core/params.hpp"
#include "domain/collective_error.hpp"
#include "io/restart_file.hpp"
#include "io/restart_set.hpp"
#include "mpi_test_support.hpp"
#include "run/restart.hpp"

namespace gcturb {
namespace {

using testing::comm_rank;
using testing::SharedTempDir;

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write_all(const std::string& path, const std::string& data) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << data;
}

// One small file: a value, a text, an array, put in place as `path`.
void write_example(const std::string& path, double time) {
  io::RestartWriter w(path);
  w.value("time", time);
  w.text("name", "gcturb");
  w.array("ids", std::vector<std::uint64_t>{3, 1, std::numeric_limits<std::uint64_t>::max()});
  w.finish();
  w.file().commit();
}

// This rank's file of set `set` of "restart" in `dir`, committed as a set keeping `keep`.
void write_example_set(const std::string& dir, std::uint64_t set, double time, std::uint64_t keep) {
  io::RestartWriter w(io::restart_set_file(dir, "restart", set, comm_rank()));
  w.value("time", time);
  w.finish();
  io::commit_restart_set(w, dir, "restart", {.set = set, .set_id = set, .ranks = testing::comm_size()}, keep,
                         MPI_COMM_WORLD);
}

TEST(RestartFile, RecordsReadBackBitForBit) {
  SharedTempDir dir;
  const std::string path = dir.file("restart." + std::to_string(comm_rank()));
  const double t = std::nextafter(0.1, 1.0);
  write_example(path, t);
  io::RestartReader r(path);
  double time = 0;
  r.value("time", time);
  EXPECT_EQ(time, t);
  EXPECT_EQ(r.peek(), "name");
  EXPECT_EQ(r.text("name"), "gcturb");
  std::vector<std::uint64_t> ids;
  r.array("ids", ids);
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{3, 1, std::numeric_limits<std::uint64_t>::max()}));
  EXPECT_EQ(r.peek(), "");
}

TEST(RestartFile, EveryFlippedByteAndEveryTruncationIsRefusedNamingTheFile) {
  SharedTempDir dir;
  const std::string path = dir.file("restart." + std::to_string(comm_rank()));
  write_example(path, 0.5);
  const std::string good = read_all(path);
  auto refused = [&](const std::string& damaged, const std::string& what) {
    write_all(path, damaged);
    try {
      io::RestartReader r(path);
      ADD_FAILURE() << what << " was read without complaint";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("restart file " + path + ": "), std::string::npos) << e.what();
    }
  };
  for (std::size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] = static_cast<char>(bad[i] ^ 0x01);
    refused(bad, "a flip of byte " + std::to_string(i));
  }
  for (std::size_t n = 0; n < good.size(); ++n) refused(good.substr(0, n), "the first " + std::to_string(n) + " bytes");
  refused(good + "x", "a file with a byte appended");
}

TEST(RestartFile, ARecordOfAnotherNameIsRefusedNamingBoth) {
  SharedTempDir dir;
  const std::string path = dir.file("restart." + std::to_string(comm_rank()));
  write_example(path, 0.5);
  io::RestartReader r(path);
  double x = 0;
  try {
    r.value("step", x);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("record 'step' expected, 'time' found"), std::string::npos) << e.what();
  }
  r.skip_to("ids");
  std::vector<std::uint64_t> ids;
  r.array("ids", ids);
  EXPECT_EQ(ids.size(), 3u);
}

TEST(RestartSet, CommitKeepsTheNamedSetAndAFailedWriteChangesNothing) {
  SharedTempDir dir;
  const std::string d = dir.file("");
  write_example_set(d, 1, 1.0, 0);
  write_example_set(d, 2, 2.0, 1);
  write_example_set(d, 3, 3.0, 2);  // set 1 goes
  MPI_Barrier(MPI_COMM_WORLD);
  const io::RestartSetListing listing = io::list_restart_sets(d, "restart");
  EXPECT_EQ(listing.committed, (std::vector<std::uint64_t>{3, 2}));
  EXPECT_EQ(listing.highest, 3u);
  EXPECT_TRUE(listing.unfinished.empty());
  EXPECT_EQ(io::read_restart_manifest(io::restart_set_manifest(d, "restart", 3)).ranks, testing::comm_size());
  double t = 0;
  io::RestartReader(io::restart_set_file(d, "restart", 2, comm_rank())).value("time", t);
  EXPECT_EQ(t, 2.0);
  MPI_Barrier(MPI_COMM_WORLD);
  // A write that fails on one rank (here: the last) is abandoned by all before any rename.
  {
    io::RestartWriter w(io::restart_set_file(d, "restart", 4, comm_rank()));
    w.value("time", 4.0);
    std::string problem;
    if (comm_rank() == testing::comm_size() - 1) problem = "disk full (simulated)";
    else w.finish();
    EXPECT_THROW(domain::throw_if_any_rank(problem, MPI_COMM_WORLD), Error);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  EXPECT_EQ(io::list_restart_sets(d, "restart").committed, (std::vector<std::uint64_t>{3, 2}));
  for (const std::string& name : dir.listing()) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
  // Files of a set without a manifest (a write cut short) are unfinished, and so are temporaries.
  MPI_Barrier(MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    write_all(io::restart_set_file(d, "restart", 7, 0), "cut short");
    write_all(io::restart_set_manifest(d, "restart", 8) + ".tmp-99", "cut short");
    const io::RestartSetListing after = io::list_restart_sets(d, "restart");
    EXPECT_EQ(after.committed, (std::vector<std::uint64_t>{3, 2}));
    EXPECT_EQ(after.highest, 8u);
    std::vector<std::string> names;
    for (const std::string& p : after.unfinished) names.push_back(std::filesystem::path(p).filename().string());
    EXPECT_EQ(names, (std::vector<std::string>{"restart-7.0", "restart-8.set.tmp-99"}));
  }
  MPI_Barrier(MPI_COMM_WORLD);
}

TEST(RestartParameters, KeysThatMustNotChangeKeepTheirValueAndWarnOthersChange) {
  const std::string text =
      "InitCondFile ics\nOutputDir out\nTimeBegin 0\nTimeMax 2\nTimeBetSnapshot 0.1\nTimeOfFirstSnapshot 0\n"
      "UnitLength_in_cm 1\nUnitMass_in_g 1\nUnitVelocity_in_cm_per_s 1\nMaxSizeTimestep 0.01\n"
      "MinSizeTimestep 0.01\nSofteningHalo 0.1\nTimeLimitCPU 100\nErrTolTheta 0.5\n";
  params::ParameterSet now = params::parse_parameter_text(text, "run.param", current_build());
  const std::vector<std::pair<std::string, std::string>> stored = {
      {"TimeMax", "1"}, {"SofteningHalo", "0.05"}, {"TimeLimitCPU", "5"}, {"ErrTolTheta", "5e-1"}};
  std::vector<std::string> warnings;
  const params::ParameterSet merged = merge_restart_parameters(now, stored, "out/restart.0", warnings);
  EXPECT_EQ(merged.real("TimeMax"), 2.0);          // may change
  EXPECT_EQ(merged.real("TimeLimitCPU"), 100.0);   // may change
  EXPECT_EQ(merged.real("SofteningHalo"), 0.05);   // must not: the old value
  EXPECT_EQ(merged.real("ErrTolTheta"), 0.5);      // the same number, spelled otherwise: no warning
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("run.param:12: SofteningHalo is '0.1' here but '0.05'"), std::string::npos) << warnings[0];
  EXPECT_EQ(merged.where("SofteningHalo"), "out/restart.0:0");
  EXPECT_TRUE(may_change_on_restart("CpuTimeBetRestartFile"));
  EXPECT_FALSE(may_change_on_restart("MaxSizeTimestep"));
}

TEST(RestartSnapshots, LastNumberAndMovingAsideSeeEveryFormatAndNothingElse) {
  if (comm_rank() != 0) GTEST_SKIP() << "serial helpers";
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "gcturb_test_restart_snapshots";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (const char* name : {"snap_000", "snap_001.hdf5", "snap_002.0", "snap_002.1", "snap_003.1.hdf5",
                           "snap_010.hdf5.tmp-12", "snap_011.bak-1", "snapshot_050", "snap_x", "snap_012a"})
    write_all((dir / name).string(), name);
  EXPECT_EQ(last_snapshot_number(dir.string(), "snap"), 3);
  EXPECT_EQ(last_snapshot_number(dir.string(), "none"), -1);
  const auto moved = move_aside_snapshots_from(dir.string(), "snap", 2);
  EXPECT_EQ(moved.size(), 3u);
  for (const char* name : {"snap_002.0.bak-1", "snap_002.1.bak-1", "snap_003.1.hdf5.bak-1", "snap_001.hdf5"})
    EXPECT_TRUE(std::filesystem::exists(dir / name)) << name;
  write_all((dir / "snap_002.0").string(), "again");
  move_aside_snapshots_from(dir.string(), "snap", 2);
  EXPECT_EQ(read_all((dir / "snap_002.0.bak-2").string()), "again");  // the first .bak-1 stays
  EXPECT_EQ(read_all((dir / "snap_002.0.bak-1").string()), "snap_002.0");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace gcturb
