// current_build(): the GCTURB_* module macros turned back into the make flags they came
// from. The numeric codes are the positions in the Makefile's VALUES_<FLAG> lists (the same
// codes src/config.hpp turns into types); a unit test checks the result against
// GCTURB_BUILD_FLAGS, the Makefile's own spelling of the flags.
#include "core/build_info.hpp"

#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"

#ifndef GCTURB_POTENTIAL
#error "build through the Makefile: it defines the GCTURB_* module macros"
#endif

namespace gcturb {

namespace {

std::string flag(const char* name, int code, std::vector<const char*> values) {
  if (code < 0 || code >= static_cast<int>(values.size()))
    throw Error(std::string("build info: ") + name + " has module code " + std::to_string(code) +
                ", which no value of " + name + " has (src/core/build_info.cpp and the Makefile disagree)");
  return std::string(name) + "=" + values[static_cast<std::size_t>(code)];
}

std::string number_flag(const char* name, long value) { return std::string(name) + "=" + std::to_string(value); }

}  // namespace

params::BuildInfo current_build() {
  params::BuildInfo build;
  build.setup = GCTURB_SETUP_NAME;
  build.modules = {
      flag("POTENTIAL", GCTURB_POTENTIAL, {"none", "zhao_bar", "smbh_nsc"}),
      flag("FRAME", GCTURB_FRAME, {"inertial", "rotating"}),
      number_flag("SELFGRAVITY", GCTURB_SELFGRAVITY),
      number_flag("PMGRID", GCTURB_PMGRID),
      number_flag("ADAPTIVE_GRAVSOFT", GCTURB_ADAPTIVE_GRAVSOFT),
      flag("EOS", GCTURB_EOS, {"adiabatic", "isothermal"}),
      number_flag("EXTERNALPRESSURE", GCTURB_EXTERNALPRESSURE),
      number_flag("DRIVING", GCTURB_DRIVING),
      number_flag("OUTFLOW", GCTURB_OUTFLOW),
      flag("KERNEL", GCTURB_KERNEL, {"cubic", "wendland_c2", "wendland_c4"}),
  };
  // scripts/setups_table.sh writes one {"name", {"FLAG=value", ...}}, line per SETUP file.
  build.setups = {
#include "setups.inc"
  };
  return build;
}

}  // namespace gcturb
