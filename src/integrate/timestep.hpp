// The global time step. Fixed when MaxSizeTimestep = MinSizeTimestep (every run of the
// thesis): the step is exactly that value, never rounded to a power-of-two fraction of
// TimeMax as the thesis's Gadget-2 did (7.63e-4 instead of 1e-3 for TimeMax = 100); only a
// last step that would pass TimeMax is shortened to end on it. Otherwise adaptive: the
// smallest of Gadget-2's criterion 0, dt = sqrt(2 ErrTolIntAccuracy epsilon / |a|)
// (Springel 2005 eq. 34), and each module's own limit, bounded by MaxSizeTimestep and
// shortened so that steps end exactly on output times and TimeMax.
// With IndividualTimesteps 1 (and MaxSizeTimestep > MinSizeTimestep) every particle takes
// its own step, a power-of-two fraction of MaxSizeTimestep on the integer timeline of
// integrate/timeline.hpp (src/run/hierarchy.cpp).
#pragma once

#include <cstdint>
#include <string>

#include "core/params.hpp"

namespace gcturb::integrate {

class Timestep {
 public:
  static Timestep from_params(const params::ParameterSet& p);

  bool fixed() const { return fixed_; }
  bool individual() const { return individual_; }  // hierarchical individual steps
  // Individual steps with Saitoh & Makino's limiter of neighbouring bins (TimestepLimiter).
  bool limited() const { return limited_; }
  double fixed_step() const { return max_; }
  double max_step() const { return max_; }
  double min_step() const { return min_; }
  // NoStopBelowMinTimestep 1: MinSizeTimestep is a floor the criteria are raised to, not a
  // limit that stops the run.
  bool floor_at_min() const { return floor_at_min_; }
  double accuracy() const { return eta_; }
  // SourceTimestep: with individual steps the interval of the per-step sources (0: not given).
  double source_step() const { return source_step_; }
  // A sentence for the info log saying which step is used and why.
  std::string describe() const;

  // Gadget-2 criterion 0 for one particle: sqrt(2 eta epsilon / |a|) (epsilon Plummer-equivalent).
  double acceleration_criterion(double softening_plummer, double acceleration) const;

  // The time at the end of fixed step n (counted from TimeBegin): TimeBegin + n dt from the
  // integer n, never an accumulated sum; capped at TimeMax.
  double fixed_time(std::int64_t n) const;
  // Number of fixed steps from TimeBegin to TimeMax (the last may be shorter).
  std::int64_t fixed_step_count() const;

  double time_begin() const { return t_begin_; }
  double time_max() const { return t_max_; }

 private:
  bool fixed_ = false, individual_ = false, limited_ = false, floor_at_min_ = false;
  double max_ = 0, min_ = 0, eta_ = 0, t_begin_ = 0, t_max_ = 0, source_step_ = 0;
};

}  // namespace gcturb::integrate
