// The absent external potential: every call inlines to nothing, so a build without an
// external potential pays nothing for the interface (README.md, "Build options").
//
// The interface every potential fills (SWIFT's src/potential/<name>/potential.h is the model):
//   static constexpr bool present;                  false only here
//   static P from_params(const ParameterSet&, const Units&);
//   Vec3   acceleration(const Vec3& x) const;       -grad Phi, code units
//   double potential(const Vec3& x) const;          Phi per unit mass
//   double timestep(const Vec3& x, const Vec3& v) const;   the module's own step limit
#pragma once

#include <limits>

#include "core/params.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"

namespace gcturb::potentials {

struct None {
  static constexpr bool present = false;
  static constexpr const char* name = "none";
  static None from_params(const params::ParameterSet&, const Units&) { return {}; }
  Vec3 acceleration(const Vec3&) const { return {}; }
  double potential(const Vec3&) const { return 0.0; }
  double timestep(const Vec3&, const Vec3&) const { return std::numeric_limits<double>::infinity(); }
};

}  // namespace gcturb::potentials
