// Gadget-2 style parameter file: `Key  value  % comment`, one key per line.
// Strict as Gadget-2 (docs/parameters.md): an unknown key, a duplicate, a missing
// required key, a value that does not parse, or a key whose module this build does not
// contain is an error naming the file, the line and the key; nothing is done before the
// whole file has been checked.
#pragma once

#include <array>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gcturb::params {

// Integer: a whole number (strtol, all of it). Real: strtod, all of it, finite. String: one
// word. Real3: one Real (the same in x, y, z: a cube) or three (x y z), as BoxSize takes.
enum class ValueType { Integer, Real, String, Real3 };

// The tables of docs/parameters.md, in page order. Every key with a `module` is in Modules.
enum class Group { Files, Times, Units, Box, Accuracy, Sph, Softening, Modules, Compatibility };

// One key gcturb knows. `module` is empty for engine keys, else the build flag that
// provides the key (e.g. "FRAME=rotating"); `default_value` is empty for required keys.
// `allowed` is the per-value check, "" for none: "> 0", ">= 0", ">= 1" (a bound, applied to
// every value of a Real3) or "0,1,2" (the only values an Integer may take).
struct KeySpec {
  std::string_view name;
  ValueType type;
  std::string_view default_value;
  bool required;
  std::string_view unit;
  std::string_view module;
  std::string_view meaning;
  Group group = Group::Modules;
  std::string_view allowed = {};
};

// Every key of the parameter file, in documentation order (docs/parameters.md is generated
// from this table by `gcturb --parameters-markdown` and checked against it by a test):
// engine_keys(), then potential_keys(), then turbulence_keys(). Names are unique.
const std::vector<KeySpec>& registry();
// The key called `name`, or nullptr.
const KeySpec* find_key(std::string_view name);

// The three parts of the registry, each in its own file so a module adds its keys beside it:
std::vector<KeySpec> engine_keys();      // src/core/parameter_registry.cpp
std::vector<KeySpec> potential_keys();   // potentials/parameter_keys.cpp (potential, frame)
std::vector<KeySpec> turbulence_keys();  // turbulence/parameter_keys.cpp (driving, outflow)

// What the running binary was built with: the module flags it contains ("FRAME=rotating",
// "DRIVING=1", ...), its SETUP name, and for each known SETUP the flags it selects, so an
// error can say which SETUP provides a key.
struct BuildInfo {
  std::string setup;
  std::vector<std::string> modules;
  std::vector<std::pair<std::string, std::vector<std::string>>> setups;
};

class ParameterSet {
 public:
  long integer(std::string_view key) const;
  double real(std::string_view key) const;
  const std::string& string(std::string_view key) const;
  // A Real3 key (BoxSize): {x, y, z}; a single value in the file is returned three times.
  std::array<double, 3> real3(std::string_view key) const;
  // True when the key was written in the file (false: its default is in use).
  bool given(std::string_view key) const;
  // "file:line" for a given key, "default" otherwise: for messages about a value's meaning.
  std::string where(std::string_view key) const;
  // Every key this build accepts, with the value in use (defaults filled in), in registry order.
  std::vector<std::pair<std::string, std::string>> used_values() const;
  // Gadget-2's `parameters-usedvalues` file: each key padded to 35 columns, then its value
  // (a key whose value is empty is written as a comment, so the file reads back as a
  // parameter file). Written to path + ".tmp", then renamed.
  void write_used_values(const std::string& path) const;
  // Asking for a key not in the registry, of another type, or of a module this set was not
  // read for is a programming error: these throw gcturb::Error saying so.

  struct Entry {
    std::string value;
    std::string file;  // empty for a default
    int line = 0;
  };
  // Filled by read_parameter_file: every key of the build, defaults included; the keys of
  // modules the build does not contain are absent.
  std::map<std::string, Entry, std::less<>> entries;
};

// Reads and checks the whole file; throws gcturb::Error ("file:line: key: problem").
ParameterSet read_parameter_file(const std::string& path, const BuildInfo& build);
// Same, from text already in memory (tests); `path` is used only in messages.
ParameterSet parse_parameter_text(const std::string& text, const std::string& path,
                                  const BuildInfo& build);

// docs/parameters.md, as generated from the registry (every key, whatever the build).
std::string parameters_markdown();

// The known key nearest to `name` by edit distance (case counts little), or "" when none is
// close enough to be the one meant: for "did you mean ...?".
std::string nearest_key(std::string_view name);

}  // namespace gcturb::params
