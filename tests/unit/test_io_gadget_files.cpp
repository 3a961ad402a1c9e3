// Gadget files that gcturb did not write: a minimal, independent format-1/2 writer below
// (byte by byte from Gadget-2's io_header layout and Fortran records, no src/io code) makes
// ICs with all six types and per-particle masses; gcturb must load them with the right
// counts and values, rewrite them byte for byte, and refuse every broken variant with a
// message that names the problem. Run on 1 rank and under mpirun -np 2 / 3.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <mpi.h>
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "io/snapshot.hpp"
#include "mpi_test_support.hpp"

namespace {

using namespace gcturb;
namespace fs = std::filesystem;

using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;
// A directory every rank sees.
struct SharedTempDir : gcturb::testing::SharedTempDir {
  SharedTempDir() : gcturb::testing::SharedTempDir("gcturb_gadget") {}
};

std::vector<char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}
void spit(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// --- the independent writer ----------------------------------------------------------------

struct HandParticle {
  int type;
  std::uint64_t id;
  double mass;  // used only if the type's MassTable entry is 0
  double pos[3], vel[3];
  double u = 0, rho = 0, hsml = 0;
};

struct HandIc {
  std::vector<HandParticle> particles;  // in file order: type by type
  double mass_table[6] = {0, 0, 0, 0, 0, 0};
  double time = 0.5, redshift = 0, box = 0, omega0 = 0, omega_lambda = 0, hubble = 0;
  int num_files = 1;
  std::int64_t npart_total_override[6] = {-1, -1, -1, -1, -1, -1};
  int flag_entropy = 0;
  int format = 1;
  bool wide_floats = false, wide_ids = false, big_endian = false;
  bool rho_hsml = false;
  bool skip_mass_block = false;  // write no MASS block even if the table asks for one
};

class Bytes {
 public:
  explicit Bytes(bool big_endian) : swap_(big_endian) {}
  template <class T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (swap_) std::reverse(b, b + sizeof(T));
    data.insert(data.end(), b, b + sizeof(T));
  }
  std::vector<char> data;

 private:
  bool swap_;
};

std::vector<char> hand_written(const HandIc& ic) {
  std::uint32_t npart[6] = {};
  for (const auto& p : ic.particles) ++npart[p.type];
  Bytes out(ic.big_endian);
  auto record = [&](const char* label, const Bytes& payload) {
    if (ic.format == 2) {
      out.put<std::int32_t>(8);
      out.data.insert(out.data.end(), label, label + 4);
      out.put<std::int32_t>(static_cast<std::int32_t>(payload.data.size() + 8));
      out.put<std::int32_t>(8);
    }
    out.put<std::uint32_t>(static_cast<std::uint32_t>(payload.data.size()));
    out.data.insert(out.data.end(), payload.data.begin(), payload.data.end());
    out.put<std::uint32_t>(static_cast<std::uint32_t>(payload.data.size()));
  };
  // struct io_header: npart[6] mass[6] time redshift flag_sfr flag_feedback npartTotal[6]
  // flag_cooling num_files BoxSize Omega0 OmegaLambda HubbleParam flag_stellarage flag_metals
  // npartTotalHighWord[6] flag_entropy_instead_u fill[60]
  Bytes h(ic.big_endian);
  for (auto n : npart) h.put<std::uint32_t>(n);
  for (double m : ic.mass_table) h.put<double>(m);
  h.put<double>(ic.time);
  h.put<double>(ic.redshift);
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(0);
  for (int t = 0; t < 6; ++t)
    h.put<std::uint32_t>(static_cast<std::uint32_t>(ic.npart_total_override[t] >= 0 ? ic.npart_total_override[t] : npart[t]));
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(ic.num_files);
  h.put<double>(ic.box);
  h.put<double>(ic.omega0);
  h.put<double>(ic.omega_lambda);
  h.put<double>(ic.hubble);
  h.put<std::int32_t>(0);
  h.put<std::int32_t>(0);
  for (int t = 0; t < 6; ++t) h.put<std::uint32_t>(0);
  h.put<std::int32_t>(ic.flag_entropy);
  while (h.data.size() < 256) h.data.push_back(0);
  record("HEAD", h);

  auto real = [&](Bytes& b, double v) {
    if (ic.wide_floats) b.put<double>(v);
    else b.put<float>(static_cast<float>(v));
  };
  Bytes pos(ic.big_endian), vel(ic.big_endian), ids(ic.big_endian), mass(ic.big_endian), u(ic.big_endian),
      rho(ic.big_endian), hsml(ic.big_endian);
  for (const auto& p : ic.particles) {
    for (int k = 0; k < 3; ++k) real(pos, p.pos[k]);
    for (int k = 0; k < 3; ++k) real(vel, p.vel[k]);
    if (ic.wide_ids) ids.put<std::uint64_t>(p.id);
    else ids.put<std::uint32_t>(static_cast<std::uint32_t>(p.id));
    if (ic.mass_table[p.type] == 0) real(mass, p.mass);
    if (p.type == 0) {
      real(u, p.u);
      real(rho, p.rho);
      real(hsml, p.hsml);
    }
  }
  if (!ic.particles.empty()) {
    record("POS ", pos);
    record("VEL ", vel);
    record("ID  ", ids);
  }
  if (!mass.data.empty() && !ic.skip_mass_block) record("MASS", mass);
  if (npart[0] > 0) {
    record("U   ", u);
    if (ic.rho_hsml) {
      record("RHO ", rho);
      record("HSML", hsml);
    }
  }
  return out.data;
}

// Six types, counts {4, 3, 2, 2, 3, 1}; types 1 and 4 take their mass from the MassTable,
// the others have per-particle masses. Every value is exact in single precision.
HandIc six_type_ic() {
  HandIc ic;
  ic.mass_table[1] = 0.25;
  ic.mass_table[4] = 1.5;
  const int counts[6] = {4, 3, 2, 2, 3, 1};
  std::uint64_t id = 100;
  for (int t = 0; t < 6; ++t)
    for (int k = 0; k < counts[t]; ++k, id += 7) {
      HandParticle p{};
      p.type = t;
      p.id = id;
      p.mass = 0.5 + 0.125 * static_cast<double>(id % 13);
      for (int c = 0; c < 3; ++c) {
        p.pos[c] = static_cast<double>(id) * 0.5 - 40.0 * c;
        p.vel[c] = -static_cast<double>(id % 17) * 0.25 + c;
      }
      if (t == 0) {
        p.u = 1.75 + static_cast<double>(k);
        p.rho = 0.0625 * (k + 1);
        p.hsml = 2.5 + 0.5 * k;
      }
      ic.particles.push_back(p);
    }
  return ic;
}

// Rank 0 writes the file, every rank waits for it.
void write_file(const std::string& path, const std::vector<char>& bytes) {
  if (comm_rank() == 0) spit(path, bytes);
  MPI_Barrier(MPI_COMM_WORLD);
}

using gcturb::testing::gather_sorted;

void expect_loaded(const HandIc& ic, const io::IcInfo& info, const ParticleStore& local) {
  std::array<std::uint64_t, 6> counts{};
  for (const auto& p : ic.particles) ++counts[p.type];
  EXPECT_EQ(info.total, counts);
  EXPECT_EQ(info.time, ic.time);
  for (int t = 0; t < 6; ++t) EXPECT_EQ(info.mass_table[t], ic.mass_table[t]);
  EXPECT_EQ(info.double_precision, ic.wide_floats);
  EXPECT_EQ(info.long_ids, ic.wide_ids);
  EXPECT_EQ(info.has_density, ic.rho_hsml);
  const ParticleStore all = gather_sorted(local);
  ASSERT_EQ(all.size(), ic.particles.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    const HandParticle& p = ic.particles[i];  // IDs ascend in file order
    ASSERT_EQ(all.id[i], p.id);
    EXPECT_EQ(all.type[i], p.type) << "ID " << p.id;
    EXPECT_EQ(all.mass[i], ic.mass_table[p.type] != 0 ? ic.mass_table[p.type] : p.mass) << "ID " << p.id;
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(all.position[i][c], p.pos[c]) << "ID " << p.id;
      EXPECT_EQ(all.velocity[i][c], p.vel[c]) << "ID " << p.id;
    }
    if (p.type == 0) {
      EXPECT_EQ(all.internal_energy[i], p.u) << "ID " << p.id;
      if (ic.rho_hsml) {
        EXPECT_EQ(all.density[i], p.rho);
        EXPECT_EQ(all.smoothing_length[i], p.hsml);
      }
    }
  }
  // Every rank holds its gas first.
  for (std::size_t i = local.count_gas(); i < local.size(); ++i) EXPECT_NE(local.type[i], kGasType);
}

// Reads `path` on every rank, expecting gcturb::Error whose message contains every piece.
void expect_refused(const std::string& path, int format, const std::vector<std::string>& pieces) {
  ParticleStore local;
  try {
    io::read_initial_conditions(path, format, local, MPI_COMM_WORLD);
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    const std::string message = e.what();
    for (const auto& piece : pieces)
      EXPECT_NE(message.find(piece), std::string::npos) << "message lacks '" << piece << "': " << message;
  }
}

io::SnapshotMeta meta_from(const io::IcInfo& info) {
  io::SnapshotMeta m;
  m.time = info.time;
  m.box_size = info.box_size;
  m.mass_table = info.mass_table;
  m.redshift = info.redshift;
  m.omega0 = info.omega0;
  m.omega_lambda = info.omega_lambda;
  m.hubble_param = info.hubble_param;
  m.double_precision = info.double_precision;
  m.long_ids = info.long_ids;
  m.write_potential = info.has_potential;
  m.write_acceleration = info.has_acceleration;
  return m;
}

}  // namespace

// --- loading -------------------------------------------------------------------------------

TEST(GadgetIc, SixTypesWithPerParticleMassesLoad) {
  SharedTempDir dir;
  const HandIc ic = six_type_ic();
  write_file(dir.file("ics"), hand_written(ic));
  ParticleStore local;
  const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  expect_loaded(ic, info, local);
}

TEST(GadgetIc, VariantsLoad) {
  struct Variant { const char* name; int format; bool wide_floats, wide_ids, big_endian, rho_hsml; };
  for (const Variant& v : {Variant{"format 2", 2, false, false, false, true},
                           Variant{"8-byte floats and IDs", 1, true, true, false, false},
                           Variant{"big-endian", 1, false, false, true, true},
                           Variant{"big-endian format 2, 8-byte floats", 2, true, false, true, false}}) {
    SharedTempDir dir;
    HandIc ic = six_type_ic();
    ic.format = v.format;
    ic.wide_floats = v.wide_floats;
    ic.wide_ids = v.wide_ids;
    ic.big_endian = v.big_endian;
    ic.rho_hsml = v.rho_hsml;
    if (v.wide_ids) ic.particles.back().id = (std::uint64_t{1} << 35) + 1;  // still the largest
    write_file(dir.file("ics"), hand_written(ic));
    ParticleStore local;
    SCOPED_TRACE(v.name);
    const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), v.format, local, MPI_COMM_WORLD);
    expect_loaded(ic, info, local);
  }
}

TEST(GadgetIc, SingleFileWithZeroTotalsIsAcceptedAsGadget2Does) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  for (auto& n : ic.npart_total_override) n = 0;
  write_file(dir.file("ics"), hand_written(ic));
  ParticleStore local;
  const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  EXPECT_EQ(info.total, (std::array<std::uint64_t, 6>{4, 3, 2, 2, 3, 1}));
}

TEST(GadgetIc, MultiFileSetWrittenByHandLoads) {
  // Two files, split unevenly, named base.0 and base.1; each header gives the set's totals.
  SharedTempDir dir;
  const HandIc all = six_type_ic();
  HandIc a = all, b = all;
  a.particles.clear();
  b.particles.clear();
  for (std::size_t i = 0; i < all.particles.size(); ++i) (i % 3 == 0 ? a : b).particles.push_back(all.particles[i]);
  for (int t = 0; t < 6; ++t) {
    std::int64_t n = 0;
    for (const auto& p : all.particles) n += p.type == t;
    a.npart_total_override[t] = b.npart_total_override[t] = n;
  }
  a.num_files = b.num_files = 2;
  write_file(dir.file("ics.0"), hand_written(a));
  write_file(dir.file("ics.1"), hand_written(b));
  ParticleStore local;
  const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  EXPECT_EQ(info.num_files, 2);
  // the set is read in (type, file, index) order; compare by ID
  HandIc sorted = all;
  expect_loaded(sorted, info, local);
  // naming one file of the set works too
  ParticleStore again;
  EXPECT_EQ(io::read_initial_conditions(dir.file("ics.1"), 1, again, MPI_COMM_WORLD).num_files, 2);
}

// --- byte-exact rewrite ----------------------------------------------------------------------

TEST(GadgetIc, ReadThenWriteGivesIdenticalBytes) {
  struct Variant { int format; bool wide_floats, wide_ids; };
  for (const Variant& v : {Variant{1, false, false}, Variant{2, false, false}, Variant{1, true, true}}) {
    SharedTempDir dir;
    HandIc ic = six_type_ic();
    ic.format = v.format;
    ic.wide_floats = v.wide_floats;
    ic.wide_ids = v.wide_ids;
    ic.rho_hsml = true;  // the blocks gcturb writes for gas
    ic.time = 1.25;
    ic.box = 0;
    const std::vector<char> original = hand_written(ic);
    write_file(dir.file("ics"), original);
    ParticleStore local;
    const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), v.format, local, MPI_COMM_WORLD);
    io::write_snapshot(dir.file("again"), v.format, 1, local, meta_from(info), MPI_COMM_WORLD);
    if (comm_rank() == 0) {
      const std::vector<char> rewritten = slurp(dir.file("again"));
      EXPECT_EQ(rewritten.size(), original.size()) << "format " << v.format;
      EXPECT_TRUE(rewritten == original) << "format " << v.format << ": bytes differ";
    }
  }
}

TEST(GadgetIc, MultiFileSnapshotRewritesIdentically) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  write_file(dir.file("ics"), hand_written(ic));
  ParticleStore local;
  io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  io::SnapshotMeta meta = meta_from(info);
  meta.write_potential = meta.write_acceleration = true;
  for (std::size_t i = 0; i < local.size(); ++i) {
    local.potential[i] = -static_cast<double>(local.id[i]);
    local.gravity_acceleration[i] = {1.0, 2.0, static_cast<double>(local.id[i])};
  }
  io::write_snapshot(dir.file("a"), 1, 3, local, meta, MPI_COMM_WORLD);
  ParticleStore back;
  info = io::read_initial_conditions(dir.file("a"), 1, back, MPI_COMM_WORLD);
  EXPECT_TRUE(info.has_potential);
  EXPECT_TRUE(info.has_acceleration);
  io::write_snapshot(dir.file("b"), 1, 3, back, meta_from(info), MPI_COMM_WORLD);
  if (comm_rank() == 0) {
    for (int k = 0; k < 3; ++k)
      EXPECT_TRUE(slurp(dir.file("a." + std::to_string(k))) == slurp(dir.file("b." + std::to_string(k)))) << "file " << k;
  }
}

// --- refusals ----------------------------------------------------------------------------------

namespace {
// Byte offset of block `index` (0 = header) in a format-1 file from hand_written().
std::size_t block_offset(const std::vector<char>& bytes, int index) {
  std::size_t at = 0;
  for (int k = 0; k < index; ++k) {
    std::uint32_t n;
    std::memcpy(&n, bytes.data() + at, 4);
    at += n + 8;
  }
  return at;
}
}  // namespace

TEST(GadgetIcRefused, TruncatedFile) {
  SharedTempDir dir;
  std::vector<char> bytes = hand_written(six_type_ic());
  const std::size_t vel = block_offset(bytes, 2);
  write_file(dir.file("cut_in_vel"), std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(vel + 40)));
  expect_refused(dir.file("cut_in_vel"), 1, {"cut_in_vel", "truncated", "VEL block"});
  const std::size_t mass = block_offset(bytes, 4);
  write_file(dir.file("cut_before_mass"), std::vector<char>(bytes.begin(), bytes.begin() + static_cast<long>(mass)));
  expect_refused(dir.file("cut_before_mass"), 1, {"truncated", "MASS block missing", "MassTable is 0"});
  write_file(dir.file("cut_in_header"), std::vector<char>(bytes.begin(), bytes.begin() + 100));
  expect_refused(dir.file("cut_in_header"), 1, {"truncated", "header"});
}

TEST(GadgetIcRefused, RecordMarkerDisagreesWithHeader) {
  SharedTempDir dir;
  std::vector<char> bytes = hand_written(six_type_ic());
  const std::size_t pos = block_offset(bytes, 1);
  std::uint32_t n;
  std::memcpy(&n, bytes.data() + pos, 4);
  const std::uint32_t wrong = n - 12;
  std::memcpy(bytes.data() + pos, &wrong, 4);
  write_file(dir.file("bad_marker"), bytes);
  expect_refused(dir.file("bad_marker"), 1,
                 {"POS block: record says " + std::to_string(wrong) + " bytes, header implies " + std::to_string(n)});
}

TEST(GadgetIcRefused, TrailingMarkerCorrupt) {
  SharedTempDir dir;
  std::vector<char> bytes = hand_written(six_type_ic());
  const std::size_t id = block_offset(bytes, 3);
  const std::uint32_t wrong = 7;
  std::memcpy(bytes.data() + id - 4, &wrong, 4);  // the marker after VEL
  write_file(dir.file("bad_trailer"), bytes);
  expect_refused(dir.file("bad_trailer"), 1, {"VEL block", "after the data says 7", "corrupt"});
}

TEST(GadgetIcRefused, NonFinitePositionOrVelocity) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ic.particles[7].pos[1] = std::numeric_limits<double>::quiet_NaN();  // type 2, first of its type
  write_file(dir.file("nan_pos"), hand_written(ic));
  expect_refused(dir.file("nan_pos"), 1,
                 {"nan_pos", "POS block", "type 2 (disk) #0", "#7 in the file", "ID " + std::to_string(ic.particles[7].id),
                  "non-finite position"});
  ic = six_type_ic();
  ic.particles[2].vel[0] = std::numeric_limits<double>::infinity();
  write_file(dir.file("inf_vel"), hand_written(ic));
  expect_refused(dir.file("inf_vel"), 1, {"VEL block", "type 0 (gas) #2", "non-finite velocity"});
}

TEST(GadgetIcRefused, NonPositiveMass) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ic.particles[10].mass = 0;  // type 3, per-particle masses
  write_file(dir.file("zero_mass"), hand_written(ic));
  expect_refused(dir.file("zero_mass"), 1, {"MASS block", "type 3 (bulge) #1", "mass 0", "> 0"});
  ic = six_type_ic();
  ic.particles[10].mass = -1;
  ic.format = 2;
  write_file(dir.file("negative_mass"), hand_written(ic));
  expect_refused(dir.file("negative_mass"), 2, {"MASS block", "mass -1"});
  // MassTable entry 0 but no MASS block: the next block (U) does not fit.
  ic = six_type_ic();
  ic.skip_mass_block = true;
  write_file(dir.file("no_mass_block"), hand_written(ic));
  expect_refused(dir.file("no_mass_block"), 1, {"MASS block: record says", "MassTable is 0 for type(s) 0, 2, 3, 5"});
  ic.format = 2;
  write_file(dir.file("no_mass_block_f2"), hand_written(ic));
  expect_refused(dir.file("no_mass_block_f2"), 2, {"MASS block missing", "MassTable is 0"});
}

// The header is checked before any block: a subnormal MassTable entry (one flipped byte of
// a 0), a count a Gadget int cannot hold, a non-finite time; and a negative U by particle.
TEST(GadgetIcRefused, ImplausibleHeaderValuesAndNegativeU) {
  SharedTempDir dir;
  const std::vector<char> good = hand_written(six_type_ic());
  std::vector<char> bytes = good;
  bytes[4 + 24 + 6] ^= 0x01;  // MassTable[0] = 0 -> 2^-1026 = 1.39e-309
  write_file(dir.file("subnormal_mass"), bytes);
  expect_refused(dir.file("subnormal_mass"), 1, {"subnormal_mass: header: MassTable[0] (gas) is 1.39", "normal double"});
  bytes = good;
  bytes[4 + 4 * 2 + 3] ^= 0x80;  // the top byte of npart[2]
  write_file(dir.file("negative_count"), bytes);
  expect_refused(dir.file("negative_count"), 1, {"negative_count: header: NumPart_ThisFile[2] is 214748", "2^31 - 1"});
  bytes = good;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(bytes.data() + 4 + 72, &nan, 8);  // Time
  write_file(dir.file("nan_time"), bytes);
  expect_refused(dir.file("nan_time"), 1, {"nan_time: header: Time is nan"});
  HandIc ic = six_type_ic();
  ic.particles[1].u = -2.5;
  write_file(dir.file("negative_u"), hand_written(ic));
  expect_refused(dir.file("negative_u"), 1, {"negative_u: U block: particle type 0 (gas) #1", "negative internal energy -2.5"});
}

TEST(GadgetIcRefused, NumPartMismatch) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ic.npart_total_override[3] = 5;
  write_file(dir.file("total"), hand_written(ic));
  expect_refused(dir.file("total"), 1, {"NumPart_ThisFile[3]", "is 2", "NumPart_Total says 5"});
  // Two files whose NumPart_ThisFile do not add up to NumPart_Total.
  HandIc a = six_type_ic(), b = six_type_ic();
  for (int t = 0; t < 6; ++t) a.npart_total_override[t] = b.npart_total_override[t] = 2 * (t == 1 ? 3 : 0) + 1;
  a.num_files = b.num_files = 2;
  write_file(dir.file("set.0"), hand_written(a));
  write_file(dir.file("set.1"), hand_written(b));
  expect_refused(dir.file("set"), 1, {"summed over the 2 file(s)", "NumPart_Total says"});
}

TEST(GadgetIcRefused, MissingFileOfASet) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ParticleStore local;
  write_file(dir.file("ics"), hand_written(ic));
  io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  for (int format : {1, 3}) {
    io::write_snapshot(dir.file("set"), format, 3, local, meta_from(info), MPI_COMM_WORLD);
    MPI_Barrier(MPI_COMM_WORLD);
    const std::string gone = io::snapshot_file_name(dir.file("set"), format, 3, 1);
    if (comm_rank() == 0) fs::remove(gone);
    MPI_Barrier(MPI_COMM_WORLD);
    expect_refused(dir.file("set"), format, {gone, "missing file 1 of the 3-file set"});
  }
  expect_refused(dir.file("nothing_here"), 1, {"nothing_here", "cannot find"});
}

TEST(GadgetIcRefused, DuplicateIds) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ic.particles[12].id = ic.particles[1].id;  // a star with a gas particle's ID
  write_file(dir.file("dup"), hand_written(ic));
  expect_refused(dir.file("dup"), 1,
                 {"duplicate particle ID " + std::to_string(ic.particles[1].id), "type 0 (gas) #1", "type 4 (stars) #1"});
  // across the files of a set
  HandIc a = six_type_ic(), b = six_type_ic();
  for (auto& p : b.particles) p.id += 1000;
  b.particles.back().id = a.particles.front().id;
  for (int t = 0; t < 6; ++t) {
    std::int64_t n = 0;
    for (const auto& p : a.particles) n += p.type == t;
    a.npart_total_override[t] = b.npart_total_override[t] = 2 * n;
  }
  a.num_files = b.num_files = 2;
  write_file(dir.file("dupset.0"), hand_written(a));
  write_file(dir.file("dupset.1"), hand_written(b));
  expect_refused(dir.file("dupset"), 1, {"duplicate particle ID " + std::to_string(a.particles.front().id),
                                         "dupset.0: particle type 0", "dupset.1: particle type 5"});
}

TEST(GadgetIcRefused, WrongFormatIsNamed) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  write_file(dir.file("f1"), hand_written(ic));
  ic.format = 2;
  write_file(dir.file("f2"), hand_written(ic));
  expect_refused(dir.file("f2"), 1, {"looks like format 2"});
  expect_refused(dir.file("f1"), 2, {"looks like format 1"});
  expect_refused(dir.file("f1"), 3, {"not an HDF5 file"});
  ParticleStore local;
  const io::IcInfo info = io::read_initial_conditions(dir.file("f1"), 1, local, MPI_COMM_WORLD);
  io::write_snapshot(dir.file("h"), 3, 1, local, meta_from(info), MPI_COMM_WORLD);
  expect_refused(dir.file("h.hdf5"), 1, {"HDF5 file: use format 3"});
  expect_refused(dir.file("f1"), 5, {"not 1, 2 or 3"});
}

TEST(GadgetIcRefused, EntropyIcs) {
  SharedTempDir dir;
  HandIc ic = six_type_ic();
  ic.flag_entropy = 1;
  write_file(dir.file("entropy"), hand_written(ic));
  expect_refused(dir.file("entropy"), 1, {"Flag_Entropy_ICs = 1"});
}

namespace {
// Replaces dataset `name` of `group` in an HDF5 file by one of another shape or type.
void replace_dataset(const std::string& path, const char* group, const char* name, std::vector<hsize_t> dims,
                     hid_t type) {
  if (comm_rank() == 0) {
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t g = H5Gopen2(f, group, H5P_DEFAULT);
    H5Ldelete(g, name, H5P_DEFAULT);
    if (!dims.empty()) {
      const hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
      const hid_t d = H5Dcreate2(g, name, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      std::size_t n = 1;
      for (auto k : dims) n *= k;
      std::vector<double> zeros(n, 1.0);
      H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
      H5Dclose(d);
      H5Sclose(s);
    }
    H5Gclose(g);
    H5Fclose(f);
  }
  MPI_Barrier(MPI_COMM_WORLD);
}
}  // namespace

TEST(GadgetIcRefused, Hdf5DatasetsOfTheWrongShapeOrMissing) {
  SharedTempDir dir;
  ParticleStore local;
  write_file(dir.file("ics"), hand_written(six_type_ic()));
  const io::IcInfo info = io::read_initial_conditions(dir.file("ics"), 1, local, MPI_COMM_WORLD);
  auto fresh = [&](const std::string& name) {
    io::write_snapshot(dir.file(name), 3, 1, local, meta_from(info), MPI_COMM_WORLD);
    MPI_Barrier(MPI_COMM_WORLD);
    return dir.file(name + ".hdf5");
  };
  std::string f = fresh("shape");
  replace_dataset(f, "PartType0", "Coordinates", {4, 2}, H5T_IEEE_F32LE);
  expect_refused(f, 3, {"/PartType0/Coordinates", "wrong shape (4, 2), header implies (4, 3)"});
  f = fresh("length");
  replace_dataset(f, "PartType2", "Masses", {3}, H5T_IEEE_F32LE);
  expect_refused(f, 3, {"/PartType2/Masses", "wrong shape (3,), header implies (2,)"});
  f = fresh("nomass");
  replace_dataset(f, "PartType3", "Masses", {}, 0);
  expect_refused(f, 3, {"/PartType3/Masses missing", "mass <= 0", "MassTable entry 3 is 0"});
  f = fresh("ids");
  replace_dataset(f, "PartType5", "ParticleIDs", {1}, H5T_IEEE_F64LE);
  expect_refused(f, 3, {"/PartType5/ParticleIDs", "expected integer IDs"});
}

TEST(GadgetIcRefused, AmbiguousNames) {
  // A single file and a set under the same base: refuse rather than pick one silently.
  SharedTempDir dir;
  ParticleStore local;
  write_file(dir.file("snap"), hand_written(six_type_ic()));
  const io::IcInfo info = io::read_initial_conditions(dir.file("snap"), 1, local, MPI_COMM_WORLD);
  io::write_snapshot(dir.file("snap"), 1, 2, local, meta_from(info), MPI_COMM_WORLD);
  expect_refused(dir.file("snap"), 1, {"ambiguous", "snap.0"});
  // a format-1 file named like the HDF5 base does not hide base.hdf5
  io::write_snapshot(dir.file("snap"), 3, 1, local, meta_from(info), MPI_COMM_WORLD);
  ParticleStore h;
  EXPECT_EQ(io::read_initial_conditions(dir.file("snap"), 3, h, MPI_COMM_WORLD).total, info.total);
  EXPECT_EQ(io::read_initial_conditions(dir.file("snap.hdf5"), 3, h, MPI_COMM_WORLD).total, info.total);
}
