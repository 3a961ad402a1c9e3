// One file of a Gadget snapshot in memory, as the formats lay it out: the header, which
// optional blocks are there and how numbers are stored, and the particles type by type
// (header.npart[0] gas first, then types 1..5). The format readers and writers
// (gadget_binary.*, gadget_hdf5.*) translate between this and the bytes on disk; the
// collective layer (snapshot_read.cpp, snapshot_write.cpp) moves it between ranks.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "core/particles.hpp"
#include "io/snapshot.hpp"

namespace gcturb::io {

inline constexpr std::size_t kHeaderBytes = 256;  // sizeof(struct io_header) in Gadget-2

struct BlockLayout {
  bool double_precision = false;  // 8-byte floats (GADGET-3/4's OUTPUT_IN_DOUBLEPRECISION)
  bool long_ids = false;          // 8-byte IDs (Gadget's LONGIDS)
  bool density = false, smoothing_length = false;  // RHO, HSML (gas only)
  bool potential = false, acceleration = false;    // POT, ACCE (every particle)
};

struct GadgetFile {
  GadgetHeader header;
  BlockLayout layout;
  // Every field of every particle; mass is filled from the MassTable where the table has it.
  ParticleStore particles;
};

// One file being written from consecutive pieces of its particles, so that a writer never
// holds more of a file than a piece (the snapshot writer's BufferSize). The header and the
// layout are fixed when it is opened; pieces may come in any order and must cover the file.
class GadgetFileWriter {
 public:
  virtual ~GadgetFileWriter() = default;
  // The file's particles [first, first + piece.size()) in file order (type by type), with
  // their types set; the fields the layout writes are read.
  virtual void write(std::uint64_t first, const ParticleStore& piece) = 0;
  // Completes the file; throws gcturb::Error naming it on a write error.
  virtual void close() = 0;
};

// Counts the header implies.
std::uint64_t particles_in_file(const GadgetHeader& h);
std::uint64_t particles_with_mass_block(const GadgetHeader& h);  // types with MassTable 0
std::array<std::uint64_t, 6> total_counts(const GadgetHeader& h);  // NumPart_Total + HighWord
void set_total_counts(GadgetHeader& h, const std::array<std::uint64_t, 6>& total);

// The 256 bytes of the header record, little-endian, zero fill.
std::array<char, kHeaderBytes> encode_header(const GadgetHeader& h);
GadgetHeader decode_header(const char* bytes, bool swap_endian);

// "particle type 1 (halo) #3 of its type in the file (#10 in the file's blocks), ID 17"
std::string describe_particle(const GadgetHeader& h, int type, std::uint64_t index_in_type,
                              std::uint64_t id);
std::string describe_particle(const GadgetHeader& h, int type, std::uint64_t index_in_type);

// The checks a header passes as soon as it is read, before any block is: a particle count a
// Gadget int cannot hold (Gadget-2's io_header has int npart[6]: above 2^31 - 1 it was
// negative), and a MassTable entry, time or box size that is not finite, is negative, or is
// a nonzero subnormal double (a flipped byte in a format-1 header turns MassTable[0] = 0 into
// 1.4e-309, which would silently take the MASS block for the U block). Throws gcturb::Error
// naming `path`, the field and the value.
void check_header_values(const GadgetHeader& h, const std::string& path);

// Sets type and the MassTable masses, after the file's particle count has been allocated.
void assign_types_and_table_masses(GadgetFile& f);

// The checks every file passes on reading: finite position and velocity, finite positive
// mass, finite gas values. Throws gcturb::Error naming `path` and the particle.
void check_particle_values(const GadgetFile& f, const std::string& path);

}  // namespace gcturb::io
