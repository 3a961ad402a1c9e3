// The phase of a step that the MPI calls which follow belong to, told to a profiling
// library through MPI_Pcontrol (the MPI standard's hook for that purpose: without such a
// library it does nothing). bench/comm/comm_count.c counts the bytes and messages each rank
// sends and receives per phase; docs/architecture.md, "Communication per step", uses them.
#pragma once

#include <mpi.h>

namespace gcturb {

enum class CommPhase : int { other = 0, domain, halo, tree, pm, sources, output };
// The levels passed: kCommPhaseLevel + phase, and kCommStepEnd after each step's end
// (levels 0-2 keep the standard's meaning of off / on / full for other tools).
inline constexpr int kCommPhaseLevel = 1000, kCommStepEnd = 999;

// The phase from construction to destruction; the enclosing one again after (phases nest:
// the PM mesh inside the gravity step).
class CommPhaseScope {
 public:
  explicit CommPhaseScope(CommPhase phase) : previous_(current_) { set(phase); }
  ~CommPhaseScope() { set(previous_); }
  CommPhaseScope(const CommPhaseScope&) = delete;
  CommPhaseScope& operator=(const CommPhaseScope&) = delete;

  static void step_end() { MPI_Pcontrol(kCommStepEnd); }

 private:
  static void set(CommPhase phase) {
    current_ = phase;
    MPI_Pcontrol(kCommPhaseLevel + static_cast<int>(phase));
  }
  static inline CommPhase current_ = CommPhase::other;
  CommPhase previous_;
};

}  // namespace gcturb
