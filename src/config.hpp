// The compile-time modules of this build (README.md, "Build options").
// The Makefile turns the SETUP file's flags into the GCTURB_* macros below; this is the one
// place they become types, and the engine is written against these aliases only.
#pragma once

#include <type_traits>

#include "potentials/inertial_frame.hpp"
#include "potentials/none.hpp"
#include "potentials/rotating_frame.hpp"
#include "potentials/smbh_nsc.hpp"
#include "potentials/zhao_bar.hpp"
#include "sph/eos.hpp"
#include "sph/external_pressure.hpp"
#include "sph/kernel.hpp"
#include "turbulence/cube_kicks.hpp"
#include "turbulence/no_driving.hpp"
#include "turbulence/nsc_outflow.hpp"

#ifndef GCTURB_POTENTIAL
#error "build through the Makefile: it defines the GCTURB_* module macros"
#endif

namespace gcturb::config {

// POTENTIAL=none|zhao_bar|smbh_nsc (0, 1, 2)
#if GCTURB_POTENTIAL == 0
using Potential = potentials::None;
#elif GCTURB_POTENTIAL == 1
using Potential = potentials::ZhaoBar;
#else
using Potential = potentials::SmbhNsc;
#endif

// FRAME=inertial|rotating (0, 1)
#if GCTURB_FRAME == 0
using Frame = potentials::Inertial;
#else
using Frame = potentials::Rotating;
#endif

// EOS=adiabatic|isothermal (0, 1)
#if GCTURB_EOS == 0
using Eos = sph::Adiabatic;
#else
using Eos = sph::Isothermal;
#endif

// KERNEL=cubic|wendland_c2|wendland_c4 (0, 1, 2)
#if GCTURB_KERNEL == 0
using Kernel = sph::CubicSpline;
#elif GCTURB_KERNEL == 1
using Kernel = sph::WendlandC2;
#else
using Kernel = sph::WendlandC4;
#endif

// EXTERNALPRESSURE=0|1
#if GCTURB_EXTERNALPRESSURE == 0
using ExternalPressure = sph::NoExternalPressure;
#else
using ExternalPressure = sph::ConstantExternalPressure;
#endif

// DRIVING=0|1, OUTFLOW=0|1
#if GCTURB_DRIVING == 0
using Driver = turbulence::NoDriving;
#else
using Driver = turbulence::CubeKicks;
#endif
#if GCTURB_OUTFLOW == 0
using Outflow = turbulence::NoOutflow;
#else
using Outflow = turbulence::NscOutflow;
#endif
// The outflow's escape speed comes from the BH + NSC enclosed mass (thesis eq. 4.7).
static_assert(!Outflow::present || std::is_same_v<Potential, potentials::SmbhNsc>,
              "OUTFLOW=1 needs POTENTIAL=smbh_nsc");

inline constexpr bool self_gravity = GCTURB_SELFGRAVITY != 0;
inline constexpr int pm_grid = GCTURB_PMGRID;
// ADAPTIVE_GRAVSOFT=1: gas spline support max(h, 2.8 SofteningGas) (thesis §2.2.1)
inline constexpr bool adaptive_gravsoft = GCTURB_ADAPTIVE_GRAVSOFT != 0;
inline constexpr bool external_pressure = GCTURB_EXTERNALPRESSURE != 0;

// For the log, the snapshots' /Code group and error messages.
inline constexpr const char* setup_name = GCTURB_SETUP_NAME;
inline constexpr const char* build_flags = GCTURB_BUILD_FLAGS;
// The code version (git describe), defined in src/core/version.cpp alone, so that a new
// commit recompiles one file.
extern const char* const version;

}  // namespace gcturb::config
