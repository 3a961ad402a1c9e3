// The three inner loops of the group walk, each a sum over one interaction list for one
// target, written so the compiler vectorises them over the list (16 floats per AVX-512
// register). Coordinates are single precision relative to the group's centre, so the
// rounding error of a separation is that of the separation, not of the absolute position;
// forces from these lists are accurate to ~1e-6 relative, far below the 1e-3 .. 1e-2 of the
// multipole truncation they sit beside. All sums exclude the factor G and the sign of the
// potential: acceleration += G * (ax, ay, az), potential -= G * phi.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace gcturb::gravity::kernels {

// Comparisons of non-negative floats (and +inf) through their bit patterns, which order
// like the values: integer compares vectorise on every SIMD target, where float compares
// (which may trap) keep the loop scalar on targets without masked arithmetic (AVX2).
inline std::int32_t order(float x) { return std::bit_cast<std::int32_t>(x); }

// The TreePM short-range factors S0..S3 (short_range.hpp), tabulated in r: value and slope
// per bin. Read only by the kernels instantiated with Split = true.
struct SplitTables {
  const float* value[4] = {};
  const float* slope[4] = {};
  float bins_per_length = 0;  // table bins per unit r
  float cut2 = 0;             // r_cut^2: beyond, every factor is 0
  int last_bin = 0;
};

// The factors at squared distance r2 (r = r2 / r): linear interpolation in the tables.
struct SplitAt {
  std::int32_t k;
  float frac;
  bool inside;
};
inline SplitAt split_at(float r, float r2, const SplitTables& t) {
  const bool inside = order(r2) <= order(t.cut2);
  const float x = r * t.bins_per_length;
  const float xc = order(x) < order(static_cast<float>(t.last_bin)) ? x : 0.0f;  // clamp (far entries: r huge)
  const auto k = static_cast<std::int32_t>(xc);
  return {k, xc - static_cast<float>(k), inside};
}
inline float split_factor(const SplitAt& a, const SplitTables& t, int c) {
  const float f = t.value[c][a.k] + a.frac * t.slope[c][a.k];
  return a.inside ? f : 0.0f;
}

struct Sums {
  float ax = 0, ay = 0, az = 0, phi = 0;
};

// Monopole sources (far particles, one-particle nodes, and nodes when quadrupoles are off):
// a = sum m d / r^3, phi = sum m / r with d = source - target. Never softened: the walk puts
// a source here only when it lies beyond both softening lengths of every target.
// Split: the TreePM short-range force (monopole potential x S0, force x S1).
template <bool Split = false>
inline Sums monopole_sum(int n, const float* __restrict x, const float* __restrict y,
                         const float* __restrict z, const float* __restrict m, float tx, float ty,
                         float tz, const SplitTables& split = {}) {
  float ax = 0, ay = 0, az = 0, phi = 0;
#pragma omp simd reduction(+ : ax, ay, az, phi)
  for (int j = 0; j < n; ++j) {
    const float dx = x[j] - tx, dy = y[j] - ty, dz = z[j] - tz;
    const float r2 = dx * dx + dy * dy + dz * dz;
    const float rinv = 1.0f / std::sqrt(r2);
    float mrinv = m[j] * rinv;
    float mr3 = mrinv * rinv * rinv;
    if constexpr (Split) {
      const SplitAt a = split_at(r2 * rinv, r2, split);
      mr3 *= split_factor(a, split, 1);
      mrinv *= split_factor(a, split, 0);
    }
    ax += mr3 * dx;
    ay += mr3 * dy;
    az += mr3 * dz;
    phi += mrinv;
  }
  return {ax, ay, az, phi};
}

// Nodes with quadrupoles (Springel et al. 2001, eq. 3; Q traceless about the com):
// phi = M/r + dQd/(2 r^5), a = M d/r^3 - Q d/r^5 + (5/2) (dQd) d / r^7, d = com - target.
// Split: the short-range multipole (short_range.hpp: S0 S1 S2 S3 on the four terms).
template <bool Split = false>
inline Sums quadrupole_sum(int n, const float* __restrict x, const float* __restrict y,
                           const float* __restrict z, const float* __restrict m,
                           const float* __restrict qxx, const float* __restrict qyy,
                           const float* __restrict qzz, const float* __restrict qxy,
                           const float* __restrict qxz, const float* __restrict qyz, float tx,
                           float ty, float tz, const SplitTables& split = {}) {
  float ax = 0, ay = 0, az = 0, phi = 0;
#pragma omp simd reduction(+ : ax, ay, az, phi)
  for (int j = 0; j < n; ++j) {
    const float dx = x[j] - tx, dy = y[j] - ty, dz = z[j] - tz;
    const float r2 = dx * dx + dy * dy + dz * dz;
    const float rinv = 1.0f / std::sqrt(r2);
    const float rinv2 = rinv * rinv;
    const float mrinv = m[j] * rinv;
    const float rinv5 = rinv2 * rinv2 * rinv;
    const float qdx = qxx[j] * dx + qxy[j] * dy + qxz[j] * dz;
    const float qdy = qxy[j] * dx + qyy[j] * dy + qyz[j] * dz;
    const float qdz = qxz[j] * dx + qyz[j] * dy + qzz[j] * dz;
    const float dqd = dx * qdx + dy * qdy + dz * qdz;
    float s0 = 1.0f, s1 = 1.0f, s2 = 1.0f, s3 = 1.0f;
    if constexpr (Split) {
      const SplitAt a = split_at(r2 * rinv, r2, split);
      s0 = split_factor(a, split, 0);
      s1 = split_factor(a, split, 1);
      s2 = split_factor(a, split, 2);
      s3 = split_factor(a, split, 3);
    }
    const float radial = s1 * mrinv * rinv2 + s3 * 2.5f * dqd * rinv5 * rinv2;
    const float qfac = s2 * rinv5;
    ax += radial * dx - qfac * qdx;
    ay += radial * dy - qfac * qdy;
    az += radial * dz - qfac * qdz;
    phi += s0 * mrinv + s2 * 0.5f * dqd * rinv5;
  }
  return {ax, ay, az, phi};
}

// Near particles with Gadget-2's spline softening (softening.hpp; Springel 2005 eq. 4),
// pair support h = max(h_target, h_source) so the pair force is antisymmetric. The list
// holds h and 1/h of each source (1/h = inf for h = 0), so the kernel needs one square
// root and one division per pair. The target itself (index == self) is skipped; a
// coincident distinct particle gives no force and the softened potential -G m 2.8/h
// (zero when h = 0). Split: the softened force x S1 and potential x S0 (Gadget-2's TreePM
// does the same: h << r_s, where the factors are ~1).
template <bool Split = false>
inline Sums softened_sum(int n, const float* __restrict x, const float* __restrict y,
                         const float* __restrict z, const float* __restrict m,
                         const float* __restrict h, const float* __restrict hinv_source,
                         const std::int32_t* __restrict index, float tx, float ty, float tz,
                         float target_h, float target_hinv, std::int32_t self,
                         const SplitTables& split = {}) {
  float ax = 0, ay = 0, az = 0, phi = 0;
#pragma omp simd reduction(+ : ax, ay, az, phi)
  for (int j = 0; j < n; ++j) {
    // Every quantity is computed unconditionally and the pieces are chosen by selects at
    // the end (a conditionally evaluated operation also keeps AVX2 loops scalar); values
    // of unused pieces (inf, NaN) are discarded. All compared values are >= 0.
    const float dx = x[j] - tx, dy = y[j] - ty, dz = z[j] - tz;
    const float r2 = dx * dx + dy * dy + dz * dz;
    const bool apart = order(r2) > 0;
    const float rinv_any = 1.0f / std::sqrt(apart ? r2 : 1.0f);
    const float rinv = apart ? rinv_any : 0.0f;
    const float r = r2 * rinv;
    const float hp = order(h[j]) > order(target_h) ? h[j] : target_h;
    const float hinv = order(hinv_source[j]) < order(target_hinv) ? hinv_source[j] : target_hinv;  // 1 / hp
    const bool inside = order(r) < order(hp);
    const float hinv_in = inside ? hinv : 0.0f;  // finite wherever it is used
    const float u = r * hinv_in, u2 = u * u;
    const float hinv3 = hinv_in * hinv_in * hinv_in;
    // inner (u < 0.5) and outer (0.5 <= u < 1) pieces of the kernel; 1/u = hp / r
    const float f_in = hinv3 * (10.666666666667f + u2 * (32.0f * u - 38.4f));
    const float w_in = -hinv_in * (-2.8f + u2 * (5.333333333333f + u2 * (6.4f * u - 9.6f)));
    const float uinv = hp * rinv;
    const float f_out = hinv3 * (21.333333333333f - 48.0f * u + 38.4f * u2 - 10.666666666667f * u2 * u -
                                 0.066666666667f * uinv * uinv * uinv);
    const float w_out = -hinv_in * (-3.2f + 0.066666666667f * uinv +
                                    u2 * (10.666666666667f + u * (-16.0f + u * (9.6f - 2.133333333333f * u))));
    const float f_newton = rinv * rinv * rinv;
    const bool inner = order(u) < order(0.5f);
    const float f_soft = inner ? f_in : f_out;
    const float w_soft = inner ? w_in : w_out;
    float f = inside ? f_soft : f_newton;
    float w = inside ? w_soft : rinv;
    if constexpr (Split) {
      const SplitAt a = split_at(r, r2, split);
      f *= split_factor(a, split, 1);
      w *= split_factor(a, split, 0);
    }
    const float mass_j = m[j];
    const float mj = index[j] == self ? 0.0f : mass_j;
    const float mf = mj * f;
    ax += mf * dx;
    ay += mf * dy;
    az += mf * dz;
    phi += mj * w;
  }
  return {ax, ay, az, phi};
}

}  // namespace gcturb::gravity::kernels
