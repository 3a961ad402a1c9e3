// When the turbulence is injected: every N_t steps (thesis §2.3: N_t = 2 in the CMZ), or
// every dt of simulated time (thesis Table 4.1: 100 yr, 500 yr, 1e5 yr), on integers only so
// the cadence never slips. The thesis code compared an accumulated floating-point time
// against TimeBetStatistics, skipped an injection at step 19, and injected at once when a
// run began at TimeBegin > 0 (turbulence/README.md, "Cadence").
//
// - Step mode: injections at steps start + N_t, start + 2 N_t, ... of the integer step count.
// - Time mode: injections at ticks start + T, start + 2 T, ... of the engine's integer time
//   line (T = the interval in ticks, ticks_for_interval()). An injection happens at the first
//   synchronisation point at or after its scheduled tick; the next is scheduled from the
//   schedule, not from when it happened, so late sync points never shift later injections.
//   If a sync point lies past several scheduled ticks, one injection is made and the others
//   are counted as missed (the caller warns: the step is longer than the interval).
// Nothing is injected at the start of a run. The state (three integers) is all a restart
// needs; the sign and the random-stream counter of an injection are functions of the
// injection index (sign +1 for even indices, -1 for odd), so they restart with it.
#pragma once

#include <cstdint>

namespace gcturb::turbulence {

struct CadenceParams {
  long every_steps = 2;           // N_t; 0: time mode
  std::int64_t every_ticks = 0;   // the interval in ticks, time mode only
  void check() const;             // exactly one of the two is positive
};

struct CadenceState {
  std::uint64_t injections_done = 0;  // also the index of the next injection
  long next_step = 0;
  std::int64_t next_tick = 0;
  friend bool operator==(const CadenceState&, const CadenceState&) = default;
};

class InjectionCadence {
 public:
  // A run that begins at (start_step, start_tick): the first injection is one interval later.
  InjectionCadence(const CadenceParams& p, long start_step = 0, std::int64_t start_tick = 0);

  bool due(long step, std::int64_t tick) const {
    return p_.every_steps > 0 ? step >= state_.next_step : tick >= state_.next_tick;
  }
  // Record the injection made at (step, tick); returns how many scheduled injections were
  // passed without one (0 normally).
  std::uint64_t record(long step, std::int64_t tick);

  std::uint64_t next_injection() const { return state_.injections_done; }
  static int sign_of(std::uint64_t injection) { return injection % 2 == 0 ? +1 : -1; }

  const CadenceState& state() const { return state_; }
  void restore(const CadenceState& s) { state_ = s; }
  const CadenceParams& params() const { return p_; }

 private:
  CadenceParams p_;
  CadenceState state_;
};

// The interval dt in ticks of duration tick_duration, rounded to the nearest tick; throws
// gcturb::Error if that is less than one tick. The rounding changes dt by at most half a tick.
std::int64_t ticks_for_interval(double interval, double tick_duration);

}  // namespace gcturb::turbulence
