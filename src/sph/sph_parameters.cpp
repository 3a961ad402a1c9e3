#include "sph/sph_parameters.hpp"

#include <string>

#include "core/error.hpp"
#include "gravity/softening.hpp"

namespace gcturb::sph {

SphParameters sph_parameters(const params::ParameterSet& p) {
  SphParameters s;
  s.density.des_num_ngb = static_cast<double>(p.integer("DesNumNgb"));
  s.density.max_num_ngb_deviation = p.real("MaxNumNgbDeviation");
  if (s.density.max_num_ngb_deviation >= s.density.des_num_ngb)
    throw Error(p.where("MaxNumNgbDeviation") + ": MaxNumNgbDeviation: " +
                std::to_string(s.density.max_num_ngb_deviation) + " must be below DesNumNgb (" +
                std::to_string(static_cast<long>(s.density.des_num_ngb)) + ")");
  s.density.min_smoothing_length =
      p.real("MinGasHsmlFractional") * gravity::kSplineSupportPerPlummer * p.real("SofteningGas");
  s.force.art_bulk_visc_const = p.real("ArtBulkViscConst");
  s.force.balsara_switch = p.integer("BalsaraSwitch") != 0;
  s.courant_fac = p.real("CourantFac");
  return s;
}

}  // namespace gcturb::sph
