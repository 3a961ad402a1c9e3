// The parameter-file reader (docs/parameters.md): Gadget-2's `Key value % comment`
// lines, checked strictly against the registry before any work is done, and the accessors of
// the resulting ParameterSet.
#include "core/params.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace gcturb::params {

namespace {

std::string str(std::string_view s) { return std::string(s); }

const char* type_name(ValueType t) {
  switch (t) {
    case ValueType::Integer: return "Integer";
    case ValueType::Real: return "Real";
    case ValueType::String: return "String";
    case ValueType::Real3: return "Real3";
  }
  return "?";
}

const char* value_description(ValueType t) {
  switch (t) {
    case ValueType::Integer: return "a whole number";
    case ValueType::Real: return "a real number";
    case ValueType::String: return "a word";
    case ValueType::Real3: return "one real number or three";
  }
  return "?";
}

// --- numbers: the whole token must be the number ---------------------------------------------

bool parse_integer(const std::string& token, long& value) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  value = std::strtol(token.c_str(), &end, 10);
  return errno != ERANGE && end == token.c_str() + token.size();
}

// Gadget-2 keeps every Integer key in a C int, and so does gcturb's code that uses them:
// a value outside int is refused rather than wrapped (4294967297 is not 1).
constexpr long kIntegerMin = std::numeric_limits<int>::min(), kIntegerMax = std::numeric_limits<int>::max();

bool parse_real(const std::string& token, double& value) {
  if (token.empty()) return false;
  char* end = nullptr;
  value = std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size() && std::isfinite(value);
}

// A nonzero number that strtod could only give as 0 or as a subnormal double (1e-400,
// 1e-310) is almost certainly a typing error, and a subnormal softening or unit would lose
// every digit in the first product: refused rather than used.
bool underflows(double value) { return value != 0 && std::fpclassify(value) == FP_SUBNORMAL; }
bool written_nonzero(const std::string& token) {
  const std::size_t e = token.find_first_of("eE");
  return token.substr(0, e).find_first_of("123456789") != std::string::npos;
}

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    const std::size_t start = i;
    while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i > start) words.emplace_back(text.substr(start, i - start));
  }
  return words;
}

std::string join(const std::vector<std::string>& words, std::size_t from, const char* sep) {
  std::string out;
  for (std::size_t i = from; i < words.size(); ++i) out += (i > from ? sep : "") + words[i];
  return out;
}

// --- the per-value check of KeySpec::allowed --------------------------------------------------

// "" when `value` passes `allowed`, else what is wrong ("must be > 0, not -1").
// Bounds: "> 0", ">= 1", "<= 4096", or several joined by commas (">= 1, <= 4096"): each
// must hold, and the message names the first that does not.
std::string check_allowed(std::string_view allowed, double value, const std::string& text) {
  if (allowed.empty()) return "";
  if (allowed[0] == '>' || allowed[0] == '<') {
    std::stringstream bounds{str(allowed)};
    std::string bound_text;
    while (std::getline(bounds, bound_text, ',')) {
      const std::size_t at = bound_text.find_first_of("<>");
      const std::string_view b = std::string_view(bound_text).substr(at);
      const bool inclusive = b.size() > 1 && b[1] == '=';
      const double bound = std::strtod(str(b.substr(inclusive ? 2 : 1)).c_str(), nullptr);
      const bool ok = b[0] == '>' ? (inclusive ? value >= bound : value > bound)
                                  : (inclusive ? value <= bound : value < bound);
      if (!ok) return "must be " + str(b) + ", not " + text;
    }
    return "";
  }
  std::string listed;
  std::stringstream items{str(allowed)};
  std::string item;
  while (std::getline(items, item, ',')) {
    long v = 0;
    if (item == text || (parse_integer(item, v) && static_cast<double>(v) == value)) return "";
    listed += (listed.empty() ? "" : ", ") + item;
  }
  return "must be one of " + listed + ", not " + text;
}

// --- the reader -------------------------------------------------------------------------------

bool build_contains(const BuildInfo& build, std::string_view module) {
  return module.empty() ||
         std::find(build.modules.begin(), build.modules.end(), module) != build.modules.end();
}

std::string module_missing_message(const KeySpec& spec, const BuildInfo& build) {
  const std::string module = str(spec.module);
  const std::string setup = build.setup.empty() ? "unknown" : build.setup;
  std::vector<std::string> providers;
  for (const auto& [name, flags] : build.setups)
    if (std::find(flags.begin(), flags.end(), module) != flags.end()) providers.push_back(name);
  std::string m = "this key belongs to the module " + module +
                  ", which this build does not contain (SETUP=" + setup + "). ";
  if (providers.empty()) {
    m += "No SETUP provides it; ";
  } else {
    m += "The SETUPs that provide it: " + join(providers, 0, ", ") + ". Rebuild with `make SETUP=" +
         providers.front() + "`, or ";
  }
  m += "add " + module + " to the make line: `make SETUP=" + setup + " " + module + "`";
  return m;
}

class Reader {
 public:
  Reader(const std::string& path, const BuildInfo& build) : path_(path), build_(build) {}

  ParameterSet read(const std::string& text) {
    // A UTF-8 byte order mark (some Windows editors write one) is not part of the first key.
    std::size_t begin = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
    int number = 0;
    // Every line is checked, and every problem of the file is reported at once, one per line
    // of the message: a file with seven unknown keys should not take seven runs.
    std::vector<std::string> problems;
    auto collect = [&problems](auto&& check) {
      try {
        check();
      } catch (const Error& e) {
        problems.emplace_back(e.what());
      }
    };
    while (begin <= text.size()) {
      std::size_t end = text.find('\n', begin);
      if (end == std::string::npos) end = text.size();
      collect([&] { read_line(std::string_view(text).substr(begin, end - begin), ++number); });
      begin = end + 1;
    }
    collect([&] { check_required(); });
    if (!problems.empty()) {
      std::string all = problems.front();
      for (std::size_t i = 1; i < problems.size(); ++i) all += "\n" + problems[i];
      if (problems.size() > 1) all += "\n(" + std::to_string(problems.size()) + " problems in " + path_ + ")";
      throw Error(all);
    }
    fill_defaults();
    check_across_keys();
    return std::move(set_);
  }

 private:
  [[noreturn]] void fail(int line, std::string_view key, const std::string& problem) const {
    throw Error(path_ + ":" + std::to_string(line) + ": " + str(key) + ": " + problem);
  }
  // "file:line: key: ..." for a key of the file, "file: key: ..." for a default.
  [[noreturn]] void fail_at(std::string_view key, const std::string& problem) const {
    const auto& e = set_.entries.at(str(key));
    if (e.line > 0) fail(e.line, key, problem);
    throw Error(path_ + ": " + str(key) + " (default " + e.value + "): " + problem);
  }

  void read_line(std::string_view line, int number) {
    // '%' and '#' start a comment wherever they appear, and so does ';': Gadget-2 ignores
    // whatever follows a value, and its example files (copied into many a thesis-era file)
    // write "UnitLength_in_cm 3.085678e21 ;  1.0 kpc".
    line = line.substr(0, std::min(line.find_first_of("%#;"), line.size()));
    const std::vector<std::string> words = split_words(line);
    if (words.empty()) return;
    const std::string& key = words[0];

    const KeySpec* spec = find_key(key);
    if (spec == nullptr) {
      const std::string near = nearest_key(key);
      fail(number, key,
           near.empty() ? "unknown key (docs/parameters.md lists every key gcturb accepts)"
                        : "unknown key (did you mean " + near + "?)");
    }
    if (auto it = set_.entries.find(key); it != set_.entries.end())
      fail(number, key, "given twice (first on line " + std::to_string(it->second.line) + ")");
    if (!build_contains(build_, spec->module)) fail(number, key, module_missing_message(*spec, build_));
    if (words.size() == 1) fail(number, key, std::string("no value (it takes ") + value_description(spec->type) + ")");

    const std::size_t values = words.size() - 1;
    if (spec->type == ValueType::Real3) {
      if (values != 1 && values != 3)
        fail(number, key,
             "takes one value (a cube) or three (x y z), not " + std::to_string(values) + ": '" +
                 join(words, 1, " ") + "'");
    } else if (values > 1) {
      fail(number, key,
           "unexpected text '" + join(words, 2, " ") + "' after the value '" + words[1] +
               "' (a comment starts with %, # or ;)");
    }
    for (std::size_t i = 1; i < words.size(); ++i) check_value(*spec, words[i], number);
    set_.entries[key] = {join(words, 1, " "), path_, number};
  }

  void check_value(const KeySpec& spec, const std::string& token, int number) const {
    double numeric = 0;
    switch (spec.type) {
      case ValueType::String:
        // A string key may list its values ("tree,direct"); the others take any text.
        if (!spec.allowed.empty()) {
          const std::string problem = check_allowed(spec.allowed, 0.0, token);
          if (!problem.empty()) fail(number, spec.name, problem + " (" + str(spec.meaning) + ")");
        }
        return;
      case ValueType::Integer: {
        long v = 0;
        if (!parse_integer(token, v)) fail(number, spec.name, "'" + token + "' is not a whole number");
        if (v < kIntegerMin || v > kIntegerMax)
          fail(number, spec.name, "'" + token + "' does not fit an Integer key (a C int: -2147483648 to 2147483647)");
        numeric = static_cast<double>(v);
        break;
      }
      case ValueType::Real:
      case ValueType::Real3:
        if (!parse_real(token, numeric)) fail(number, spec.name, "'" + token + "' is not a finite real number");
        if (underflows(numeric) || (numeric == 0 && written_nonzero(token)))
          fail(number, spec.name,
               "'" + token + "' is below the smallest normal double (2.2e-308): it would be used as 0 or without "
               "precision; write 0 if 0 is meant");
        break;
    }
    const std::string problem = check_allowed(spec.allowed, numeric, token);
    if (!problem.empty()) {
      const bool listed = !spec.allowed.empty() && spec.allowed[0] != '>';
      fail(number, spec.name, problem + (listed ? " (" + str(spec.meaning) + ")" : ""));
    }
  }

  void check_required() const {
    std::vector<std::string> missing;
    for (const KeySpec& spec : registry())
      if (spec.required && build_contains(build_, spec.module) && !set_.entries.count(spec.name))
        missing.push_back(str(spec.name));
    if (!missing.empty())
      throw Error(path_ + ": missing required key" + (missing.size() > 1 ? "s" : "") + " (no default): " +
                  join(missing, 0, ", "));
  }

  void fill_defaults() {
    for (const KeySpec& spec : registry())
      if (build_contains(build_, spec.module) && !set_.entries.count(spec.name))
        set_.entries[str(spec.name)] = {str(spec.default_value), "", 0};
  }

  // Checks that involve more than one key, or a value the registry's `allowed` cannot say.
  void check_across_keys() const {
    const ParameterSet& p = set_;
    if (p.integer("ComovingIntegrationOn") != 0)
      fail_at("ComovingIntegrationOn",
              "gcturb integrates in physical coordinates; comoving integration is not supported");
    if (p.integer("OutputListOn") == 1 && p.string("OutputListFilename").empty())
      fail_at("OutputListOn", "1 needs OutputListFilename, the file of snapshot times");
    if (p.integer("OutputListOn") == 0 && !(p.real("TimeBetSnapshot") > 0))
      fail_at("TimeBetSnapshot", "must be > 0 (snapshots every TimeBetSnapshot; or use OutputListOn 1), not " +
                                     p.entries.at("TimeBetSnapshot").value);
    if (p.real("TimeMax") < p.real("TimeBegin"))
      fail_at("TimeMax", "ends before TimeBegin " + p.entries.at("TimeBegin").value);
    if (p.real("MinSizeTimestep") > p.real("MaxSizeTimestep"))
      fail_at(p.given("MinSizeTimestep") ? "MinSizeTimestep" : "MaxSizeTimestep",
              "MinSizeTimestep " + p.entries.at("MinSizeTimestep").value + " exceeds MaxSizeTimestep " +
                  p.entries.at("MaxSizeTimestep").value);
    if (p.integer("PeriodicBoundariesOn") == 1) {
      const auto box = p.real3("BoxSize");
      if (!(box[0] > 0 && box[1] > 0 && box[2] > 0))
        fail_at("PeriodicBoundariesOn", "periodic boundaries need a BoxSize > 0, not " + p.entries.at("BoxSize").value);
    }
    if (p.integer("ResubmitOn") == 1 && p.string("ResubmitCommand").empty())
      fail_at("ResubmitOn", "1 needs ResubmitCommand, the command that resubmits the job");
  }

  std::string path_;
  const BuildInfo& build_;
  ParameterSet set_;
};

// --- the accessors' lookup: every misuse is a programming error, said as such ---------------

const ParameterSet::Entry& lookup(const ParameterSet& p, std::string_view key, ValueType type) {
  const KeySpec* spec = find_key(key);
  if (spec == nullptr)
    throw Error("ParameterSet: '" + str(key) +
                "' is not a key of the parameter registry (a programming error: add it to the "
                "registry or correct the name)");
  if (spec->type != type)
    throw Error("ParameterSet: " + str(key) + " is a " + type_name(spec->type) + " key, asked for as " +
                type_name(type) + " (a programming error: use the accessor of its type)");
  const auto it = p.entries.find(key);
  if (it == p.entries.end())
    throw Error("ParameterSet: " + str(key) + " has no value: " +
                (spec->module.empty()
                     ? std::string("this set was not made by read_parameter_file")
                     : "its module " + str(spec->module) + " is not in this build, so no code of that module should ask") +
                " (a programming error)");
  return it->second;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitute = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      diagonal = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, substitute});
    }
  }
  return row[b.size()];
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

// --- public functions -------------------------------------------------------------------------

std::string nearest_key(std::string_view name) {
  const std::string wanted = lower(name);
  const KeySpec* best = nullptr;
  std::pair<std::size_t, std::size_t> best_score{~std::size_t{0}, ~std::size_t{0}};
  for (const KeySpec& spec : registry()) {
    // Case differences count less than any other edit: timemax is TimeMax.
    const std::pair score{edit_distance(wanted, lower(spec.name)), edit_distance(name, spec.name)};
    if (score < best_score) best_score = score, best = &spec;
  }
  const std::size_t close_enough = std::max<std::size_t>(2, name.size() / 3);
  return best != nullptr && best_score.first <= close_enough ? str(best->name) : "";
}

ParameterSet parse_parameter_text(const std::string& text, const std::string& path, const BuildInfo& build) {
  return Reader(path, build).read(text);
}

ParameterSet read_parameter_file(const std::string& path, const BuildInfo& build) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw Error(path + ": cannot read the parameter file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the parameter file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(path + ": cannot read the parameter file: read error");
  return parse_parameter_text(text.str(), path, build);
}

long ParameterSet::integer(std::string_view key) const {
  long v = 0;
  parse_integer(lookup(*this, key, ValueType::Integer).value, v);
  return v;
}

double ParameterSet::real(std::string_view key) const {
  double v = 0;
  parse_real(lookup(*this, key, ValueType::Real).value, v);
  return v;
}

const std::string& ParameterSet::string(std::string_view key) const {
  return lookup(*this, key, ValueType::String).value;
}

std::array<double, 3> ParameterSet::real3(std::string_view key) const {
  const std::vector<std::string> words = split_words(lookup(*this, key, ValueType::Real3).value);
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) parse_real(words.at(words.size() == 3 ? i : 0), v[i]);
  return v;
}

bool ParameterSet::given(std::string_view key) const {
  if (find_key(key) == nullptr)
    throw Error("ParameterSet: '" + str(key) + "' is not a key of the parameter registry (a programming error)");
  const auto it = entries.find(key);
  return it != entries.end() && !it->second.file.empty();
}

std::string ParameterSet::where(std::string_view key) const {
  const KeySpec* spec = find_key(key);
  if (spec == nullptr)
    throw Error("ParameterSet: '" + str(key) + "' is not a key of the parameter registry (a programming error)");
  const Entry& e = lookup(*this, key, spec->type);
  return e.file.empty() ? "default" : e.file + ":" + std::to_string(e.line);
}

std::vector<std::pair<std::string, std::string>> ParameterSet::used_values() const {
  std::vector<std::pair<std::string, std::string>> used;
  for (const KeySpec& spec : registry())
    if (const auto it = entries.find(spec.name); it != entries.end()) used.emplace_back(str(spec.name), it->second.value);
  return used;
}

void ParameterSet::write_used_values(const std::string& path) const {
  std::string text;
  for (const auto& [key, value] : used_values()) {
    char line[512];
    // Gadget-2 begrun.c: "%-35s%s\n". An empty value would not read back, so it is a comment.
    if (value.empty())
      std::snprintf(line, sizeof line, "%% %-33s(empty)\n", key.c_str());
    else
      std::snprintf(line, sizeof line, "%-35s", key.c_str());
    text += line;
    if (!value.empty()) text += value + "\n";
  }
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(temporary + ": cannot write the used-values file: " + std::strerror(errno));
    out << text;
    out.close();
    if (!out) throw Error(temporary + ": cannot write the used-values file: write error");
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) throw Error(path + ": cannot rename " + temporary + " to it: " + ec.message());
}

}  // namespace gcturb::params
