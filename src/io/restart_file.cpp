// See restart_file.hpp. Layout (native byte order; the endianness word refuses a file from a
// machine of the other order):
//   "GCTURBRS" | u32 format version | u32 0x01020304
//   records: u32 name length | name | u64 byte count | bytes
//   "GCTURBEN" | u64 bytes before this trailer | u64 FNV-1a of those bytes
#include "io/restart_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace gcturb::io {

namespace {

constexpr char kMagic[8] = {'G', 'C', 'T', 'U', 'R', 'B', 'R', 'S'};
constexpr char kTrailer[8] = {'G', 'C', 'T', 'U', 'R', 'B', 'E', 'N'};
constexpr std::uint32_t kEndianness = 0x01020304;
constexpr std::size_t kHeaderBytes = 16, kTrailerBytes = 24;

}  // namespace

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t hash) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    hash ^= p[i];
    hash *= 1099511628211ull;
  }
  return hash;
}

// ---------------------------------------------------------------- writer

RestartWriter::RestartWriter(const std::string& path) : file_(path) {
  out_ = std::fopen(file_.temp_path().c_str(), "wb");
  if (!out_) throw Error(file_.temp_path() + ": cannot write the restart file: " + std::strerror(errno));
  raw(kMagic, sizeof kMagic);
  raw(&kRestartFormatVersion, sizeof kRestartFormatVersion);
  raw(&kEndianness, sizeof kEndianness);
}

RestartWriter::~RestartWriter() {
  if (out_) std::fclose(out_);
}

void RestartWriter::raw(const void* data, std::size_t n) {
  if (n == 0) return;
  if (std::fwrite(data, 1, n, out_) != n)
    throw Error(file_.temp_path() + ": writing the restart file failed: " + std::strerror(errno));
  hash_ = fnv1a(data, n, hash_);
  length_ += n;
}

void RestartWriter::bytes(const std::string& name, const void* data, std::size_t n) {
  const auto name_length = static_cast<std::uint32_t>(name.size());
  const auto count = static_cast<std::uint64_t>(n);
  raw(&name_length, sizeof name_length);
  raw(name.data(), name.size());
  raw(&count, sizeof count);
  raw(data, n);
}

void RestartWriter::finish() {
  const std::uint64_t length = length_, hash = hash_;
  bool ok = std::fwrite(kTrailer, 1, sizeof kTrailer, out_) == sizeof kTrailer &&
            std::fwrite(&length, sizeof length, 1, out_) == 1 && std::fwrite(&hash, sizeof hash, 1, out_) == 1;
  const int err = errno;
  ok = std::fclose(out_) == 0 && ok;
  out_ = nullptr;
  if (!ok) throw Error(file_.temp_path() + ": writing the restart file failed: " + std::strerror(err));
}

// ---------------------------------------------------------------- reader

RestartReader::RestartReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) fail("no such file");
  std::ifstream in(path_, std::ios::binary);
  if (!in) fail(std::string("cannot open it: ") + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  data_.resize(size);
  if (size > 0 && !in.read(data_.data(), static_cast<std::streamsize>(size))) fail("cannot read it");
  if (size < kHeaderBytes || std::memcmp(data_.data(), kMagic, sizeof kMagic) != 0)
    fail("not a gcturb restart file (it does not begin with GCTURBRS)");
  std::uint32_t version = 0, endianness = 0;
  std::memcpy(&version, data_.data() + 8, 4);
  std::memcpy(&endianness, data_.data() + 12, 4);
  if (endianness != kEndianness) fail("written on a machine of the other byte order");
  if (version < kOldestRestartFormatVersion || version > kRestartFormatVersion)
    fail("restart format version " + std::to_string(version) + ", but this gcturb reads versions " +
         std::to_string(kOldestRestartFormatVersion) + " to " + std::to_string(kRestartFormatVersion) +
         " (restart from a snapshot instead: start flag 2)");
  version_ = version;
  std::uint64_t length = 0, hash = 0;
  if (size < kHeaderBytes + kTrailerBytes ||
      std::memcmp(data_.data() + size - kTrailerBytes, kTrailer, sizeof kTrailer) != 0)
    fail("truncated (" + std::to_string(size) + " bytes, and no end marker: the write did not complete)");
  std::memcpy(&length, data_.data() + size - 16, 8);
  std::memcpy(&hash, data_.data() + size - 8, 8);
  if (length != size - kTrailerBytes)
    fail("truncated or padded (" + std::to_string(size - kTrailerBytes) + " bytes of records, the end marker says " +
         std::to_string(length) + ")");
  if (fnv1a(data_.data(), length, kFnvOffset) != hash) fail("corrupt (its checksum does not match its contents)");
  pos_ = kHeaderBytes;
  end_ = length;
}

void RestartReader::fail(const std::string& what) const { throw Error("restart file " + path_ + ": " + what); }

std::string RestartReader::peek() const {
  if (pos_ + 4 > end_) return "";
  std::uint32_t n = 0;
  std::memcpy(&n, data_.data() + pos_, 4);
  if (pos_ + 4 + n > end_) return "";
  return std::string(data_.data() + pos_ + 4, n);
}

std::string_view RestartReader::bytes(const std::string& name) {
  const std::string found = peek();
  if (found != name)
    fail("record '" + name + "' expected, " + (found.empty() ? std::string("end of file") : "'" + found + "'") +
         " found (written by another version of gcturb?)");
  pos_ += 4 + name.size();
  std::uint64_t count = 0;
  if (pos_ + 8 > end_) fail("record '" + name + "' is cut off");
  std::memcpy(&count, data_.data() + pos_, 8);
  pos_ += 8;
  if (count > end_ - pos_) fail("record '" + name + "' is cut off");
  const std::string_view b(data_.data() + pos_, static_cast<std::size_t>(count));
  pos_ += static_cast<std::size_t>(count);
  return b;
}

void RestartReader::skip_to(const std::string& name) {
  for (std::string next = peek(); next != name && !next.empty(); next = peek()) bytes(next);
}

void RestartReader::copy_exact(const std::string& name, void* out, std::size_t n) {
  const std::string_view b = bytes(name);
  if (b.size() != n)
    fail("record '" + name + "' holds " + std::to_string(b.size()) + " bytes, " + std::to_string(n) + " expected");
  std::memcpy(out, b.data(), n);
}

}  // namespace gcturb::io
