#include "integrate/timestep.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace gcturb::integrate {

Timestep Timestep::from_params(const params::ParameterSet& p) {
  Timestep s;
  s.max_ = p.real("MaxSizeTimestep");
  s.min_ = p.real("MinSizeTimestep");
  s.eta_ = p.real("ErrTolIntAccuracy");
  s.t_begin_ = p.real("TimeBegin");
  s.t_max_ = p.real("TimeMax");
  s.source_step_ = p.real("SourceTimestep");
  if (!(s.source_step_ >= 0) || !std::isfinite(s.source_step_))
    throw Error(p.where("SourceTimestep") + ": SourceTimestep: must be a non-negative time");
  if (!(s.max_ > 0)) throw Error(p.where("MaxSizeTimestep") + ": MaxSizeTimestep: must be positive");
  if (s.min_ < 0) throw Error(p.where("MinSizeTimestep") + ": MinSizeTimestep: must not be negative");
  if (s.min_ > s.max_)
    throw Error(p.where("MinSizeTimestep") + ": MinSizeTimestep: larger than MaxSizeTimestep");
  if (s.t_max_ < s.t_begin_) throw Error(p.where("TimeMax") + ": TimeMax: before TimeBegin");
  if (p.integer("TypeOfTimestepCriterion") != 0)
    throw Error(p.where("TypeOfTimestepCriterion") +
                ": TypeOfTimestepCriterion: only 0 (Gadget-2's acceleration criterion) exists");
  s.fixed_ = s.min_ == s.max_;
  s.individual_ = !s.fixed_ && p.integer("IndividualTimesteps") != 0;
  s.limited_ = s.individual_ && p.integer("TimestepLimiter") != 0;
  s.floor_at_min_ = !s.fixed_ && s.min_ > 0 && p.integer("NoStopBelowMinTimestep") != 0;
  if (!s.fixed_ && !(s.eta_ > 0))
    throw Error(p.where("ErrTolIntAccuracy") + ": ErrTolIntAccuracy: must be positive for adaptive steps");
  if (s.fixed_ && (s.t_max_ - s.t_begin_) / s.max_ > 1e12)
    throw Error(p.where("MaxSizeTimestep") + ": MaxSizeTimestep: more than 1e12 steps to TimeMax");
  return s;
}

std::string Timestep::describe() const {
  std::ostringstream o;
  o.precision(10);
  if (fixed_) {
    o << "fixed time step " << max_ << " (MaxSizeTimestep = MinSizeTimestep), exactly, not rounded to a "
      << "power-of-two fraction of TimeMax; " << fixed_step_count() << " steps from TimeBegin " << t_begin_
      << " to TimeMax " << t_max_;
    const double last = t_max_ - fixed_time(fixed_step_count() - 1);
    if (fixed_step_count() > 0 && std::abs(last - max_) > 1e-9 * max_)
      o << " (the last step is " << last << ", to end on TimeMax)";
  } else if (individual_) {
    o << "individual time steps: each particle in a bin MaxSizeTimestep / 2^k (MaxSizeTimestep " << max_
      << ") of min(sqrt(2 ErrTolIntAccuracy epsilon / |a|), the Courant step, module limits) (ErrTolIntAccuracy "
      << eta_ << "), "
      << (floor_at_min_ ? "at least MinSizeTimestep " : "not below MinSizeTimestep ") << min_
      << (floor_at_min_ ? " (criteria below it raised to it: NoStopBelowMinTimestep 1)" : "")
      << (limited_ ? "; no gas particle's step above 4 times its SPH neighbours' smallest (TimestepLimiter 1)" : "")
      << "; all particles synchronise at every multiple of MaxSizeTimestep and at TimeMax; snapshots and "
         "the sources (every SourceTimestep " << source_step_ << ") act at their own times on every particle";
  } else {
    o << "adaptive global time step: min over particles of sqrt(2 ErrTolIntAccuracy epsilon / |a|) "
      << "(ErrTolIntAccuracy " << eta_ << ") and module limits, between MinSizeTimestep " << min_
      << (floor_at_min_ ? " (criteria below it raised to it: NoStopBelowMinTimestep 1)" : "")
      << " and MaxSizeTimestep " << max_ << ", ending on output times (Gadget-2's individual steps, which take "
         "far fewer force evaluations: IndividualTimesteps 1)";
  }
  return o.str();
}

double Timestep::acceleration_criterion(double softening_plummer, double acceleration) const {
  if (!(acceleration > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(2.0 * eta_ * softening_plummer / acceleration);
}

double Timestep::fixed_time(std::int64_t n) const {
  if (n >= fixed_step_count()) return t_max_;
  const double t = t_begin_ + static_cast<double>(n) * max_;
  return t > t_max_ ? t_max_ : t;
}

std::int64_t Timestep::fixed_step_count() const {
  const double steps = (t_max_ - t_begin_) / max_;
  // A TimeMax within round-off of a whole number of steps takes that number, no sliver step.
  const double whole = std::round(steps);
  if (std::abs(steps - whole) <= 1e-9 * std::max(1.0, whole)) return static_cast<std::int64_t>(whole);
  return static_cast<std::int64_t>(std::ceil(steps));
}

}  // namespace gcturb::integrate
