// One run per OutputDir at a time: the lock file OutputDir/.gcturb.lock, held with an
// exclusive flock() for the run's lifetime. The kernel releases the lock when the process
// ends in any way, so a crashed or killed run never blocks the next one; a second run into
// the same OutputDir while the first is running is refused before it writes anything.
#pragma once

#include <string>

namespace gcturb::io {

class OutputDirLock {
 public:
  OutputDirLock() = default;
  // Locks `directory` (which must exist); throws gcturb::Error naming it and the process
  // that holds the lock when another one does.
  explicit OutputDirLock(const std::string& directory);
  ~OutputDirLock();
  OutputDirLock(const OutputDirLock&) = delete;
  OutputDirLock& operator=(const OutputDirLock&) = delete;
  OutputDirLock(OutputDirLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  OutputDirLock& operator=(OutputDirLock&& other) noexcept;

 private:
  int fd_ = -1;
};

}  // namespace gcturb::io
