// The SPH settings of a run from its parameter file (Gadget-2's keys): DesNumNgb,
// MaxNumNgbDeviation, ArtBulkViscConst, CourantFac, BalsaraSwitch, and the floor on h, Gadget-2's
// MinGasHsml = MinGasHsmlFractional x 2.8 x SofteningGas (the spline support of the gas
// softening, as Gadget-2's set_softenings() defines it).
#pragma once

#include "core/params.hpp"
#include "sph/density.hpp"
#include "sph/forces.hpp"

namespace gcturb::sph {

struct SphParameters {
  DensityConfig density;  // des_num_ngb, max_num_ngb_deviation, min_smoothing_length
  ForceConfig force;      // art_bulk_visc_const, balsara_switch
  double courant_fac = 0.15;
};

// Throws gcturb::Error naming the key for values SPH cannot use.
SphParameters sph_parameters(const params::ParameterSet& p);

}  // namespace gcturb::sph
