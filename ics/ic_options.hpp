// Command-line options of gcturb-ics: a table of named real-valued options, each with the
// thesis's value as its default and a help line citing where that value comes from. Unknown
// options and values that do not parse are errors naming the option (gcturb::Error).
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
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

  std::string help() const {
    std::ostringstream s;
    for (const Option& o : table_) s << "  --" << o.name << " " << o.value << "\n      " << o.help << "\n";
    s << "  -o, --output FILE\n      IC file to write (HDF5: FILE.hdf5 unless FILE ends in .hdf5; format 1: FILE)\n";
    return s.str();
  }

 private:
  Option* find(const std::string& name) {
    for (Option& o : table_)
      if (o.name == name) return &o;
    return nullptr;
  }
  std::vector<Option> table_;
  std::string output_;
};

}  // namespace gcturb::ics
