// No turbulence driving and no artificial outflow: the source-term modules a scene without
// them compiles in. Each inlines to nothing.
//
// Driver interface (filled by turbulence::CubeKicks, DRIVING=1):
//   static D from_params(const ParameterSet&, const Units&);
//   bool due(long step, double time) const;     an injection at this synchronisation point
//   void save(io::RestartWriter&) const;        its state into the restart files (RNG
//   void load(io::RestartReader&);              counter, sign, injection count), and back
// Outflow interface (filled by turbulence::NscOutflow, OUTFLOW=1):
//   static O from_params(const ParameterSet&, const Units&);
//   double apply(ParticleStore&, const Units&) const;   the kinetic energy it added
//   void save(io::RestartWriter&) const;  void load(io::RestartReader&);   as the driver
#pragma once

#include "core/params.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"

namespace gcturb::io {
class RestartWriter;
class RestartReader;
}  // namespace gcturb::io

namespace gcturb::turbulence {

struct NoDriving {
  static constexpr bool present = false;
  static constexpr const char* name = "none";
  static NoDriving from_params(const params::ParameterSet&, const Units&) { return {}; }
  bool due(long, double) const { return false; }
  void save(io::RestartWriter&) const {}
  void load(io::RestartReader&) {}
};

struct NoOutflow {
  static constexpr bool present = false;
  static constexpr const char* name = "none";
  static NoOutflow from_params(const params::ParameterSet&, const Units&) { return {}; }
  double apply(ParticleStore&, const Units&) const { return 0.0; }
  void save(io::RestartWriter&) const {}
  void load(io::RestartReader&) {}
};

}  // namespace gcturb::turbulence
