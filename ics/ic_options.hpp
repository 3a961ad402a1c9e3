// Command-line options of gcturb-ics: a table of named real-valued options, each with the
// thesis's value as its default and a help line citing where that value comes from. Unknown
// options and values that do not parse are errors naming the option (gcturb::Error).
#pragma once

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace gcturb::ics {

struct Option {
  std::string name;  // without the leading "--"
  double value;
  std::string help;  // unit, meaning, thesis reference
};

class Options {
 public:
  explicit Options(std::vector<Option> table) : table_(std::move(table)) {}

  // Parses --name value pairs and the string options -o/--output, --format; throws on anything
  // it does not know.
  void parse(const std::vector<std::string>& args) {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      if (i + 1 >= args.size()) throw Error("option " + a + ": missing value");
      const std::string& v = args[++i];
      if (a == "-o" || a == "--output") {
        output_ = v;
        continue;
      }
      if (a == "--units-from") {
        units_from_ = v;
        continue;
      }
      if (a.rfind("--", 0) != 0) throw Error("unexpected argument '" + a + "' (options are --name value)");
      Option* o = find(a.substr(2));
      if (!o) throw Error("unknown option " + a + " (gcturb-ics <scene> --help lists them)");
      char* end = nullptr;
      errno = 0;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || errno != 0 || !std::isfinite(x))
        throw Error("option " + a + ": '" + v + "' is not a number");
      o->value = x;
    }
  }

  double operator[](const std::string& name) const {
    for (const Option& o : table_)
      if (o.name == name) return o.value;
    throw Error("internal: gcturb-ics has no option --" + name);
  }
  // An option that must be a whole number (particle counts, seeds, formats).
  long integer(const std::string& name) const {
    const double x = (*this)[name];
    if (x != std::floor(x) || std::fabs(x) > 9e15) throw Error("option --" + name + " must be a whole number");
    return static_cast<long>(x);
  }
  const std::string& output() const { return output_; }
  // --units-from FILE: a gcturb (Gadget-2) parameter file whose units the ICs are written in.
  const std::string& units_from() const { return units_from_; }

  std::string help() const {
    std::ostringstream s;
    for (const Option& o : table_) s << "  --" << o.name << " " << o.value << "\n      " << o.help << "\n";
    s << "  -o, --output FILE\n      IC file to write (HDF5: FILE.hdf5 unless FILE ends in .hdf5; format 1: FILE)\n";
    s << "  --units-from FILE.param\n      write the ICs in the units of this parameter file (its UnitLength_in_cm,\n"
         "      UnitMass_in_g, UnitVelocity_in_cm_per_s); overrides the three --unit-* options\n";
    return s.str();
  }

 private:
  Option* find(const std::string& name) {
    for (Option& o : table_)
      if (o.name == name) return &o;
    return nullptr;
  }
  std::vector<Option> table_;
  std::string output_, units_from_;
};

// The three unit keys of a Gadget-2 style parameter file (`Key value % comment`; %, # and ;
// start a comment, as the run's reader has it, docs/parameters.md), in the order length,
// mass, velocity. Throws naming the file when one is missing or not a number > 0.
inline std::array<double, 3> units_from_parameter_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot read the parameter file (--units-from)");
  const char* keys[3] = {"UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s"};
  std::array<double, 3> units{0, 0, 0};
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find_first_of("%#;"));
    std::istringstream words(line);
    std::string key, value;
    if (!(words >> key >> value)) continue;
    for (int k = 0; k < 3; ++k)
      if (key == keys[k]) {
        char* end = nullptr;
        units[k] = std::strtod(value.c_str(), &end);
        if (*end != '\0' || !(units[k] > 0) || !std::isfinite(units[k]))
          throw Error(path + ": " + key + " '" + value + "' is not a number > 0 (--units-from)");
      }
  }
  for (int k = 0; k < 3; ++k)
    if (units[k] == 0) throw Error(path + ": no " + std::string(keys[k]) + " (--units-from)");
  return units;
}

}  // namespace gcturb::ics
