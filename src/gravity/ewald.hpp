// Periodic gravity by Ewald summation (Ewald 1921; Hernquist, Bouchet & Suto 1991, eqs. 2.8-2.9):
// the reference against which TreePM's periodic force is tested. For a box of sides
// L_x L_y L_z (volume V) and splitting parameter alpha, the potential of a unit mass at
// separation x is -psi(x), with
//   psi(x) = sum_n erfc(alpha |x - n L|) / |x - n L|
//          + (4 pi / V) sum_{k != 0} exp(-k^2 / 4 alpha^2) / k^2 cos(k . x) - pi / (alpha^2 V),
// k = 2 pi (i / L_x, j / L_y, l / L_z); the zero of potential makes psi average to zero over
// the box. The acceleration of a target at separation x is -G m grad psi:
//   -(x_n / |x_n|^3) [erfc(alpha r) + 2 alpha r / sqrt(pi) exp(-alpha^2 r^2)] per image and
//   -(4 pi / V) sum_k k exp(-k^2 / 4 alpha^2) / k^2 sin(k . x).
// The k sum goes through structure factors (O(N K)); the real-space sum through the images
// within 3.6 / alpha (erfc < 5e-7 beyond). A particle feels its own images, not itself.
// Pairs closer than their spline support max(h_i, h_j) get Gadget-2's softened force for the
// nearest image instead of the Newtonian one (softening.hpp).
#pragma once

#include <span>
#include <vector>

#include "core/vec3.hpp"

namespace gcturb::gravity {

struct EwaldField {
  std::vector<Vec3> acceleration;
  std::vector<double> potential;
};

// O(N^2) Ewald sum of N particles in the periodic box `period` (all sides > 0); positions
// anywhere (they are wrapped). spline_support: h per particle (may be empty: no softening).
EwaldField ewald_summation(std::span<const Vec3> position, std::span<const double> mass,
                           std::span<const double> spline_support, const Vec3& period, double G);

}  // namespace gcturb::gravity
