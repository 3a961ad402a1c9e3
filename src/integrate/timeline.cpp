#include "integrate/timeline.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace gcturb::integrate {

Timeline::Timeline(double time_begin, double time_max, double max_step)
    : time_begin_(time_begin), tick_(max_step / static_cast<double>(bin_ticks(0))) {
  const double steps = (time_max - time_begin) / max_step;
  if (!(steps <= 4294967296.0))
    throw Error("individual time steps: TimeMax is " + std::to_string(steps) +
                " MaxSizeTimesteps after TimeBegin; the integer timeline holds at most 2^32");
  end_ = ticks_at_or_after(time_max);
}

Timeline::Ticks Timeline::ticks_at_or_after(double t) const {
  const double x = (t - time_begin_) / tick_;
  const double nearest = std::round(x);
  if (std::abs(x - nearest) <= 1e-9 * std::max(1.0, std::abs(nearest))) return static_cast<Ticks>(nearest);
  return static_cast<Ticks>(std::ceil(x));
}

int Timeline::bin_for(double dt) const {
  int bin = 0;
  // Relative slack of 1e-12: a criterion equal to a bin's step (up to round-off) takes it.
  while (bin <= kMaxBin && static_cast<double>(bin_ticks(bin)) * tick_ > dt * (1 + 1e-12)) ++bin;
  return bin;
}

int Timeline::allowed_bin(Ticks ti, int old_bin, int wanted, Ticks next_sync) {
  int bin = std::clamp(wanted, 0, kMaxBin);
  while (bin < old_bin && ti % bin_ticks(bin) != 0) ++bin;
  while (bin < kMaxBin && ti + bin_ticks(bin) > next_sync) ++bin;
  return bin;
}

}  // namespace gcturb::integrate
