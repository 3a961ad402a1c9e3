// Gadget format 1 / 2 files (Gadget-2 io.c write_file, read_ic.c read_file).
#include "io/gadget_binary.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "core/error.hpp"

namespace gcturb::io {

namespace {

constexpr std::uint32_t kLabelRecordBytes = 8;  // 4 characters + the next block's size

std::uint32_t byte_swapped(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

void swap_elements(std::vector<char>& bytes, std::size_t element_size) {
  for (std::size_t i = 0; i + element_size <= bytes.size(); i += element_size)
    for (std::size_t k = 0; k < element_size / 2; ++k)
      std::swap(bytes[i + k], bytes[i + element_size - 1 - k]);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// The file as a sequence of Fortran records, with every length checked before anything is
// allocated or read.
class RecordReader {
 public:
  RecordReader(const std::string& path, int format) : path_(path) {
    file_.reset(std::fopen(path.c_str(), "rb"));
    if (!file_) throw Error(path + ": cannot open for reading: " + std::strerror(errno));
    std::fseek(file_.get(), 0, SEEK_END);
    size_ = static_cast<std::uint64_t>(std::ftell(file_.get()));
    std::fseek(file_.get(), 0, SEEK_SET);
    char first[8] = {};
    const std::size_t got = std::fread(first, 1, 8, file_.get());
    std::fseek(file_.get(), 0, SEEK_SET);
    if (got < 4) throw Error(path + ": header: truncated file (" + std::to_string(size_) + " bytes)");
    std::uint32_t marker;
    std::memcpy(&marker, first, 4);
    const std::uint32_t expected = format == 2 ? kLabelRecordBytes : kHeaderBytes;
    if (marker == expected) return;
    if (marker == byte_swapped(expected)) {
      swap_ = true;
      return;
    }
    std::string hint;
    if (std::memcmp(first, "\x89HDF\r\n\x1a\n", 8) == 0)
      hint = " (this is an HDF5 file: use format 3)";
    else if (format == 1 && marker == kLabelRecordBytes && got == 8 && std::memcmp(first + 4, "HEAD", 4) == 0)
      hint = " (this looks like format 2: block labels)";
    else if (format == 2 && marker == kHeaderBytes)
      hint = " (this looks like format 1: no block labels)";
    throw Error(path + ": header: first record marker says " + std::to_string(marker) +
                " bytes, a format-" + std::to_string(format) + " file starts with " +
                std::to_string(expected) + hint);
  }

  bool at_end() const { return pos_ >= size_; }
  std::uint64_t position() const { return pos_; }
  std::uint64_t size() const { return size_; }

  std::optional<std::uint32_t> peek_marker() {
    if (size_ - pos_ < 4) return std::nullopt;
    std::uint32_t m = read_u32();
    std::fseek(file_.get(), static_cast<long>(pos_ -= 4), SEEK_SET);
    return m;
  }

  // One record whose length must be one of `allowed` (0 entries: any). `implied` describes
  // what the header implies, for the message.
  std::vector<char> read_record(const std::string& block, const std::vector<std::uint64_t>& allowed,
                                const std::string& implied) {
    const std::uint32_t leading = leading_marker(block, implied);
    bool ok = allowed.empty();
    for (auto a : allowed) ok = ok || a == leading;
    if (!ok) throw Error(path_ + ": " + block + " block: record says " + std::to_string(leading) +
                         " bytes, header implies " + implied);
    std::vector<char> bytes(leading);
    if (leading > 0 && std::fread(bytes.data(), 1, leading, file_.get()) != leading)
      throw Error(path_ + ": " + block + " block: read error: " + std::strerror(errno));
    pos_ += leading;
    trailing_marker(block, leading);
    return bytes;
  }

  void skip_record(const std::string& block) {
    const std::uint32_t leading = leading_marker(block, "any length");
    std::fseek(file_.get(), static_cast<long>(pos_ += leading), SEEK_SET);
    trailing_marker(block, leading);
  }

  // Format 2: the label record before a block; returns its 4 characters.
  std::string read_label() {
    auto bytes = read_record("label", {kLabelRecordBytes}, "8 (a format-2 block label)");
    return std::string(bytes.data(), 4);
  }

  bool swap() const { return swap_; }
  const std::string& path() const { return path_; }

 private:
  std::uint32_t read_u32() {
    std::uint32_t v;
    if (std::fread(&v, 4, 1, file_.get()) != 1)
      throw Error(path_ + ": read error at byte " + std::to_string(pos_));
    pos_ += 4;
    return swap_ ? byte_swapped(v) : v;
  }
  std::uint32_t leading_marker(const std::string& block, const std::string& implied) {
    if (size_ - pos_ < 4)
      throw Error(path_ + ": truncated file: " + block + " block missing (the file ends at byte " +
                  std::to_string(size_) + "; header implies " + implied + ")");
    const std::uint32_t m = read_u32();
    if (size_ - pos_ < std::uint64_t{m} + 4)
      throw Error(path_ + ": truncated file: " + block + " block: record says " + std::to_string(m) +
                  " bytes but the file ends " + std::to_string(size_ - pos_) + " bytes later");
    return m;
  }
  void trailing_marker(const std::string& block, std::uint32_t leading) {
    const std::uint32_t trailing = read_u32();
    if (trailing != leading)
      throw Error(path_ + ": " + block + " block: record marker after the data says " +
                  std::to_string(trailing) + " bytes, the one before said " + std::to_string(leading) +
                  " (corrupt file)");
  }

  std::string path_;
  FilePtr file_;
  std::uint64_t size_ = 0, pos_ = 0;
  bool swap_ = false;
};

// What a block holds and for whom (Gadget-2 io.c get_particles_in_block).
enum class Block { Pos, Vel, Id, Mass, U, Rho, Hsml, Pot, Acce };
struct BlockSpec {
  Block block;
  const char* name;   // for messages
  const char* label;  // format-2 label
  int components;
};
constexpr BlockSpec kBlocks[] = {
    {Block::Pos, "POS", "POS ", 3},  {Block::Vel, "VEL", "VEL ", 3}, {Block::Id, "ID", "ID  ", 1},
    {Block::Mass, "MASS", "MASS", 1}, {Block::U, "U", "U   ", 1},     {Block::Rho, "RHO", "RHO ", 1},
    {Block::Hsml, "HSML", "HSML", 1}, {Block::Pot, "POT", "POT ", 1}, {Block::Acce, "ACCE", "ACCE", 3},
};

std::uint64_t particles_in_block(Block b, const GadgetHeader& h) {
  switch (b) {
    case Block::Mass: return particles_with_mass_block(h);
    case Block::U: case Block::Rho: case Block::Hsml: return h.npart[kGasType];
    default: return particles_in_file(h);
  }
}

std::string implied_sizes(const BlockSpec& s, std::uint64_t n) {
  const std::uint64_t values = n * static_cast<std::uint64_t>(s.components);
  return std::to_string(4 * values) + " (4-byte values) or " + std::to_string(8 * values) +
         " (8-byte values) for " + std::to_string(n) + " particles";
}

std::string mass_block_hint(const GadgetHeader& h) {
  std::string types;
  for (int t = 0; t < kNumTypes; ++t)
    if (h.mass[t] == 0 && h.npart[t] > 0) {
      if (!types.empty()) types += ", ";
      types += std::to_string(t);
    }
  return " (MassTable is 0 for type(s) " + types + ", so their masses must be in the MASS block)";
}

// The particles are allocated once the first block's record has been found to match the
// header, so a corrupt particle count cannot ask for an absurd amount of memory.
void allocate_particles(GadgetFile& f) {
  const std::uint64_t n = particles_in_file(f.header);
  if (f.particles.size() == n) return;
  f.particles.resize(n);
  assign_types_and_table_masses(f);
}

// Reads one block's record into the file's particles.
void read_block(RecordReader& in, const BlockSpec& s, GadgetFile& f) {
  const std::uint64_t n = particles_in_block(s.block, f.header);
  const std::uint64_t values = n * static_cast<std::uint64_t>(s.components);
  std::string implied = implied_sizes(s, n);
  if (s.block == Block::Mass) implied += mass_block_hint(f.header);
  std::vector<char> bytes;
  try {
    bytes = in.read_record(s.name, {4 * values, 8 * values}, implied);
  } catch (const Error& e) {
    if (s.block == Block::Mass && std::strstr(e.what(), "mass") == nullptr)
      throw Error(std::string(e.what()) + mass_block_hint(f.header));
    throw;
  }
  const std::size_t width = bytes.size() / values;
  if (in.swap()) swap_elements(bytes, width);
  allocate_particles(f);
  ParticleStore& p = f.particles;
  if (s.block == Block::Id) {
    f.layout.long_ids = width == 8;
    for (std::uint64_t i = 0; i < n; ++i) {
      if (width == 8) {
        std::memcpy(&p.id[i], bytes.data() + 8 * i, 8);
      } else {
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + 4 * i, 4);
        p.id[i] = v;
      }
    }
    return;
  }
  if (s.block == Block::Pos) f.layout.double_precision = width == 8;
  auto value = [&](std::uint64_t k) {
    if (width == 8) {
      double d;
      std::memcpy(&d, bytes.data() + 8 * k, 8);
      return d;
    }
    float v;
    std::memcpy(&v, bytes.data() + 4 * k, 4);
    return static_cast<double>(v);
  };
  auto vec = [&](std::uint64_t i) { return Vec3{value(3 * i), value(3 * i + 1), value(3 * i + 2)}; };
  switch (s.block) {
    case Block::Pos: for (std::uint64_t i = 0; i < n; ++i) p.position[i] = vec(i); break;
    case Block::Vel: for (std::uint64_t i = 0; i < n; ++i) p.velocity[i] = vec(i); break;
    case Block::Acce:
      for (std::uint64_t i = 0; i < n; ++i) p.gravity_acceleration[i] = vec(i);
      f.layout.acceleration = true;
      break;
    case Block::Pot:
      for (std::uint64_t i = 0; i < n; ++i) p.potential[i] = value(i);
      f.layout.potential = true;
      break;
    case Block::U: for (std::uint64_t i = 0; i < n; ++i) p.internal_energy[i] = value(i); break;
    case Block::Rho:
      for (std::uint64_t i = 0; i < n; ++i) p.density[i] = value(i);
      f.layout.density = true;
      break;
    case Block::Hsml:
      for (std::uint64_t i = 0; i < n; ++i) p.smoothing_length[i] = value(i);
      f.layout.smoothing_length = true;
      break;
    case Block::Mass: {
      std::uint64_t k = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        if (f.header.mass[p.type[i]] == 0) p.mass[i] = value(k++);
      break;
    }
    case Block::Id: break;
  }
}

GadgetHeader read_header_record(RecordReader& in, int format) {
  if (format == 2) {
    const std::string label = in.read_label();
    if (label != "HEAD")
      throw Error(in.path() + ": header: format-2 label is '" + label + "', expected 'HEAD'");
  }
  auto bytes = in.read_record("header", {kHeaderBytes}, "256 (Gadget's io_header)");
  GadgetHeader h = decode_header(bytes.data(), in.swap());
  check_header_values(h, in.path());
  return h;
}

const BlockSpec& spec(Block b) { return kBlocks[static_cast<int>(b)]; }

}  // namespace

GadgetHeader read_gadget_binary_header(const std::string& path, int format) {
  RecordReader in(path, format);
  return read_header_record(in, format);
}

GadgetFile read_gadget_binary(const std::string& path, int format) {
  RecordReader in(path, format);
  GadgetFile f;
  f.header = read_header_record(in, format);
  const std::uint64_t n_all = particles_in_file(f.header);
  const std::uint64_t n_gas = f.header.npart[kGasType];

  if (format == 1) {
    // Blocks in Gadget-2's order; absent when they would hold no particle.
    for (Block b : {Block::Pos, Block::Vel, Block::Id, Block::Mass, Block::U})
      if (particles_in_block(b, f.header) > 0) read_block(in, spec(b), f);
    // RHO and HSML follow U in snapshots; ICs may end after U.
    if (n_gas > 0 && !in.at_end()) read_block(in, spec(Block::Rho), f);
    // Gadget writes RHO and HSML together. One record of the gas's size after U and then
    // the end is what a gas MassTable entry that should be 0 gives: the MASS block was read
    // as U and U as RHO. The sizes cannot tell them apart, so the file is refused.
    if (n_gas > 0 && f.layout.density && in.at_end() && f.header.mass[kGasType] != 0)
      throw Error(path + ": RHO block without HSML after U, and MassTable[0] = " + std::to_string(f.header.mass[kGasType]) +
                  " says the gas has no MASS block: with labels missing these records cannot be told apart (a "
                  "damaged MassTable[0] makes the MASS block read as U); refused");
    if (n_gas > 0 && !in.at_end()) read_block(in, spec(Block::Hsml), f);
    // POT then ACCE (OUTPUTPOTENTIAL, OUTPUTACCELERATION), told apart by length; anything
    // after them (Gadget-2's ENDT, TSTP) is not needed and is not read.
    auto next_is = [&](int components) {
      auto m = in.peek_marker();
      const std::uint64_t values = n_all * static_cast<std::uint64_t>(components);
      return m && (*m == 4 * values || *m == 8 * values);
    };
    if (n_all > 0 && next_is(1)) read_block(in, spec(Block::Pot), f);
    if (n_all > 0 && next_is(3)) read_block(in, spec(Block::Acce), f);
  } else {
    // Format 2: blocks found by label, in any order; unknown labels are skipped.
    std::map<std::string, bool> seen;
    while (!in.at_end()) {
      const std::string label = in.read_label();
      const BlockSpec* s = nullptr;
      for (const auto& k : kBlocks)
        if (label == k.label) s = &k;
      if (s == nullptr || particles_in_block(s->block, f.header) == 0) {
        in.skip_record("'" + label + "'");
        continue;
      }
      if (seen[label]) throw Error(path + ": " + s->name + " block appears twice");
      seen[label] = true;
      read_block(in, *s, f);
    }
    for (Block b : {Block::Pos, Block::Vel, Block::Id, Block::Mass, Block::U}) {
      const BlockSpec& s = spec(b);
      if (particles_in_block(b, f.header) > 0 && !seen[s.label])
        throw Error(path + ": " + s.name + " block missing (header implies " +
                    implied_sizes(s, particles_in_block(b, f.header)) + ")" +
                    (b == Block::Mass ? mass_block_hint(f.header) : std::string()));
    }
  }
  allocate_particles(f);
  if (n_gas == 0) f.layout.density = f.layout.smoothing_length = false;
  check_particle_values(f, path);
  return f;
}

namespace {

// One block of a file being written and where its data start. It holds the particles of
// particles_in_block in file order (MASS: those whose type has no MassTable entry, contiguous
// in the block all the same, since types are).
struct BlockPlace {
  const BlockSpec* spec;
  std::uint64_t offset;
};

// Gadget format 1 / 2 from pieces: the header and every block's record markers are written
// when the file is opened, at offsets the header fixes; each piece then writes its values
// into the blocks' data where they belong.
class BinaryFileWriter final : public GadgetFileWriter {
 public:
  BinaryFileWriter(const std::string& path, int format, const GadgetHeader& header, const BlockLayout& layout)
      : path_(path), header_(header), layout_(layout) {
    file_.reset(std::fopen(path.c_str(), "wb"));
    if (!file_) throw Error(path + ": cannot open for writing: " + std::strerror(errno));
    std::uint64_t at = 0;
    const auto record = [&](const char* label, std::uint64_t bytes, const void* data) {
      if (bytes > 0xffffffffu)
        throw Error(path_ + ": " + label + " block of " + std::to_string(bytes) +
                    " bytes does not fit a 4-byte record marker; write more files (NumFilesPerSnapshot)");
      const auto n = static_cast<std::uint32_t>(bytes);
      if (format == 2) {
        char l[kLabelRecordBytes] = {' ', ' ', ' ', ' '};
        std::memcpy(l, label, std::min<std::size_t>(4, std::strlen(label)));
        const std::uint32_t next = n + 8;  // Gadget-2: the data record with its markers
        std::memcpy(l + 4, &next, 4);
        put_at(at, &kLabelRecordBytes, 4);
        put_at(at + 4, l, kLabelRecordBytes);
        put_at(at + 4 + kLabelRecordBytes, &kLabelRecordBytes, 4);
        at += 8 + kLabelRecordBytes;
      }
      put_at(at, &n, 4);
      const std::uint64_t data_at = at + 4;
      if (data != nullptr) put_at(data_at, data, bytes);
      put_at(data_at + bytes, &n, 4);
      at = data_at + bytes + 4;
      return data_at;
    };
    const auto encoded = encode_header(header);
    record("HEAD", encoded.size(), encoded.data());
    for (const BlockSpec& b : kBlocks) {
      const bool present = (b.block != Block::Rho || layout.density) && (b.block != Block::Hsml || layout.smoothing_length) &&
                           (b.block != Block::Pot || layout.potential) && (b.block != Block::Acce || layout.acceleration);
      const std::uint64_t values = particles_in_block(b.block, header);
      if (!present || values == 0) continue;  // Gadget-2 writes no empty block
      blocks_.push_back({&b, record(b.label, values * static_cast<std::uint64_t>(b.components) * value_bytes(b.block),
                                    nullptr)});
    }
  }

  void write(std::uint64_t first, const ParticleStore& p) override {
    const std::size_t n = p.size();
    std::uint64_t mass_first = 0;  // MASS values before the piece
    std::uint64_t type_begin = 0;
    for (int t = 0; t < kNumTypes; type_begin += header_.npart[t], ++t)
      if (header_.mass[t] == 0)
        mass_first += std::min<std::uint64_t>(header_.npart[t], first > type_begin ? first - type_begin : 0);
    const std::uint64_t n_gas = header_.npart[kGasType];
    const std::size_t gas_in_piece = first >= n_gas ? 0 : static_cast<std::size_t>(std::min<std::uint64_t>(n, n_gas - first));
    for (const BlockPlace& place : blocks_) {
      const Block b = place.spec->block;
      bytes_.clear();
      const auto gas = [&](const std::vector<double>& v) {
        for (std::size_t i = 0; i < gas_in_piece; ++i) add(v[i]);
      };
      switch (b) {
        case Block::Pos: for (const auto& x : p.position) add(x); break;
        case Block::Vel: for (const auto& v : p.velocity) add(v); break;
        case Block::Id: for (auto id : p.id) add_id(id); break;
        case Block::Mass:
          for (std::size_t i = 0; i < n; ++i)
            if (header_.mass[p.type[i]] == 0) add(p.mass[i]);
          break;
        case Block::U: gas(p.internal_energy); break;
        case Block::Rho: gas(p.density); break;
        case Block::Hsml: gas(p.smoothing_length); break;
        case Block::Pot: for (double v : p.potential) add(v); break;
        case Block::Acce: for (const auto& a : p.gravity_acceleration) add(a); break;
      }
      if (bytes_.empty()) continue;
      const std::uint64_t index = b == Block::Mass ? mass_first : first;  // the piece's first value in the block
      put_at(place.offset + index * static_cast<std::uint64_t>(place.spec->components) * value_bytes(b), bytes_.data(),
             bytes_.size());
    }
  }

  void close() override {
    std::FILE* f = file_.release();
    const bool bad = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || bad) throw Error(path_ + ": write error: " + std::strerror(errno));
  }

 private:
  std::uint64_t value_bytes(Block b) const {
    return b == Block::Id ? (layout_.long_ids ? 8 : 4) : (layout_.double_precision ? 8 : 4);
  }
  void put_at(std::uint64_t offset, const void* p, std::size_t n) {
    if (n == 0) return;
    if (fseeko(file_.get(), static_cast<off_t>(offset), SEEK_SET) != 0 || std::fwrite(p, 1, n, file_.get()) != n)
      throw Error(path_ + ": write error: " + std::strerror(errno));
  }
  void add(double v) {
    const std::size_t at = bytes_.size();
    if (layout_.double_precision) {
      bytes_.resize(at + 8);
      std::memcpy(bytes_.data() + at, &v, 8);
    } else {
      const auto f = static_cast<float>(v);
      bytes_.resize(at + 4);
      std::memcpy(bytes_.data() + at, &f, 4);
    }
  }
  void add(const Vec3& v) { add(v.x); add(v.y); add(v.z); }
  void add_id(std::uint64_t id) {
    const std::size_t at = bytes_.size();
    if (layout_.long_ids) {
      bytes_.resize(at + 8);
      std::memcpy(bytes_.data() + at, &id, 8);
    } else {
      const auto v = static_cast<std::uint32_t>(id);
      bytes_.resize(at + 4);
      std::memcpy(bytes_.data() + at, &v, 4);
    }
  }

  std::string path_;
  GadgetHeader header_;
  BlockLayout layout_;
  FilePtr file_;
  std::vector<BlockPlace> blocks_;
  std::vector<char> bytes_;  // one block's values of a piece
};

}  // namespace

std::unique_ptr<GadgetFileWriter> open_gadget_binary(const std::string& path, int format, const GadgetHeader& header,
                                                     const BlockLayout& layout) {
  return std::make_unique<BinaryFileWriter>(path, format, header, layout);
}

void write_gadget_binary(const std::string& path, int format, const GadgetFile& f) {
  auto out = open_gadget_binary(path, format, f.header, f.layout);
  out->write(0, f.particles);
  out->close();
}

}  // namespace gcturb::io
