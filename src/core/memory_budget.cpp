// available_memory_bytes() and require_memory() (memory_budget.hpp).
#include "core/memory_budget.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "core/error.hpp"

namespace gcturb {

double available_memory_bytes() {
  if (const char* forced = std::getenv("GCTURB_MEMORY_AVAILABLE"); forced != nullptr && *forced != '\0')
    return std::strtod(forced, nullptr);
  std::ifstream meminfo("/proc/meminfo");
  std::string name;
  double kib = 0;
  std::string unit;
  while (meminfo >> name >> kib >> unit)
    if (name == "MemAvailable:") return kib * 1024.0;
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 1e300;
}

void require_memory(double bytes, const std::string& what, const std::string& how) {
  const double available = available_memory_bytes();
  if (bytes <= available) return;
  auto gib = [](double b) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g GiB", b / (1024.0 * 1024.0 * 1024.0));
    return std::string(text);
  };
  throw Error(what + " needs about " + gib(bytes) + " (" + how + "), more than the " + gib(available) +
              " this machine has available");
}

}  // namespace gcturb
