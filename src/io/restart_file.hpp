// The container of one restart file (docs/formats.md, "Restart files"): a magic word and a
// format version, then named records (name, byte count, bytes), then a trailer holding the
// payload length and a 64-bit FNV-1a checksum of everything before it. The reader checks
// the whole file before it hands out a single record, so a truncated, corrupt or foreign
// file is refused with a message naming it, never half-read.
//
// Modules with state (the turbulence driver, docs/formats.md "Restart files": RNG states,
// sign, cube assignment) write and read their own records through RestartWriter / RestartReader:
//   void save(io::RestartWriter&) const;   void load(io::RestartReader&);
// Records are read back in the order they were written, each by its name.
//
// A set of restart files (one per rank) and how it replaces the previous set as one, whatever
// crashes when: io/restart_set.hpp.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "io/atomic_file.hpp"

namespace gcturb::io {

// Bumped whenever the records a restart file holds change meaning or order. Version 3 adds
// the watchdog's records (watchdog.*) after the outflow's; version 4 the state of individual
// steps at TimeMax (state.log_step_end, state.last_step) and two particle fields, the du/dt
// rates; version 5 the force evaluations per bin (state.forces_per_bin); version 6 the work
// since the last timings.txt line (state.work); the reader takes
// files from kOldestRestartFormatVersion on, and RestartReader::version() says which it read.
inline constexpr std::uint32_t kRestartFormatVersion = 6;
inline constexpr std::uint32_t kOldestRestartFormatVersion = 2;

// FNV-1a, 64 bit, continued from `hash` (start with kFnvOffset).
inline constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t hash);

// Writes one restart file under its temporary name (AtomicOutputFile); file().commit() or
// commit_restart_set() (io/restart_set.hpp) puts it in place.
class RestartWriter {
 public:
  explicit RestartWriter(const std::string& path);
  ~RestartWriter();
  RestartWriter(const RestartWriter&) = delete;
  RestartWriter& operator=(const RestartWriter&) = delete;

  void bytes(const std::string& name, const void* data, std::size_t n);
  template <class T>
  void value(const std::string& name, const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(name, &v, sizeof v);
  }
  void text(const std::string& name, const std::string& s) { bytes(name, s.data(), s.size()); }
  template <class T>
  void array(const std::string& name, const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes(name, v.data(), v.size() * sizeof(T));
  }
  // Writes the trailer and closes the file; throws gcturb::Error on any write error.
  void finish();
  AtomicOutputFile& file() { return file_; }
  const std::string& path() const { return file_.final_path(); }

 private:
  void raw(const void* data, std::size_t n);
  AtomicOutputFile file_;
  std::FILE* out_ = nullptr;
  std::uint64_t hash_ = kFnvOffset, length_ = 0;
};

// Reads and checks one restart file (magic, version, length, checksum) in the constructor;
// then hands out its records in order. Every error names the file.
class RestartReader {
 public:
  explicit RestartReader(const std::string& path);

  // The next record, which must be called `name`; its bytes.
  std::string_view bytes(const std::string& name);
  template <class T>
  void value(const std::string& name, T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    copy_exact(name, &v, sizeof v);
  }
  std::string text(const std::string& name) { return std::string(bytes(name)); }
  template <class T>
  void array(const std::string& name, std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::string_view b = bytes(name);
    if (b.size() % sizeof(T) != 0) fail("record '" + name + "' holds " + std::to_string(b.size()) +
                                        " bytes, not a whole number of " + std::to_string(sizeof(T)) + "-byte values");
    v.resize(b.size() / sizeof(T));
    if (!b.empty()) std::memcpy(v.data(), b.data(), b.size());
  }
  // The next record's name ("" at the end), without consuming it.
  std::string peek() const;
  // Passes over records until the next one is `name` (a reader that does not need them).
  void skip_to(const std::string& name);
  const std::string& path() const { return path_; }
  std::uint32_t version() const { return version_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  void copy_exact(const std::string& name, void* out, std::size_t n);
  std::string path_;
  std::vector<char> data_;
  std::size_t pos_ = 0, end_ = 0;
  std::uint32_t version_ = 0;
};

}  // namespace gcturb::io
