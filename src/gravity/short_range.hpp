// The short-range part of the TreePM force split (Springel 2005 §2.2, eqs. 20-21; Bagla
// 2002): with r_s the split scale (ASMTH mesh cells) and u = r / (2 r_s), the mesh carries
// the potential -G m erf(u)/r and the tree the rest,
//   phi_short(r) = -G m erfc(u) / r,
//   a_short(r)   = -G m x / r^3 [erfc(u) + 2u/sqrt(pi) exp(-u^2)]       (eq. 21),
// cut off at r_cut = RCUT x r_s (where the force factor is 1.7% for RCUT 4.5, Gadget-2's
// default: the largest pair-force error of the split, just beyond the cut).
//
// The tree also uses quadrupoles, which need the higher derivatives of psi(r) = erfc(u)/r.
// With D_n = (1/r d/dr)^n psi and P = 2u/sqrt(pi) exp(-u^2), one finds
//   D1 = -S1/r^3, D2 = 3 S2/r^5, D3 = -15 S3/r^7 with
//   S0 = erfc(u), S1 = S0 + P, S2 = S1 + (2/3) u^2 P, S3 = S2 + (4/15) u^4 P,
// and the Newtonian multipole formulas (Springel et al. 2001 eq. 3) hold with the monopole
// potential x S0, the monopole force x S1, the Q d / r^5 terms x S2 and the (dQd) d / r^7
// term x S3 (all factors 1 at r << r_s).
//
// The factors are tabulated in r (as Gadget-2's shortrange_table) so that the vectorised
// pair loops read them with gathers: linear interpolation on kBins bins over [0, r_cut]
// is accurate to ~1e-6, far below the tree's truncation error.
#pragma once

#include <cmath>
#include <vector>

namespace gcturb::gravity {

struct ForceSplit {
  double scale = 0;  // r_s in length units; 0: no split (the plain tree)
  double cut = 0;    // r_cut: no short-range force beyond it
  bool on() const { return scale > 0; }
};

// S0..S3 of the header at u = r / (2 r_s).
struct ShortRangeFactors {
  double s0, s1, s2, s3;
};
inline ShortRangeFactors short_range_factors(double r, double scale) {
  const double u = 0.5 * r / scale, u2 = u * u;
  const double s0 = std::erfc(u);
  const double p = 2.0 * u / std::sqrt(M_PI) * std::exp(-u2);
  const double s1 = s0 + p, s2 = s1 + (2.0 / 3.0) * u2 * p, s3 = s2 + (4.0 / 15.0) * u2 * u2 * p;
  return {s0, s1, s2, s3};
}

// The tables the pair kernels read: value at bin k and slope to bin k + 1, per factor.
class ShortRangeTable {
 public:
  static constexpr int kBins = 1024;
  ShortRangeTable() = default;
  explicit ShortRangeTable(const ForceSplit& split) {
    if (!split.on()) return;
    bins_per_length = static_cast<float>(kBins / split.cut);
    cut2 = static_cast<float>(split.cut * split.cut);
    for (auto& t : value) t.resize(kBins + 1);
    for (auto& t : slope) t.resize(kBins + 1);
    double prev[4] = {};
    for (int k = 0; k <= kBins + 1; ++k) {
      const ShortRangeFactors f = short_range_factors(k * split.cut / kBins, split.scale);
      const double now[4] = {f.s0, f.s1, f.s2, f.s3};
      for (int c = 0; c < 4; ++c) {
        if (k <= kBins) value[c][k] = static_cast<float>(now[c]);
        if (k > 0) slope[c][k - 1] = static_cast<float>(now[c] - prev[c]);
        prev[c] = now[c];
      }
    }
  }
  std::vector<float> value[4], slope[4];
  float bins_per_length = 0;
  float cut2 = 0;
};

}  // namespace gcturb::gravity
