// OutputDirLock (output_lock.hpp): flock() on OutputDir/.gcturb.lock.
#include "io/output_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "core/error.hpp"

namespace gcturb::io {

OutputDirLock::OutputDirLock(const std::string& directory) {
  const std::string path = directory + "/.gcturb.lock";
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path + ": cannot open the lock file of OutputDir: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    char holder[32] = {};
    const ssize_t got = ::pread(fd_, holder, sizeof holder - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (error == EWOULDBLOCK)
      throw Error(directory + ": OutputDir is in use by another gcturb run" +
                  (got > 0 ? " (process " + std::string(holder, static_cast<std::size_t>(got)) + ")" : std::string()) +
                  ", which holds " + path + "; wait for it to end or choose another OutputDir");
    throw Error(path + ": cannot lock the lock file of OutputDir: " + std::strerror(error));
  }
  // The holder's process id, for the message of a refused second run.
  const std::string pid = std::to_string(::getpid());
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw Error(path + ": cannot write the lock file of OutputDir: " + std::strerror(error));
  }
}

OutputDirLock::~OutputDirLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

OutputDirLock& OutputDirLock::operator=(OutputDirLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

}  // namespace gcturb::io
