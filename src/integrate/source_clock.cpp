// The sources' clock (source_clock.hpp).
#include "integrate/source_clock.hpp"

#include <cmath>

#include "integrate/timeline.hpp"

namespace gcturb::integrate {

std::int64_t SourceClock::tick(double time) const {
  return static_cast<std::int64_t>(std::llround((time - begin + slack) / tick_duration));
}

SourceClock SourceClock::for_run(const Timestep& steps, double injection_interval) {
  SourceClock clock;
  clock.begin = steps.time_begin();
  if (steps.individual()) {
    clock.tick_duration = Timeline(steps.time_begin(), steps.time_max(), steps.max_step()).tick();
  } else {
    const double interval = injection_interval > 0 ? injection_interval : 1.0;
    clock.tick_duration = steps.fixed() ? steps.fixed_step() : std::ldexp(interval, -20);
    clock.slack = 1e-9 * injection_interval;
  }
  return clock;
}

}  // namespace gcturb::integrate
