// The integer timeline of individual (hierarchical) time steps (Springel 2005 section 5;
// Gadget-2's Ti_Current and TIMEBASE): time is counted in ticks of MaxSizeTimestep / 2^kMaxBin
// from TimeBegin, and a particle in bin k takes steps of MaxSizeTimestep / 2^k, which begin
// and end on multiples of that step, so that every bin boundary is one of every larger bin's
// too. Particles synchronise at every multiple of MaxSizeTimestep, and the steps are cut so
// that they also all end on each output time and on TimeMax (sync points), which need not
// be on a bin boundary.
#pragma once

#include <cstdint>

namespace gcturb::integrate {

class Timeline {
 public:
  // Bins 0 .. kMaxBin: the smallest step is MaxSizeTimestep / 2^30 (1e-9 of it).
  static constexpr int kMaxBin = 30;
  using Ticks = std::int64_t;

  Timeline() = default;
  // Throws when TimeMax is more than 2^32 MaxSizeTimesteps after TimeBegin.
  Timeline(double time_begin, double time_max, double max_step);

  double tick() const { return tick_; }
  Ticks end() const { return end_; }                                   // TimeMax in ticks
  static constexpr Ticks bin_ticks(int bin) { return Ticks{1} << (kMaxBin - bin); }
  double time(Ticks ti) const { return time_begin_ + static_cast<double>(ti) * tick_; }
  // The first tick at or after time t (a time within 1e-9 of a tick is that tick).
  Ticks ticks_at_or_after(double t) const;

  // The bin whose step is the largest power-of-two fraction of MaxSizeTimestep not above dt:
  // 0 for dt >= MaxSizeTimestep, kMaxBin + 1 when even bin kMaxBin's step exceeds dt.
  int bin_for(double dt) const;
  // The bin a particle at tick ti (the end of its step in bin old_bin, so ti is a multiple
  // of that step) takes when its criteria ask for `wanted`: smaller steps at once; a larger
  // step only as far as ti is a boundary of it (Gadget-2's rule, so that bins stay aligned);
  // then smaller until the step does not pass the next sync point.
  static int allowed_bin(Ticks ti, int old_bin, int wanted, Ticks next_sync);

 private:
  double time_begin_ = 0, tick_ = 1;
  Ticks end_ = 0;
};

}  // namespace gcturb::integrate
