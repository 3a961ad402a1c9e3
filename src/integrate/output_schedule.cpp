#include "integrate/output_schedule.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace gcturb::integrate {

namespace {

std::vector<double> read_output_list(const std::string& path, double t_begin, double t_max) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the output list (OutputListFilename, OutputListOn 1)");
  std::vector<double> times;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (auto c = line.find_first_of("%#"); c != std::string::npos) line.resize(c);
    std::istringstream words(line);
    std::string word;
    while (words >> word) {
      char* end = nullptr;
      const double t = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end != '\0' || !std::isfinite(t))
        throw Error(path + ":" + std::to_string(line_no) + ": '" + word + "' is not an output time");
      if (!times.empty() && t <= times.back())
        throw Error(path + ":" + std::to_string(line_no) + ": output times must increase (" + word +
                    " after " + std::to_string(times.back()) + ")");
      times.push_back(t);
    }
  }
  std::vector<double> inside;
  for (double t : times)
    if (t >= t_begin && t <= t_max) inside.push_back(t);
  return inside;
}

}  // namespace

OutputSchedule OutputSchedule::from_params(const params::ParameterSet& p) {
  const double t_begin = p.real("TimeBegin"), t_max = p.real("TimeMax");
  if (p.integer("OutputListOn") != 0)
    return OutputSchedule(read_output_list(p.string("OutputListFilename"), t_begin, t_max));
  const double first = p.real("TimeOfFirstSnapshot"), every = p.real("TimeBetSnapshot");
  if (!(every > 0))
    throw Error(p.where("TimeBetSnapshot") + ": TimeBetSnapshot: must be positive (or use OutputListOn 1)");
  // k * every from an integer k, never an accumulated sum, so the cadence never slips; a time
  // within round-off of TimeBegin or TimeMax counts as that time.
  const double tol = 1e-12 * std::max({std::abs(t_begin), std::abs(t_max), every});
  const double k0 = std::max(0.0, std::floor((t_begin - first) / every) - 1);
  // The multiples of `every` the loop visits, the round-off windows included (a TimeBetSnapshot
  // below the round-off of the times would otherwise visit up to tol / every of them).
  if ((t_max + tol - std::max(first + k0 * every, t_begin - tol)) / every > 1e8)
    throw Error(p.where("TimeBetSnapshot") + ": TimeBetSnapshot: more than 1e8 snapshots before TimeMax");
  std::vector<double> times;
  for (double k = k0;; k += 1) {
    const double t = first + k * every;
    if (t > t_max + tol) break;
    // Times that round to one (within round-off of TimeBegin or TimeMax) are one snapshot.
    if (t >= t_begin - tol && (times.empty() || std::clamp(t, t_begin, t_max) > times.back()))
      times.push_back(std::clamp(t, t_begin, t_max));
  }
  return OutputSchedule(std::move(times));
}

void OutputSchedule::skip_before(double t) {
  while (!done() && times_[next_] < t) ++next_;
}

}  // namespace gcturb::integrate
