// TreePM (treepm.hpp): wrap, mesh region, short-range tree, long-range mesh.
#include "gravity/treepm.hpp"

#include <cmath>

namespace gcturb::gravity {

std::vector<std::uint32_t> treepm_gravity_mpi(ParticleStore& local, const std::vector<double>& spline_support,
                                              const std::vector<double>& old_acceleration_magnitude, double G,
                                              TreeGravityOptions options, PmLongRange& pm, MPI_Comm comm,
                                              TreeGravityStats* stats, EssentialTreeStats* exchange) {
  const PmOptions& pmo = pm.options();
  if (pmo.periodic()) {
    for (Vec3& x : local.position)
      for (int k = 0; k < 3; ++k) {
        x[k] -= pmo.period[k] * std::floor(x[k] / pmo.period[k]);
        if (x[k] >= pmo.period[k]) x[k] = 0;  // -1e-17 wraps to side in floating point
      }
  }
  options.split = pm.prepare(local.position, comm);
  options.period = pmo.period;
  const std::vector<std::uint32_t> cost =
      tree_gravity_mpi(local, spline_support, old_acceleration_magnitude, G, options, comm, stats, exchange);
  pm.add_long_range(local.position, local.mass, G, local.gravity_acceleration, local.potential, comm);
  return cost;
}

}  // namespace gcturb::gravity
