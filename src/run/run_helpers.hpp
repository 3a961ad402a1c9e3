// What the files of Simulation (src/run/*.cpp) share: the wall-clock timers of cpu.txt and
// the number format of the log.
#pragma once

#include <mpi.h>

#include <sstream>
#include <string>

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

// Ten significant digits, as the log's numbers.
inline std::string fmt(double x) {
  std::ostringstream o;
  o.precision(10);
  o << x;
  return o.str();
}

}  // namespace gcturb::run_detail
