// The ticks the sources count their times in (the turbulence injections' cadence,
// turbulence/injection_cadence.hpp): tick = round((time - TimeBegin + slack) / tick_duration).
// The integrator owns the run's clock (src/run/integrator.hpp) and gives the driver the tick
// of each step end; the driver converts its interval to ticks with the same clock.
// - Individual steps: the integer timeline's tick (timeline.hpp), whose ticks the time loop
//   stops at to inject.
// - A fixed step: one tick per step, so that "every dt" is a whole number of steps and never
//   slips by a rounding.
// - Adaptive global steps: 2^-20 of the injection interval, so that injection k is due at
//   exactly k 2^20 ticks (a tick rounded from the run's length would put it up to k/2 ticks
//   off), with a slack of 1e-9 of the interval, which keeps a step end that an accumulated sum
//   of adaptive steps puts an ulp before an injection time from missing it by one tick (and
//   every later injection then by one step, as measured on a driven cloud).
#pragma once

#include <cstdint>

#include "integrate/timestep.hpp"

namespace gcturb::integrate {

struct SourceClock {
  double begin = 0;
  double tick_duration = 1;
  double slack = 0;

  std::int64_t tick(double time) const;
  // The clock of a run with these steps whose injections come every `injection_interval`
  // (code time; 0 when they count steps, TurbStepsBetweenInjections).
  static SourceClock for_run(const Timestep& steps, double injection_interval);
};

}  // namespace gcturb::integrate
