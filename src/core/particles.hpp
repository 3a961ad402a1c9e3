// The particle store: Gadget-2's six particle types in one structure-of-arrays.
// Type 0 is gas (SPH); types 1-5 are collisionless and feel gravity only. Gas particles are
// kept first (indices [0, n_gas)), as Gadget-2 does, so SPH loops run over a contiguous
// range. Gas-only fields exist for every particle to keep exchange and sorting generic;
// their values are meaningless for types 1-5.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/vec3.hpp"

namespace gcturb {

inline constexpr int kNumTypes = 6;
inline constexpr int kGasType = 0;
inline constexpr const char* kTypeNames[kNumTypes] = {"gas", "halo", "disk", "bulge", "stars", "boundary"};

struct ParticleStore {
  // --- every particle ---
  std::vector<Vec3> position;
  std::vector<Vec3> velocity;
  std::vector<Vec3> gravity_acceleration;  // self-gravity + external potential (Gadget's GravAccel)
  std::vector<double> mass;
  std::vector<double> potential;  // gravitational potential per unit mass (self + external)
  std::vector<std::uint64_t> id;
  std::vector<std::uint8_t> type;
  // |self-gravity acceleration| at the last force computation (Gadget-2's OldAcc, for the
  // relative opening criterion; 0 before the first) and that computation's cost, the work the
  // decomposition balances: its tree interactions and, for gas, its SPH pairs in units of
  // interactions (run/force_pipeline.hpp, kSphPairCost).
  std::vector<double> old_self_gravity;
  std::vector<double> force_cost;
  // --- gas only (type 0), as read from / written to the U, RHO and HSML blocks ---
  // internal_energy is specific thermal energy u; in isothermal builds it is c_s^2 = P/rho,
  // Gadget-2's ISOTHERM_EQS convention for the U block (docs/formats.md).
  std::vector<double> internal_energy;
  std::vector<double> density;
  std::vector<double> smoothing_length;
  // --- gas only, SPH state (src/sph; Springel & Hernquist 2002, Springel 2005 eqs. 5-16) ---
  std::vector<double> entropy;              // A of P = A rho^gamma (isothermal: A = c_s^2)
  std::vector<double> entropy_rate;         // dA/dt from the artificial viscosity
  std::vector<Vec3> hydro_acceleration;     // pressure + viscous acceleration
  std::vector<double> pressure;             // P = A rho^gamma (without P_ext)
  std::vector<double> div_v;                // SPH velocity divergence
  std::vector<double> curl_v;               // |SPH velocity curl|
  std::vector<double> grad_h_factor;        // f_i = [1 + h_i/(3 rho_i) d rho_i/d h_i]^-1
  std::vector<double> max_signal_velocity;  // max_j v_sig,ij, for the Courant step
  std::vector<double> num_ngb;              // kernel-weighted neighbour number (4 pi/3) h^3 rho / m_mean
  // --- individual time steps (integrate/timeline.hpp): the particle's bin and the tick its
  // current step began on (unused with a global step) ---
  std::vector<std::uint8_t> time_bin;
  std::vector<std::int64_t> step_begin;
  // --- gas only: du/dt of the particle's last force computation, split as the energy log
  // needs it (sph::GasSet::heating_rate, external_work_rate; docs/physics.md, "Energy
  // budget"). Individual steps integrate them in the particle's own half kicks, which may
  // come steps after that computation (a wake-up), so they move and restart with it. Last
  // in the fields: restart files of format version 3 end before them (src/run/restart.cpp).
  std::vector<double> heating_rate;
  std::vector<double> external_work_rate;

  // Apply f to every per-particle array, in a fixed order. Everything that moves particles
  // around (resize, permute, MPI exchange) goes through this, so a new field is added in
  // exactly one place.
  template <class F>
  void for_each_field(F&& f) {
    f(position); f(velocity); f(gravity_acceleration); f(mass); f(potential); f(id); f(type);
    f(old_self_gravity); f(force_cost);
    f(internal_energy); f(density); f(smoothing_length);
    f(entropy); f(entropy_rate); f(hydro_acceleration); f(pressure); f(div_v); f(curl_v);
    f(grad_h_factor); f(max_signal_velocity); f(num_ngb);
    f(time_bin); f(step_begin);
    f(heating_rate); f(external_work_rate);
  }
  template <class F>
  void for_each_field(F&& f) const {
    const_cast<ParticleStore*>(this)->for_each_field([&](auto& v) { f(std::as_const(v)); });
  }

  std::size_t size() const { return id.size(); }
  std::size_t count_gas() const {
    std::size_t n = 0;
    while (n < size() && type[n] == kGasType) ++n;
    return n;
  }
  void resize(std::size_t n) { for_each_field([n](auto& v) { v.resize(n); }); }

  // Reorder so that new index k holds old particle order[k].
  void permute(const std::vector<std::size_t>& order) {
    for_each_field([&](auto& v) {
      auto old = v;
      for (std::size_t k = 0; k < order.size(); ++k) v[k] = old[order[k]];
      v.resize(order.size());
    });
  }

  // Bytes one particle occupies when packed for MPI exchange or restart files.
  std::size_t bytes_per_particle() const {
    std::size_t b = 0;
    for_each_field([&](const auto& v) { b += sizeof(typename std::decay_t<decltype(v)>::value_type); });
    return b;
  }
  // Append the fields of particle i to buf (raw bytes; every field type is trivially copyable).
  void pack(std::size_t i, std::vector<char>& buf) const {
    for_each_field([&](const auto& v) {
      const char* p = reinterpret_cast<const char*>(&v[i]);
      buf.insert(buf.end(), p, p + sizeof(v[i]));
    });
  }
  // Append one particle read from packed bytes at p; returns the pointer past it.
  const char* unpack_append(const char* p) {
    for_each_field([&](auto& v) {
      v.emplace_back();
      std::memcpy(&v.back(), p, sizeof(v.back()));
      p += sizeof(v.back());
    });
    return p;
  }
};

}  // namespace gcturb
