// The gas one rank's SPH kernels work on: its local gas particles, then the neighbours
// imported from other ranks (docs/architecture.md). Structure of arrays, copied from and back to the particle store
// once per pass: the pair loops then read contiguous, spatially ordered data.
//
// Indices [0, n_local) are local, [n_local, size()) imported. The density pass reads
// position, velocity, mass (all) and smoothing_length (local: the first guess; imported: not
// used) and writes the density block of the local particles. The force pass reads, for every
// particle, the inputs and the density block (the MPI layer fills the imported ones from
// their owners) and entropy, and writes the force block of the local particles.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/vec3.hpp"

namespace gcturb::sph {

// The simulation box: BoxSize in x, y, z (rectangular boxes: Gadget-2's LONG_X/Y/Z), and
// whether SPH sees periodic images (PeriodicBoundariesOn). Positions of a periodic box lie in
// [0, length).
struct Box {
  std::array<double, 3> length{0, 0, 0};
  bool periodic = false;
  double min_length() const;
};

struct GasSet {
  std::size_t n_local = 0;

  // --- inputs, every particle ---
  std::vector<std::uint64_t> id;      // for messages naming a particle
  std::vector<Vec3> position;
  std::vector<Vec3> velocity;         // predicted to the force time (viscosity, div v)
  std::vector<double> mass;
  std::vector<double> smoothing_length;  // support radius h (Gadget-2's Hsml)
  std::vector<double> entropy;           // A (force pass)

  // --- density block: written for local particles by compute_density ---
  std::vector<double> density;
  std::vector<double> grad_h_factor;  // f_i
  std::vector<double> div_v;
  std::vector<double> curl_v;
  std::vector<double> num_ngb;        // (4 pi/3) h^3 rho / m_mean

  // --- force block: written for local particles by compute_forces ---
  std::vector<double> pressure;       // every particle (computed from A and rho)
  std::vector<double> sound_speed;    // every particle
  std::vector<Vec3> acceleration;
  std::vector<double> entropy_rate;
  // du/dt of the SPH energy equation (the adiabatic term, and the viscous one of Springel 2005 eq. 15),
  // split as the energy log needs it (docs/physics.md, "Energy budget"): heating_rate from
  // the gas's own pressure f_i P_i / rho_i^2 sum_j m_j v_ij . grad_i W_ij(h_i) plus the
  // viscous heating; external_work_rate = -f_i P_ext / rho_i^2 sum_j m_j v_ij . grad_i W_ij(h_i),
  // the work per unit mass done against P_ext. m_i times their sum is minus the power of
  // the SPH forces on particle i's share of the pairs.
  std::vector<double> heating_rate;
  std::vector<double> external_work_rate;
  std::vector<double> max_signal_velocity;

  std::size_t size() const { return position.size(); }
  void resize(std::size_t n);
};

// Copies the gas particles [0, count_gas()) of the store in as the local part (id, position,
// velocity, mass, smoothing length, entropy; the density block too, so a force pass may
// follow a density pass of an earlier call), dropping imported particles.
void load_local_gas(const ParticleStore& store, GasSet& gas);
// Writes the density block of the local particles back to the store.
void store_density(const GasSet& gas, ParticleStore& store);
// Writes the force block (the pressure and the du/dt rates too) of the local particles back
// to the store; with active flags (individual time steps), of the active ones only: the
// others keep those of their last force computation.
void store_forces(const GasSet& gas, ParticleStore& store, std::span<const std::uint8_t> active = {});

// "gas particle ID 17 (index 3) at (x, y, z)", for error messages.
std::string describe_particle(const GasSet& gas, std::size_t i);

// Wraps positions into [0, length) in the periodic directions (after a drift).
void wrap_into_box(std::vector<Vec3>& positions, const Box& box);

}  // namespace gcturb::sph
