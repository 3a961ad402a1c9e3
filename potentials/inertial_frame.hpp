// The inertial frame: the kick is v += a dt. The rotating frame of the bar (FRAME=rotating)
// fills the same interface with Coriolis and centrifugal terms.
//
// Frame interface:
//   static constexpr bool present;
//   static F from_params(const ParameterSet&, const Units&);
//   void kick(Vec3& v, const Vec3& x, const Vec3& a, double dt) const;   half or full kick
//   double potential(const Vec3& x) const;    the frame's effective (centrifugal) potential
#pragma once

#include "core/params.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"

namespace gcturb::potentials {

struct Inertial {
  static constexpr bool present = false;
  static constexpr const char* name = "inertial";
  static Inertial from_params(const params::ParameterSet&, const Units&) { return {}; }
  void kick(Vec3& v, const Vec3&, const Vec3& a, double dt) const { v += a * dt; }
  double potential(const Vec3&) const { return 0.0; }
  Vec3 inertial_velocity(const Vec3& v, const Vec3&) const { return v; }
};

}  // namespace gcturb::potentials
