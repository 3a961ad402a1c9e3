// The Sod shock tube on the SPH kernels alone (no time loop):
// rho 1 / 0.125, P 1 / 0.1, gamma 5/3, at rest, in a periodic 2 x 0.125 x 0.125 box with
// cubic lattices of spacing d (x < 1) and 2d (x > 1) (equal masses), integrated to t = 0.2
// with Gadget-2's KDK leapfrog at one global step dt = min_i 2 CourantFac h_i / v_sig,i (and
// Gadget-2's predicted velocities and entropies at the force evaluation, and its viscosity
// limiter with that dt). The periodic box has a second interface at x = 0 = 2, whose waves do
// not reach 0.6 < x < 1.4 by t = 0.2, where the error is measured against the exact solution.
//
// Used by tests/unit/test_sph_sod.cpp (spacing 1/64) and bench/hydro/sod.cpp.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <vector>

#include "core/vec3.hpp"
#include "sph/cell_grid.hpp"
#include "sph/density.hpp"
#include "sph/eos.hpp"
#include "sph/external_pressure.hpp"
#include "sph/forces.hpp"
#include "sph/gas_set.hpp"

namespace sod {

using gcturb::norm;
using gcturb::norm2;

struct State {
  double rho, u, p;
};

// The exact solution of the 1D Riemann problem for an ideal gas (Toro 2009, chapter 4):
// Newton iteration for p* on f_L(p) + f_R(p) + u_R - u_L = 0, then sampling in x/t.
class ExactRiemann {
 public:
  ExactRiemann(State left, State right, double gamma) : l_(left), r_(right), g_(gamma) {
    cl_ = std::sqrt(g_ * l_.p / l_.rho);
    cr_ = std::sqrt(g_ * r_.p / r_.rho);
    double p = 0.5 * (l_.p + r_.p);
    for (int it = 0; it < 100; ++it) {
      double fl, dfl, fr, dfr;
      f(p, l_, cl_, fl, dfl);
      f(p, r_, cr_, fr, dfr);
      const double p_new = std::max(1e-14, p - (fl + fr + r_.u - l_.u) / (dfl + dfr));
      const bool done = std::abs(p_new - p) < 1e-14 * (p_new + p);
      p = p_new;
      if (done) break;
    }
    p_star_ = p;
    double fl, dfl, fr, dfr;
    f(p, l_, cl_, fl, dfl);
    f(p, r_, cr_, fr, dfr);
    u_star_ = 0.5 * (l_.u + r_.u) + 0.5 * (fr - fl);
  }
  double p_star() const { return p_star_; }
  double u_star() const { return u_star_; }
  // Density of the star region on each side of the contact.
  double rho_star_left() const { return star_density(l_); }
  double rho_star_right() const { return star_density(r_); }
  // Speed of the right-moving shock (p* > p_R) and of the contact.
  double right_shock_speed() const {
    return r_.u + cr_ * std::sqrt((g_ + 1) / (2 * g_) * p_star_ / r_.p + (g_ - 1) / (2 * g_));
  }

  // The state at x/t = xi.
  State sample(double xi) const {
    const double g = g_, g1 = (g - 1) / (2 * g), g2 = (g + 1) / (2 * g), g6 = (g - 1) / (g + 1);
    if (xi <= u_star_) {
      if (p_star_ > l_.p) {
        const double sl = l_.u - cl_ * std::sqrt(g2 * p_star_ / l_.p + g1);
        return xi <= sl ? l_ : State{star_density(l_), u_star_, p_star_};
      }
      const double shl = l_.u - cl_, stl = u_star_ - cl_ * std::pow(p_star_ / l_.p, g1);
      if (xi <= shl) return l_;
      if (xi > stl) return {star_density(l_), u_star_, p_star_};
      const double c = 2 / (g + 1) + g6 / cl_ * (l_.u - xi);
      return {l_.rho * std::pow(c, 2 / (g - 1)), 2 / (g + 1) * (cl_ + (g - 1) / 2 * l_.u + xi),
              l_.p * std::pow(c, 2 * g / (g - 1))};
    }
    if (p_star_ > r_.p) {
      const double sr = r_.u + cr_ * std::sqrt(g2 * p_star_ / r_.p + g1);
      return xi >= sr ? r_ : State{star_density(r_), u_star_, p_star_};
    }
    const double shr = r_.u + cr_, str = u_star_ + cr_ * std::pow(p_star_ / r_.p, g1);
    if (xi >= shr) return r_;
    if (xi <= str) return {star_density(r_), u_star_, p_star_};
    const double c = 2 / (g + 1) - g6 / cr_ * (r_.u - xi);
    return {r_.rho * std::pow(c, 2 / (g - 1)), 2 / (g + 1) * (-cr_ + (g - 1) / 2 * r_.u + xi),
            r_.p * std::pow(c, 2 * g / (g - 1))};
  }

 private:
  void f(double p, const State& k, double c, double& value, double& slope) const {
    if (p > k.p) {  // shock
      const double a = 2 / ((g_ + 1) * k.rho), b = (g_ - 1) / (g_ + 1) * k.p, q = std::sqrt(a / (b + p));
      value = (p - k.p) * q;
      slope = q * (1 - (p - k.p) / (2 * (b + p)));
    } else {  // rarefaction
      value = 2 * c / (g_ - 1) * (std::pow(p / k.p, (g_ - 1) / (2 * g_)) - 1);
      slope = 1 / (k.rho * c) * std::pow(p / k.p, -(g_ + 1) / (2 * g_));
    }
  }
  double star_density(const State& k) const {
    const double g6 = (g_ - 1) / (g_ + 1);
    if (p_star_ > k.p) return k.rho * (p_star_ / k.p + g6) / (g6 * p_star_ / k.p + 1);
    return k.rho * std::pow(p_star_ / k.p, 1 / g_);
  }
  State l_, r_;
  double g_, cl_ = 0, cr_ = 0, p_star_ = 0, u_star_ = 0;
};

struct Settings {
  int cells_per_unit = 64;     // the left lattice spacing is 1/cells_per_unit
  double t_end = 0.2;
  double des_num_ngb = 64, max_num_ngb_deviation = 2, art_bulk_visc_const = 0.75, courant_fac = 0.15;
  bool viscosity_limiter = true;  // Gadget-2's, with the global step
};

struct Vec3Sum {
  double x = 0, y = 0, z = 0, scale = 0;
};

struct Result {
  std::vector<double> x, rho, vx, p, h;  // per particle at t_end
  double l1_rho = 0, l1_v = 0, l1_p = 0;  // per-particle L1 over 0.6 < x < 1.4
  std::size_t n_measured = 0;
  double shock_x = 0, shock_exact = 0, contact_x = 0, contact_exact = 0, h_at_shock = 0, h_at_contact = 0;
  double plateau_rho = 0;  // mean density of particles in the post-rarefaction plateau
  double plateau_p = 0, plateau_entropy = 0;  // and their pressure and entropy A
  double energy_start = 0, energy_end = 0;  // kinetic + thermal
  Vec3Sum momentum_end;
  int steps = 0;
  double cpu_seconds = 0;
  std::size_t particles = 0;
};

inline const ExactRiemann& exact() {
  static const ExactRiemann solution({1.0, 0.0, 1.0}, {0.125, 0.0, 0.1}, 5.0 / 3.0);
  return solution;
}

template <class Kernel>
Result run(const Settings& s) {
  using namespace gcturb;
  using namespace gcturb::sph;
  using Eos = Adiabatic;
  const double ly = 0.125;
  const Box box{{2.0, ly, ly}, true};
  const double a_left = 1.0 / s.cells_per_unit, a_right = 2.0 * a_left;
  const int ny_left = static_cast<int>(std::lround(ly / a_left)), ny_right = static_cast<int>(std::lround(ly / a_right));
  const int nx_left = s.cells_per_unit, nx_right = s.cells_per_unit / 2;
  const double mass = 1.0 * a_left * a_left * a_left;  // = 0.125 (2 a)^3
  GasSet g;
  auto add = [&](double x, double y, double z, double entropy) {
    g.id.push_back(g.id.size() + 1);
    g.position.push_back({x, y, z});
    g.velocity.push_back({});
    g.mass.push_back(mass);
    g.smoothing_length.push_back(0);
    g.entropy.push_back(entropy);
  };
  const double a_l = 1.0 / std::pow(1.0, Eos::gamma), a_r = 0.1 / std::pow(0.125, Eos::gamma);  // A = P / rho^gamma
  for (int k = 0; k < ny_left; ++k)
    for (int j = 0; j < ny_left; ++j)
      for (int i = 0; i < nx_left; ++i) add((i + 0.5) * a_left, (j + 0.5) * a_left, (k + 0.5) * a_left, a_l);
  for (int k = 0; k < ny_right; ++k)
    for (int j = 0; j < ny_right; ++j)
      for (int i = 0; i < nx_right; ++i)
        add(1.0 + (i + 0.5) * a_right, (j + 0.5) * a_right, (k + 0.5) * a_right, a_r);
  g.n_local = g.id.size();
  g.resize(g.n_local);
  const std::size_t n = g.n_local;

  DensityConfig dcfg;
  dcfg.des_num_ngb = s.des_num_ngb;
  dcfg.max_num_ngb_deviation = s.max_num_ngb_deviation;
  NeighbourLists lists;
  std::vector<double> step_length(n, 0.0);
  ForceConfig fcfg;
  fcfg.art_bulk_visc_const = s.art_bulk_visc_const;
  if (s.viscosity_limiter) fcfg.timestep = step_length;

  // Velocities and entropies at the force time: Gadget-2 predicts them from the last kick.
  std::vector<Vec3> vel(g.velocity);
  std::vector<double> entropy(g.entropy);
  auto cpu = [] {
    timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
  };
  const double cpu0 = cpu();
  auto compute = [&] {
    CellGrid grid(g.position, box);
    compute_density<Kernel>(g, grid, dcfg, lists);
    compute_forces<Kernel, Eos>(g, lists, grid, fcfg, NoExternalPressure{});
  };
  compute();
  Result res;
  auto energy = [&] {
    double e = 0;
    for (std::size_t i = 0; i < n; ++i)
      e += g.mass[i] * (0.5 * norm2(vel[i]) + Eos::u_from_entropy(entropy[i], g.density[i]));
    return e;
  };
  res.energy_start = energy();
  double t = 0;
  while (t < s.t_end * (1 - 1e-12)) {
    double dt = s.t_end - t;
    for (std::size_t i = 0; i < n; ++i)
      dt = std::min(dt, courant_timestep(s.courant_fac, g.smoothing_length[i], g.max_signal_velocity[i]));
    std::fill(step_length.begin(), step_length.end(), dt);
    for (std::size_t i = 0; i < n; ++i) {  // kick (half), drift, predict
      vel[i] += 0.5 * dt * g.acceleration[i];
      entropy[i] += 0.5 * dt * g.entropy_rate[i];
      g.position[i] += dt * vel[i];
      g.velocity[i] = vel[i] + 0.5 * dt * g.acceleration[i];
      g.entropy[i] = entropy[i] + 0.5 * dt * g.entropy_rate[i];
    }
    wrap_into_box(g.position, box);
    compute();
    for (std::size_t i = 0; i < n; ++i) {  // kick (half)
      vel[i] += 0.5 * dt * g.acceleration[i];
      entropy[i] += 0.5 * dt * g.entropy_rate[i];
      g.velocity[i] = vel[i];
      g.entropy[i] = entropy[i];
    }
    t += dt;
    ++res.steps;
    if (res.steps > 100000) throw std::runtime_error("Sod: too many steps");
  }
  res.cpu_seconds = cpu() - cpu0;
  res.particles = n;
  res.energy_end = energy();
  for (std::size_t i = 0; i < n; ++i) {
    res.momentum_end.x += mass * vel[i].x;
    res.momentum_end.y += mass * vel[i].y;
    res.momentum_end.z += mass * vel[i].z;
    res.momentum_end.scale += mass * norm(vel[i]);
  }

  // Errors against the exact solution centred on x = 1.
  const ExactRiemann& ex = exact();
  res.x.resize(n); res.rho.resize(n); res.vx.resize(n); res.p.resize(n); res.h.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    res.x[i] = g.position[i].x;
    res.rho[i] = g.density[i];
    res.vx[i] = g.velocity[i].x;
    res.p[i] = Eos::pressure_from_entropy(g.entropy[i], g.density[i]);
    res.h[i] = g.smoothing_length[i];
  }
  const double t_end = s.t_end;
  double plateau = 0;
  std::size_t n_plateau = 0;
  const double u_star = ex.u_star(), rho_l_star = ex.rho_star_left(), rho_r_star = ex.rho_star_right();
  const double contact = 1.0 + u_star * t_end, shock = 1.0 + ex.right_shock_speed() * t_end;
  const double tail = 1.0 + (u_star - std::sqrt(5.0 / 3.0 * ex.p_star() / rho_l_star)) * t_end;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = res.x[i];
    if (!(x > 0.6 && x < 1.4)) continue;
    const State e = ex.sample((x - 1.0) / t_end);
    res.l1_rho += std::abs(res.rho[i] - e.rho);
    res.l1_v += std::abs(res.vx[i] - e.u);
    res.l1_p += std::abs(res.p[i] - e.p);
    ++res.n_measured;
    if (x > tail + 0.02 && x < contact - 0.03) {
      plateau += res.rho[i];
      res.plateau_p += res.p[i];
      res.plateau_entropy += g.entropy[i];
      ++n_plateau;
    }
  }
  res.l1_rho /= res.n_measured;
  res.l1_v /= res.n_measured;
  res.l1_p /= res.n_measured;
  if (n_plateau) {
    res.plateau_rho = plateau / n_plateau;
    res.plateau_p /= n_plateau;
    res.plateau_entropy /= n_plateau;
  }
  // The shock: the largest x in (1, 1.6) with rho above the mean of the post-shock and
  // right densities; the contact: the largest x in (1, shock) with rho above the mean of the
  // two star densities. Positions are the mean x of particles within a small window around
  // the crossing, h the mean h there.
  auto crossing = [&](double level, double x_lo, double x_hi, double& h_there) {
    double best = x_lo;
    for (std::size_t i = 0; i < n; ++i)
      if (res.x[i] > x_lo && res.x[i] < x_hi && res.rho[i] > level) best = std::max(best, res.x[i]);
    double hs = 0;
    int count = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (std::abs(res.x[i] - best) < 0.02) { hs += res.h[i]; ++count; }
    h_there = count ? hs / count : 0;
    return best;
  };
  res.shock_exact = shock;
  res.contact_exact = contact;
  res.shock_x = crossing(0.5 * (rho_r_star + 0.125), 1.0, 1.6, res.h_at_shock);
  res.contact_x = crossing(0.5 * (rho_l_star + rho_r_star), 1.0, res.shock_x - 0.01, res.h_at_contact);
  return res;
}

}  // namespace sod
