// What the files of Simulation (src/run/*.cpp) share: the wall-clock timers of cpu.txt (beside
// each, the communication phase of its MPI calls: core/comm_phase.hpp) and
// the number format of the log and its messages.
#pragma once

#include <mpi.h>

#include <string>

#include "core/comm_phase.hpp"
#include "core/number_text.hpp"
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

// Ten significant digits, as the log's numbers; fewer where one message quotes many
// (core/number_text.hpp).
inline std::string fmt(double x, int digits = 10) { return number_text(x, digits); }
inline std::string fmt(const Vec3& v, int digits = 10) { return number_text(v, digits); }

}  // namespace gcturb::run_detail
