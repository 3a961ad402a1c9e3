// What the files of Simulation (src/run/*.cpp) share: the wall-clock timers of cpu.txt and
// the number format of the log and its messages.
#pragma once

#include <mpi.h>

#include <sstream>
#include <string>

#include "core/vec3.hpp"

namespace gcturb::run_detail {

// Wall-clock accumulation into one of the StepTimers fields.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& sink) : sink_(sink), start_(MPI_Wtime()) {}
  ~ScopedTimer() { sink_ += MPI_Wtime() - start_; }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& sink_;
  double start_;
};

// Ten significant digits, as the log's numbers; fewer where one message quotes many.
inline std::string fmt(double x, int digits = 10) {
  std::ostringstream o;
  o.precision(digits);
  o << x;
  return o.str();
}

inline std::string fmt(const Vec3& v, int digits = 10) {
  std::ostringstream o;
  o.precision(digits);
  o << '(' << v.x << ", " << v.y << ", " << v.z << ')';
  return o.str();
}

}  // namespace gcturb::run_detail
