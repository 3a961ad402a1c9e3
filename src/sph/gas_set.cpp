#include "sph/gas_set.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/threads.hpp"

namespace gcturb::sph {

double Box::min_length() const { return std::min({length[0], length[1], length[2]}); }

void GasSet::resize(std::size_t n) {
  id.resize(n);
  position.resize(n);
  velocity.resize(n);
  mass.resize(n);
  smoothing_length.resize(n);
  entropy.resize(n);
  density.resize(n);
  grad_h_factor.resize(n, 1.0);
  div_v.resize(n);
  curl_v.resize(n);
  num_ngb.resize(n);
  pressure.resize(n);
  sound_speed.resize(n);
  acceleration.resize(n);
  entropy_rate.resize(n);
  heating_rate.resize(n);
  external_work_rate.resize(n);
  max_signal_velocity.resize(n);
}

void load_local_gas(const ParticleStore& store, GasSet& gas) {
  const std::size_t n = store.count_gas();
  gas.n_local = n;
  gas.resize(n);
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    gas.id[i] = store.id[i];
    gas.position[i] = store.position[i];
    gas.velocity[i] = store.velocity[i];
    gas.mass[i] = store.mass[i];
    gas.smoothing_length[i] = store.smoothing_length[i];
    gas.entropy[i] = store.entropy[i];
    gas.density[i] = store.density[i];
    gas.grad_h_factor[i] = store.grad_h_factor[i];
    gas.div_v[i] = store.div_v[i];
    gas.curl_v[i] = store.curl_v[i];
    gas.num_ngb[i] = store.num_ngb[i];
  }
}

void store_density(const GasSet& gas, ParticleStore& store) {
  const std::size_t n = gas.n_local;
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    store.smoothing_length[i] = gas.smoothing_length[i];
    store.density[i] = gas.density[i];
    store.grad_h_factor[i] = gas.grad_h_factor[i];
    store.div_v[i] = gas.div_v[i];
    store.curl_v[i] = gas.curl_v[i];
    store.num_ngb[i] = gas.num_ngb[i];
  }
}

void store_forces(const GasSet& gas, ParticleStore& store, std::span<const std::uint8_t> active) {
  const std::size_t n = gas.n_local;
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
  for (std::size_t i = 0; i < n; ++i) {
    if (!active.empty() && !active[i]) continue;
    store.pressure[i] = gas.pressure[i];
    store.hydro_acceleration[i] = gas.acceleration[i];
    store.entropy_rate[i] = gas.entropy_rate[i];
    store.max_signal_velocity[i] = gas.max_signal_velocity[i];
    store.heating_rate[i] = gas.heating_rate[i];
    store.external_work_rate[i] = gas.external_work_rate[i];
  }
}

std::string describe_particle(const GasSet& gas, std::size_t i) {
  std::ostringstream o;
  o.precision(10);
  o << "gas particle ";
  if (i < gas.id.size()) o << "ID " << gas.id[i] << " (index " << i << ")"; else o << i;
  if (i < gas.position.size()) {
    const Vec3& x = gas.position[i];
    o << " at (" << x.x << ", " << x.y << ", " << x.z << ")";
  }
  return o.str();
}

void wrap_into_box(std::vector<Vec3>& positions, const Box& box) {
  if (!box.periodic) return;
  for (auto& x : positions)
    for (int k = 0; k < 3; ++k) {
      const double l = box.length[k];
      double v = x[k];
      if (v < 0 || v >= l) v -= l * std::floor(v / l);
      if (v >= l || v < 0) v = 0;  // -tiny + l rounds to l
      x[k] = v;
    }
}

}  // namespace gcturb::sph
