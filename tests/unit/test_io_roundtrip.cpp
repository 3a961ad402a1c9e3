// Snapshots written by gcturb read back exactly (at the precision written), in formats 1, 2
// and 3, single- and multi-file, on any number of ranks (run under mpirun -np 2 / 3 too);
// the temporary-name rule; and two hooks for the pytest suite tests/io (write sample files,
// read a python-written IC), active only when their environment variables are set.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <string>
#include <tuple>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "io/atomic_file.hpp"
#include "io/snapshot.hpp"
#include "mpi_test_support.hpp"

namespace {

using namespace gcturb;
namespace fs = std::filesystem;

using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;
// A directory every rank sees.
struct SharedTempDir : gcturb::testing::SharedTempDir {
  SharedTempDir() : gcturb::testing::SharedTempDir("gcturb_io") {}
};

// A value with a full 53-bit mantissa, spread over magnitudes, from (id, field): rounding
// it to single precision changes it, so precision mistakes show.
double value_of(std::uint64_t id, int field) {
  std::uint64_t x = id * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(field) * 0xBF58476D1CE4E5B9ull;
  x ^= x >> 31;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 29;
  const double unit = static_cast<double>(x >> 11) / 9007199254740992.0;  // [0, 1)
  return (unit - 0.5) * std::pow(10.0, field % 5 - 2);
}

constexpr std::array<std::uint64_t, kNumTypes> kCounts = {11, 7, 0, 5, 3, 1};
constexpr double kHaloMass = 0.375;     // type 1: all equal, kept in the MassTable
constexpr double kBulgeTableMass = 2.0;  // type 3: asked for, but the masses differ

// The test particles: global particle g of type t goes to rank g % N_ranks, gas first.
ParticleStore make_particles(std::uint64_t id_offset = 1000) {
  ParticleStore p;
  std::uint64_t g = 0;
  for (int t = 0; t < kNumTypes; ++t)
    for (std::uint64_t k = 0; k < kCounts[t]; ++k, ++g) {
      if (static_cast<int>(g % static_cast<std::uint64_t>(comm_size())) != comm_rank()) continue;
      const std::uint64_t id = id_offset + 3 * g;
      p.resize(p.size() + 1);
      const std::size_t i = p.size() - 1;
      p.id[i] = id;
      p.type[i] = static_cast<std::uint8_t>(t);
      p.position[i] = {value_of(id, 0), value_of(id, 1), value_of(id, 2)};
      p.velocity[i] = {value_of(id, 3), value_of(id, 4), value_of(id, 5)};
      p.mass[i] = t == 1 ? kHaloMass : 1.0 + std::abs(value_of(id, 6));
      p.potential[i] = value_of(id, 7);
      p.gravity_acceleration[i] = {value_of(id, 8), value_of(id, 9), value_of(id, 10)};
      if (t == kGasType) {
        p.internal_energy[i] = std::abs(value_of(id, 11));
        p.density[i] = std::abs(value_of(id, 12));
        p.smoothing_length[i] = std::abs(value_of(id, 13));
      }
    }
  return p;
}

io::SnapshotMeta make_meta(bool double_precision, bool extras) {
  io::SnapshotMeta m;
  m.time = 0.123456789012345;
  m.box_size = 0;
  m.redshift = 0;
  m.write_potential = extras;
  m.write_acceleration = extras;
  m.double_precision = double_precision;
  m.mass_table = {0, kHaloMass, 0, kBulgeTableMass, 0, 0};
  m.parameters = {{"InitCondFile", "ics/test"}, {"TimeMax", "100"}, {"ErrTolForceAcc", "0.005"},
                  {"BoxSize", "0"}, {"OutputDir", "out/"}};
  m.unit_length_cm = 3.0856775814913673e18;
  m.unit_mass_g = 1.98841e33;
  m.unit_velocity_cm_per_s = 1e5;
  m.code_version = "test-version";
  m.build_flags = "SETUP=test";
  return m;
}

using gcturb::testing::gather_sorted;

double as_written(double x, bool double_precision) {
  return double_precision ? x : static_cast<double>(static_cast<float>(x));
}

// Every field equal, bit for bit, to the original rounded to the precision written.
void expect_same_particles(const ParticleStore& written, const ParticleStore& read, bool dp, bool extras,
                           const std::array<double, kNumTypes>& table) {
  ASSERT_EQ(written.size(), read.size());
  auto same = [&](double original, double got, const char* what, std::size_t i) {
    const double want = as_written(original, dp);
    EXPECT_EQ(std::memcmp(&want, &got, sizeof(double)), 0)
        << what << " of ID " << written.id[i] << ": wrote " << original << ", expected " << want << ", read " << got;
  };
  for (std::size_t i = 0; i < written.size(); ++i) {
    ASSERT_EQ(written.id[i], read.id[i]);
    ASSERT_EQ(written.type[i], read.type[i]) << "ID " << written.id[i];
    for (int k = 0; k < 3; ++k) {
      same(written.position[i][k], read.position[i][k], "position", i);
      same(written.velocity[i][k], read.velocity[i][k], "velocity", i);
      if (extras) same(written.gravity_acceleration[i][k], read.gravity_acceleration[i][k], "acceleration", i);
      else EXPECT_EQ(read.gravity_acceleration[i][k], 0.0);
    }
    if (table[written.type[i]] != 0) EXPECT_EQ(read.mass[i], table[written.type[i]]);  // exact: a double in the header
    else same(written.mass[i], read.mass[i], "mass", i);
    if (extras) same(written.potential[i], read.potential[i], "potential", i);
    else EXPECT_EQ(read.potential[i], 0.0);
    if (written.type[i] == kGasType) {
      same(written.internal_energy[i], read.internal_energy[i], "internal energy", i);
      same(written.density[i], read.density[i], "density", i);
      same(written.smoothing_length[i], read.smoothing_length[i], "smoothing length", i);
    }
  }
}

// What read_initial_conditions promises about each rank's share: gas first, and gas and
// non-gas each spread evenly (piece r of n is [n r / P, n (r + 1) / P)).
void expect_even_share(const ParticleStore& local, std::uint64_t n_gas, std::uint64_t n_other) {
  const std::size_t gas = local.count_gas();
  for (std::size_t i = gas; i < local.size(); ++i) EXPECT_NE(local.type[i], kGasType) << "gas after non-gas";
  const auto r = static_cast<std::uint64_t>(comm_rank()), p = static_cast<std::uint64_t>(comm_size());
  EXPECT_EQ(gas, n_gas * (r + 1) / p - n_gas * r / p);
  EXPECT_EQ(local.size() - gas, n_other * (r + 1) / p - n_other * r / p);
}

std::vector<std::string> expected_names(const std::string& base, int format, int num_files) {
  std::vector<std::string> names;
  for (int k = 0; k < num_files; ++k)
    names.push_back(fs::path(io::snapshot_file_name(base, format, num_files, k)).filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST(SnapshotFileName, AsGadget2MakesThem) {
  EXPECT_EQ(io::snapshot_file_name("out/snap_005", 1, 1, 0), "out/snap_005");
  EXPECT_EQ(io::snapshot_file_name("out/snap_005", 2, 1, 0), "out/snap_005");
  EXPECT_EQ(io::snapshot_file_name("out/snap_005", 3, 1, 0), "out/snap_005.hdf5");
  EXPECT_EQ(io::snapshot_file_name("out/snap_005", 1, 4, 3), "out/snap_005.3");
  EXPECT_EQ(io::snapshot_file_name("out/snap_005", 3, 4, 2), "out/snap_005.2.hdf5");
}

// buffer: SnapshotMeta::buffer_bytes; 1 sends a file to its writer one particle at a time,
// 500 in pieces of three records that cross the types' and the ranks' boundaries.
class RoundTrip : public ::testing::TestWithParam<std::tuple<int, int, bool, bool, std::size_t>> {};

TEST_P(RoundTrip, EveryFieldBackBitForBit) {
  const auto [format, num_files, dp, extras, buffer] = GetParam();
  SharedTempDir dir;
  const ParticleStore original = make_particles();
  io::SnapshotMeta meta = make_meta(dp, extras);
  meta.buffer_bytes = buffer;
  const std::string base = dir.file("snap_007");
  io::write_snapshot(base, format, num_files, original, meta, MPI_COMM_WORLD);
  MPI_Barrier(MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    EXPECT_EQ(dir.listing(), expected_names(base, format, num_files)) << "no temporary left";
  }

  ParticleStore local;
  const io::IcInfo info = io::read_initial_conditions(base, format, local, MPI_COMM_WORLD);
  const std::array<double, kNumTypes> table = {0, kHaloMass, 0, 0, 0, 0};  // type 3's masses differ
  EXPECT_EQ(info.mass_table, table);
  EXPECT_EQ(info.total, kCounts);
  EXPECT_EQ(info.num_files, num_files);
  EXPECT_EQ(info.format, format);
  EXPECT_EQ(info.time, meta.time);
  EXPECT_TRUE(info.has_density);
  EXPECT_TRUE(info.has_smoothing_length);
  EXPECT_EQ(info.has_potential, extras);
  EXPECT_EQ(info.has_acceleration, extras);
  EXPECT_EQ(info.double_precision, dp);
  EXPECT_FALSE(info.long_ids);
  expect_even_share(local, kCounts[0], std::accumulate(kCounts.begin() + 1, kCounts.end(), std::uint64_t{0}));
  expect_same_particles(gather_sorted(original), gather_sorted(local), dp, extras, table);
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip,
                         ::testing::Combine(::testing::Values(1, 2, 3), ::testing::Values(1, 3),
                                            ::testing::Bool(), ::testing::Bool(),
                                            ::testing::Values(std::size_t{0}, std::size_t{1}, std::size_t{500})),
                         [](const auto& test) {
                           return "format" + std::to_string(std::get<0>(test.param)) + "_files" +
                                  std::to_string(std::get<1>(test.param)) +
                                  (std::get<2>(test.param) ? "_double" : "_single") +
                                  (std::get<3>(test.param) ? "_potacc" : "") + "_buffer" +
                                  std::to_string(std::get<4>(test.param));
                         });

// A binary file written in pieces is the file written whole, byte for byte: every block's
// markers and values where Gadget-2's write_file puts them.
TEST(RoundTripPieces, BinaryFilesInPiecesAreTheWholeFilesBytes) {
  SharedTempDir dir;
  const ParticleStore original = make_particles();
  for (int format : {1, 2})
    for (int num_files : {1, 3}) {
      io::SnapshotMeta meta = make_meta(false, true);
      io::write_snapshot(dir.file("whole"), format, num_files, original, meta, MPI_COMM_WORLD);
      meta.buffer_bytes = 1;
      io::write_snapshot(dir.file("pieces"), format, num_files, original, meta, MPI_COMM_WORLD);
      MPI_Barrier(MPI_COMM_WORLD);
      if (comm_rank() == 0)
        for (int k = 0; k < num_files; ++k) {
          auto bytes = [](const std::string& path) {
            std::ifstream in(path, std::ios::binary);
            return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
          };
          const auto whole = bytes(io::snapshot_file_name(dir.file("whole"), format, num_files, k));
          EXPECT_GT(whole.size(), 256u);
          EXPECT_TRUE(whole == bytes(io::snapshot_file_name(dir.file("pieces"), format, num_files, k)))
              << "format " << format << ", file " << k << " of " << num_files;
        }
      MPI_Barrier(MPI_COMM_WORLD);
    }
}

TEST(RoundTripIds, IdsBeyond32BitsAreWrittenIn64Bits) {
  for (int format : {1, 3}) {
    SharedTempDir dir;
    const ParticleStore original = make_particles(std::uint64_t{1} << 40);
    io::write_snapshot(dir.file("snap"), format, 2, original, make_meta(false, false), MPI_COMM_WORLD);
    ParticleStore local;
    const io::IcInfo info = io::read_initial_conditions(dir.file("snap"), format, local, MPI_COMM_WORLD);
    EXPECT_TRUE(info.long_ids) << "format " << format;
    const ParticleStore a = gather_sorted(original), b = gather_sorted(local);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a.id[i], b.id[i]);
  }
}

TEST(RoundTripEmpty, RanksWithoutParticlesAndFilesWithoutGas) {
  // Only rank 0 has particles, and no gas at all: every other rank sends nothing, and the
  // later files of the set hold a single type.
  SharedTempDir dir;
  ParticleStore p;
  if (comm_rank() == 0)
    for (std::uint64_t k = 0; k < 4; ++k) {
      p.resize(p.size() + 1);
      p.id.back() = 10 + k;
      p.type.back() = static_cast<std::uint8_t>(k < 2 ? 1 : 4);
      p.mass.back() = 1.0 + static_cast<double>(k);
      p.position.back() = {static_cast<double>(k), 0, 0};
    }
  for (int format : {1, 2, 3}) {
    const std::string base = dir.file("nogas" + std::to_string(format));
    io::write_snapshot(base, format, 3, p, make_meta(false, true), MPI_COMM_WORLD);
    ParticleStore local;
    const io::IcInfo info = io::read_initial_conditions(base, format, local, MPI_COMM_WORLD);
    EXPECT_EQ(info.total, (std::array<std::uint64_t, 6>{0, 2, 0, 0, 2, 0}));
    EXPECT_FALSE(info.has_density);
    const ParticleStore all = gather_sorted(local);
    ASSERT_EQ(all.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(all.id[k], 10 + k);
      EXPECT_EQ(all.mass[k], 1.0 + static_cast<double>(k));
      EXPECT_EQ(all.position[k].x, static_cast<double>(k));
    }
  }
}

TEST(TemporaryName, UncommittedFileNeverReplacesTheGoodOne) {
  SharedTempDir dir;
  if (comm_rank() == 0) {
    const std::string good = dir.file("snap_001");
    std::ofstream(good) << "good snapshot";
    {
      io::AtomicOutputFile out(good);
      EXPECT_NE(out.temp_path(), good);
      std::ofstream(out.temp_path()) << "half-writ";
      EXPECT_TRUE(fs::exists(out.temp_path()));
      // destroyed without commit(), as when the writer throws
    }
    std::ifstream in(good);
    std::string text;
    std::getline(in, text);
    EXPECT_EQ(text, "good snapshot");
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"snap_001"}) << "the temporary is removed";
    {
      io::AtomicOutputFile out(good);
      std::ofstream(out.temp_path()) << "new snapshot";
      out.commit();
    }
    std::ifstream again(good);
    std::getline(again, text);
    EXPECT_EQ(text, "new snapshot");
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"snap_001"});
  }
}

TEST(TemporaryName, FailedRenameThrowsOnEveryRankAndLeavesNoTemporary) {
  SharedTempDir dir;
  // A directory under the snapshot's name: the file is written, but cannot be renamed onto it.
  if (comm_rank() == 0) fs::create_directory(dir.file("snap_002"));
  MPI_Barrier(MPI_COMM_WORLD);
  const ParticleStore p = make_particles();
  for (int format : {1, 3}) {
    const std::string base = dir.file(format == 3 ? "snap_002.hdf5" : "snap_002");
    if (format == 3 && comm_rank() == 0) fs::create_directory(base);
    MPI_Barrier(MPI_COMM_WORLD);
    try {
      io::write_snapshot(format == 3 ? dir.file("snap_002") : base, format, 1, p, make_meta(false, false),
                         MPI_COMM_WORLD);
      ADD_FAILURE() << "writing onto a directory did not fail";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot rename"), std::string::npos) << e.what();
    }
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    EXPECT_EQ(dir.listing(), (std::vector<std::string>{"snap_002", "snap_002.hdf5"}));
  }
}

TEST(WriteArguments, BadFormatOrTypeIsRefusedOnEveryRank) {
  SharedTempDir dir;
  ParticleStore p = make_particles();
  EXPECT_THROW(io::write_snapshot(dir.file("s"), 4, 1, p, make_meta(false, false), MPI_COMM_WORLD), Error);
  EXPECT_THROW(io::write_snapshot(dir.file("s"), 1, 0, p, make_meta(false, false), MPI_COMM_WORLD), Error);
  if (comm_rank() == comm_size() - 1 && p.size() > 0) p.type[0] = 6;
  EXPECT_THROW(io::write_snapshot(dir.file("s"), 1, 1, p, make_meta(false, false), MPI_COMM_WORLD), Error);
  MPI_Barrier(MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    EXPECT_TRUE(dir.listing().empty());
  }
}

// --- hooks for tests/io (pytest) ---------------------------------------------------------

// GCTURB_IO_SAMPLE_DIR=dir: writes sample snapshots of the test particles in every format
// into dir, and dir/expected.txt with every particle's values at full precision.
TEST(PythonInterop, WriteSamples) {
  const char* dir = std::getenv("GCTURB_IO_SAMPLE_DIR");
  if (dir == nullptr) GTEST_SKIP() << "set GCTURB_IO_SAMPLE_DIR to write the sample files for tests/io";
  const ParticleStore p = make_particles();
  const std::string d = dir;
  struct Sample { const char* name; int format, files; bool dp, extras, long_ids; };
  for (const Sample& s : {Sample{"sample_f1", 1, 1, false, true, false}, Sample{"sample_f2", 2, 1, false, true, false},
                          Sample{"sample_f3", 3, 1, false, true, false}, Sample{"sample_f3_double", 3, 1, true, false, false},
                          Sample{"sample_f3_multi", 3, 3, false, true, false}, Sample{"sample_f1_multi", 1, 3, false, false, false},
                          Sample{"sample_f1_double", 1, 1, true, true, true}}) {
    io::SnapshotMeta meta = make_meta(s.dp, s.extras);
    meta.long_ids = s.long_ids;
    io::write_snapshot(d + "/" + s.name, s.format, s.files, p, meta, MPI_COMM_WORLD);
  }
  const ParticleStore all = gather_sorted(p);
  if (comm_rank() == 0) {
    std::FILE* out = std::fopen((d + "/expected.txt").c_str(), "w");
    ASSERT_NE(out, nullptr);
    const io::SnapshotMeta meta = make_meta(false, true);
    std::fprintf(out, "# time %.17g\n# mass_table", meta.time);
    for (double m : {0.0, kHaloMass, 0.0, 0.0, 0.0, 0.0}) std::fprintf(out, " %.17g", m);
    std::fprintf(out, "\n# id type mass x y z vx vy vz u rho hsml pot ax ay az\n");
    for (std::size_t i = 0; i < all.size(); ++i) {
      std::fprintf(out, "%llu %d", static_cast<unsigned long long>(all.id[i]), all.type[i]);
      const double v[] = {all.mass[i], all.position[i].x, all.position[i].y, all.position[i].z,
                          all.velocity[i].x, all.velocity[i].y, all.velocity[i].z, all.internal_energy[i],
                          all.density[i], all.smoothing_length[i], all.potential[i],
                          all.gravity_acceleration[i].x, all.gravity_acceleration[i].y, all.gravity_acceleration[i].z};
      for (double x : v) std::fprintf(out, " %.17g", x);
      std::fprintf(out, "\n");
    }
    std::fclose(out);
  }
}

// GCTURB_IO_READ_PATH=ic GCTURB_IO_READ_FORMAT=n GCTURB_IO_REWRITE_BASE=base: reads the IC
// (e.g. written by analysis/snapshot.py) and writes what it read as base.hdf5 in double
// precision, plus base.info (IcInfo as `key value` lines). A read error fails the test with
// gcturb's message.
TEST(PythonInterop, ReadAndRewrite) {
  const char* path = std::getenv("GCTURB_IO_READ_PATH");
  const char* format = std::getenv("GCTURB_IO_READ_FORMAT");
  const char* base = std::getenv("GCTURB_IO_REWRITE_BASE");
  if (path == nullptr || format == nullptr || base == nullptr)
    GTEST_SKIP() << "set GCTURB_IO_READ_PATH, GCTURB_IO_READ_FORMAT and GCTURB_IO_REWRITE_BASE to read an IC for tests/io";
  ParticleStore local;
  io::IcInfo info;
  try {
    info = io::read_initial_conditions(path, std::atoi(format), local, MPI_COMM_WORLD);
  } catch (const Error& e) {
    FAIL() << "gcturb::Error: " << e.what();
  }
  io::SnapshotMeta meta;
  meta.time = info.time;
  meta.box_size = info.box_size;
  meta.mass_table = info.mass_table;
  meta.double_precision = true;
  meta.long_ids = info.long_ids;
  meta.write_potential = info.has_potential;
  meta.write_acceleration = info.has_acceleration;
  io::write_snapshot(base, 3, 1, local, meta, MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    std::ofstream out(std::string(base) + ".info");
    out.precision(17);
    out << "time " << info.time << "\nbox_size " << info.box_size << "\nnum_files " << info.num_files
        << "\nformat " << info.format << "\nhas_density " << info.has_density << "\nhas_smoothing_length "
        << info.has_smoothing_length << "\nhas_potential " << info.has_potential << "\nhas_acceleration "
        << info.has_acceleration << "\ndouble_precision " << info.double_precision << "\nlong_ids " << info.long_ids
        << "\ntotal";
    for (auto n : info.total) out << " " << n;
    out << "\nmass_table";
    for (auto m : info.mass_table) out << " " << m;
    out << "\n";
  }
}
