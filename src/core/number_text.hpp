// The one number format of gcturb's log lines and messages: %g with a given number of
// significant digits (std::ostream's default float format, the same as printf's %.*g), and a
// vector as "(x, y, z)". Ten digits in the log (src/run/run_helpers.hpp), fewer where one
// message quotes many, nine for the values of an IC file (io/gadget_file.cpp), 17 where the
// text must read back to the same double.
#pragma once

#include <sstream>
#include <string>

#include "core/vec3.hpp"

namespace gcturb {

inline std::string number_text(double x, int digits = 10) {
  std::ostringstream o;
  o.precision(digits);
  o << x;
  return o.str();
}

inline std::string number_text(const Vec3& v, int digits = 10) {
  std::ostringstream o;
  o.precision(digits);
  o << '(' << v.x << ", " << v.y << ", " << v.z << ')';
  return o.str();
}

}  // namespace gcturb
