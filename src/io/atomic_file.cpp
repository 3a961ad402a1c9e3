// Temporary name + rename for snapshot files (docs/formats.md, "Temporary names").
#include "io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/error.hpp"

namespace gcturb::io {

std::string temporary_name(const std::string& final_path) {
  return final_path + ".tmp-" + std::to_string(static_cast<long>(::getpid()));
}

AtomicOutputFile::AtomicOutputFile(std::string final_path)
    : final_path_(std::move(final_path)), temp_path_(temporary_name(final_path_)) {}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_) std::remove(temp_path_.c_str());
}

namespace {
void fsync_path(const std::string& path, int flags, const std::string& what) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) throw Error(what + ": cannot open " + path + " to sync it: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (status != 0) throw Error(what + ": fsync of " + path + " failed: " + std::strerror(err));
}
}  // namespace

void AtomicOutputFile::commit() {
  fsync_path(temp_path_, O_RDONLY, final_path_);
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
    throw Error(final_path_ + ": cannot rename " + temp_path_ + " onto it: " + std::strerror(errno));
  committed_ = true;
  // The rename itself is durable once the directory is synced.
  std::filesystem::path dir = std::filesystem::path(final_path_).parent_path();
  if (dir.empty()) dir = ".";
  try {
    fsync_path(dir.string(), O_RDONLY | O_DIRECTORY, final_path_);
  } catch (const Error&) {
    // Some file systems refuse fsync on directories; the file is complete and in place.
  }
}

}  // namespace gcturb::io
