// TreePM (treepm.hpp): wrap, mesh region, short-range tree, long-range mesh.
#include "gravity/treepm.hpp"

#include <cmath>
#include <string>

#include "core/comm_phase.hpp"
#include "core/error.hpp"

namespace gcturb::gravity {

std::vector<std::uint32_t> treepm_gravity_mpi(ParticleStore& local, const std::vector<double>& spline_support,
                                              const std::vector<double>& old_acceleration_magnitude, double G,
                                              TreeGravityOptions options, PmLongRange& pm, MPI_Comm comm,
                                              TreeGravityStats* stats, EssentialTreeStats* exchange,
                                              std::span<const std::uint8_t> active) {
  const PmOptions& pmo = pm.options();
  if (pmo.periodic()) {
    for (Vec3& x : local.position)
      for (int k = 0; k < 3; ++k) {
        x[k] -= pmo.period[k] * std::floor(x[k] / pmo.period[k]);
        if (x[k] >= pmo.period[k]) x[k] = 0;  // -1e-17 wraps to side in floating point
      }
  }
  {
    CommPhaseScope phase(CommPhase::pm);
    options.split = pm.prepare(local.position, comm);
  }
  options.period = pmo.period;
  const std::vector<std::uint32_t> cost =
      tree_gravity_mpi(local, spline_support, old_acceleration_magnitude, G, options, comm, stats, exchange, active);
  {
    CommPhaseScope phase(CommPhase::pm);
    pm.add_long_range(local.position, local.mass, G, local.gravity_acceleration, local.potential, comm, local.id);
  }
  return cost;
}

std::unique_ptr<PmLongRange> pm_from_parameters(const params::ParameterSet& params, int grid) {
  const bool periodic = params.integer("PeriodicBoundariesOn") != 0;
  if (grid == 0) {
    if (periodic)
      throw Error(params.where("PeriodicBoundariesOn") +
                  ": PeriodicBoundariesOn 1 with self-gravity needs the TreePM mesh: build with PMGRID > 0 "
                  "(e.g. make PMGRID=128)");
    return nullptr;
  }
  if (params.string("GravitySolver") != "tree")
    throw Error(params.where("GravitySolver") + ": GravitySolver " + params.string("GravitySolver") +
                ": a PMGRID > 0 build computes gravity by TreePM; use GravitySolver tree");
  PmOptions o;
  o.grid = grid;
  o.asmth = params.real("ASMTH");
  o.rcut = params.real("RCUT");
  if (periodic) {
    const auto box = params.real3("BoxSize");
    o.period = {box[0], box[1], box[2]};
    if (!(box[0] > 0 && box[1] > 0 && box[2] > 0))
      throw Error(params.where("BoxSize") + ": BoxSize: PeriodicBoundariesOn 1 needs a box > 0");
  }
  try {
    return std::make_unique<PmLongRange>(o);
  } catch (const Error& e) {
    throw Error(params.where("ASMTH") + ": " + e.what());
  }
}

}  // namespace gcturb::gravity
