// The SIMD layer of the SPH passes; nothing else in them names a vector instruction.
// - Vd: arithmetic over candidate and pair lists (sums of kernels, forces), with
//   std::experimental::simd (libstdc++, GCC >= 11) at the build's native width (8 doubles
//   with AVX-512, 4 with AVX2, 2 with SSE). Plain loops over std::sqrt do not vectorise under
//   the default -fmath-errno (the libm call may set errno), and sums do not without
//   -ffast-math; written with these types they do, with IEEE results. select() and the
//   kernels' shape functions are written once for double and for Vd.
// - D8, U8 and Lanes: the selection kernels with AVX-512 (below; kBlocks).
// The gravity pair loops (gravity/interaction_kernels.hpp) are plain single-precision
// arithmetic over arrays, which the compiler vectorises on every target from `omp simd`
// loops; they need neither.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <experimental/simd>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace gcturb::sph::simd {

namespace stdx = std::experimental;
using Vd = stdx::native_simd<double>;
using Md = Vd::mask_type;
inline constexpr int kWidth = static_cast<int>(Vd::size());

inline Vd load(const double* p) { return Vd(p, stdx::element_aligned); }
inline void store(const Vd& v, double* p) { v.copy_to(p, stdx::element_aligned); }

constexpr double select(bool m, double a, double b) { return m ? a : b; }
[[gnu::always_inline]] inline Vd select(const Md& m, const Vd& a, const Vd& b) {
  Vd r = b;
  stdx::where(m, r) = a;
  return r;
}
[[gnu::always_inline]] inline double sqrt(double x) { return std::sqrt(x); }
// GCC 12's _mm512_undefined_pd() (behind stdx::sqrt with AVX-512) self-initialises a
// variable on purpose and trips -Wmaybe-uninitialized once inlined; the value is never read.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
[[gnu::always_inline]] inline Vd sqrt(const Vd& x) { return stdx::sqrt(x); }
#pragma GCC diagnostic pop
inline double sum(double x) { return x; }
inline double sum(const Vd& x) { return stdx::reduce(x); }
inline double max_of(const Vd& x) { return stdx::hmax(x); }

// --- Eight lanes and a bit mask: the selection kernels --------------------------------------
// The neighbour search and the partner lists pick entries out of arrays (compare, compress,
// gather), which compilers do not vectorise from plain loops. With AVX-512 they run on these
// blocks: eight doubles (D8) or 32-bit indices (U8) and a mask with bit l for lane l, each
// block a register and a compress one instruction (the register form: the memory form is slow
// on AMD Zen 4). Without, the blocks are arrays of eight worked lane by lane, with the same
// operations per lane in the same order.
using Lanes = std::uint32_t;
inline constexpr std::size_t kBlock = 8;
constexpr Lanes first_lanes(std::size_t n) { return n >= kBlock ? 0xffu : (1u << n) - 1; }
inline std::size_t count(Lanes m) { return static_cast<std::size_t>(std::popcount(m)); }

// An output of the several-block store_selected below: a block and where its selected lanes go.
template <class T, class B> struct Into {
  T* out;
  const B& block;
};
#if defined(__AVX512F__) && defined(__AVX512VL__)
inline constexpr bool kBlocks = true;
struct D8 {
  __m512d v;
};
struct U8 {
  __m256i v;
};
inline __mmask8 mask8(Lanes m) { return static_cast<__mmask8>(m); }
inline D8 splat(double a) { return {_mm512_set1_pd(a)}; }
inline U8 splat(std::uint32_t a) { return {_mm256_set1_epi32(static_cast<int>(a))}; }
// Lanes outside `valid` are 0 and their memory is not read.
inline D8 load(const double* p, Lanes valid) { return {_mm512_maskz_loadu_pd(mask8(valid), p)}; }
inline U8 load(const std::uint32_t* p, Lanes valid) { return {_mm256_maskz_loadu_epi32(mask8(valid), p)}; }
// base[index[l]] for the lanes of m, 0 elsewhere.
inline D8 gather(const double* base, const U8& index, Lanes m) {
  return {_mm512_mask_i32gather_pd(_mm512_setzero_pd(), mask8(m), index.v, base, 8)};
}
inline U8 iota(std::uint32_t first) {
  return {_mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(first)), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))};
}
inline D8 operator+(const D8& a, const D8& b) { return {_mm512_add_pd(a.v, b.v)}; }
inline D8 operator-(const D8& a, const D8& b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline D8 operator*(const D8& a, const D8& b) { return {_mm512_mul_pd(a.v, b.v)}; }
// a > b ? a : b. _mm512_max_pd's undefined pass-through value trips GCC 12 as sqrt's does (above).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
inline D8 max(const D8& a, const D8& b) { return {_mm512_max_pd(a.v, b.v)}; }
#pragma GCC diagnostic pop
inline U8 operator+(const U8& a, const U8& b) { return {_mm256_add_epi32(a.v, b.v)}; }
inline U8 operator-(const U8& a, const U8& b) { return {_mm256_sub_epi32(a.v, b.v)}; }
inline U8 operator&(const U8& a, const U8& b) { return {_mm256_and_si256(a.v, b.v)}; }
inline U8 operator|(const U8& a, const U8& b) { return {_mm256_or_si256(a.v, b.v)}; }
template <int Bits> U8 shift_left(const U8& a) { return {_mm256_slli_epi32(a.v, Bits)}; }
template <int Bits> U8 shift_right(const U8& a) { return {_mm256_srli_epi32(a.v, Bits)}; }
// Comparisons: the lanes of `within` where they hold.
inline Lanes less(const D8& a, const D8& b, Lanes within) { return _mm512_mask_cmp_pd_mask(mask8(within), a.v, b.v, _CMP_LT_OQ); }
inline Lanes less_equal(const D8& a, const D8& b, Lanes within) {
  return _mm512_mask_cmp_pd_mask(mask8(within), a.v, b.v, _CMP_LE_OQ);
}
inline Lanes greater_equal(const D8& a, const D8& b, Lanes within) {
  return _mm512_mask_cmp_pd_mask(mask8(within), a.v, b.v, _CMP_GE_OQ);
}
inline Lanes below(const U8& a, const U8& b, Lanes within) { return _mm256_mask_cmplt_epu32_mask(mask8(within), a.v, b.v); }
inline Lanes not_equal(const U8& a, const U8& b, Lanes within) { return _mm256_mask_cmpneq_epu32_mask(mask8(within), a.v, b.v); }
// The lanes of m, in order, to out[0, count(m)); out must have room for eight.
inline std::size_t store_selected(double* out, Lanes m, const D8& a) {
  _mm512_storeu_pd(out, _mm512_maskz_compress_pd(mask8(m), a.v));
  return count(m);
}
inline std::size_t store_selected(std::uint32_t* out, Lanes m, const U8& a) {
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out), _mm256_maskz_compress_epi32(mask8(m), a.v));
  return count(m);
}
#else
// Worked lane by lane, the blocks are slower than the kernels' own scalar loops (the SPH passes
// 11% slower for x86-64-v2, 18% for x86-64-v3, measured), so the kernels take those where
// kBlocks is false; this side keeps the one kernel source compiling, and is tested, on every target.
inline constexpr bool kBlocks = false;
struct D8 {
  double v[kBlock];
};
struct U8 {
  std::uint32_t v[kBlock];
};
template <class B, class F> inline B lanewise(F f) {
  B r;
  for (std::size_t l = 0; l < kBlock; ++l) r.v[l] = f(l);
  return r;
}
template <class F> inline Lanes lanes_where(Lanes within, F f) {
  Lanes r = 0;
  for (std::size_t l = 0; l < kBlock; ++l) r |= static_cast<Lanes>(f(l)) << l;
  return r & within;
}
inline bool has_lane(Lanes m, std::size_t l) { return (m >> l) & 1u; }
inline D8 splat(double a) { return lanewise<D8>([&](std::size_t) { return a; }); }
inline U8 splat(std::uint32_t a) { return lanewise<U8>([&](std::size_t) { return a; }); }
inline D8 load(const double* p, Lanes valid) {
  return lanewise<D8>([&](std::size_t l) { return has_lane(valid, l) ? p[l] : 0.0; });
}
inline U8 load(const std::uint32_t* p, Lanes valid) {
  return lanewise<U8>([&](std::size_t l) { return has_lane(valid, l) ? p[l] : 0u; });
}
inline D8 gather(const double* base, const U8& index, Lanes m) {
  return lanewise<D8>([&](std::size_t l) { return has_lane(m, l) ? base[index.v[l]] : 0.0; });
}
inline U8 iota(std::uint32_t first) {
  return lanewise<U8>([&](std::size_t l) { return first + static_cast<std::uint32_t>(l); });
}
inline D8 operator+(const D8& a, const D8& b) { return lanewise<D8>([&](std::size_t l) { return a.v[l] + b.v[l]; }); }
inline D8 operator-(const D8& a, const D8& b) { return lanewise<D8>([&](std::size_t l) { return a.v[l] - b.v[l]; }); }
inline D8 operator*(const D8& a, const D8& b) { return lanewise<D8>([&](std::size_t l) { return a.v[l] * b.v[l]; }); }
inline D8 max(const D8& a, const D8& b) {
  return lanewise<D8>([&](std::size_t l) { return a.v[l] > b.v[l] ? a.v[l] : b.v[l]; });
}
inline U8 operator+(const U8& a, const U8& b) { return lanewise<U8>([&](std::size_t l) { return a.v[l] + b.v[l]; }); }
inline U8 operator-(const U8& a, const U8& b) { return lanewise<U8>([&](std::size_t l) { return a.v[l] - b.v[l]; }); }
inline U8 operator&(const U8& a, const U8& b) { return lanewise<U8>([&](std::size_t l) { return a.v[l] & b.v[l]; }); }
inline U8 operator|(const U8& a, const U8& b) { return lanewise<U8>([&](std::size_t l) { return a.v[l] | b.v[l]; }); }
template <int Bits> U8 shift_left(const U8& a) {
  return lanewise<U8>([&](std::size_t l) { return a.v[l] << Bits; });
}
template <int Bits> U8 shift_right(const U8& a) {
  return lanewise<U8>([&](std::size_t l) { return a.v[l] >> Bits; });
}
inline Lanes less(const D8& a, const D8& b, Lanes within) {
  return lanes_where(within, [&](std::size_t l) { return a.v[l] < b.v[l]; });
}
inline Lanes less_equal(const D8& a, const D8& b, Lanes within) {
  return lanes_where(within, [&](std::size_t l) { return a.v[l] <= b.v[l]; });
}
inline Lanes greater_equal(const D8& a, const D8& b, Lanes within) {
  return lanes_where(within, [&](std::size_t l) { return a.v[l] >= b.v[l]; });
}
inline Lanes below(const U8& a, const U8& b, Lanes within) {
  return lanes_where(within, [&](std::size_t l) { return a.v[l] < b.v[l]; });
}
inline Lanes not_equal(const U8& a, const U8& b, Lanes within) {
  return lanes_where(within, [&](std::size_t l) { return a.v[l] != b.v[l]; });
}
// Branch-free: every lane is written, the position advances over the selected ones.
template <class T, class B> inline std::size_t store_selected_lanes(T* out, Lanes m, const B& a) {
  std::size_t kept = 0;
  for (std::size_t l = 0; l < kBlock; ++l) {
    out[kept] = a.v[l];
    kept += has_lane(m, l);
  }
  return kept;
}
inline std::size_t store_selected(double* out, Lanes m, const D8& a) { return store_selected_lanes(out, m, a); }
inline std::size_t store_selected(std::uint32_t* out, Lanes m, const U8& a) { return store_selected_lanes(out, m, a); }
#endif

// Several blocks under one mask: store_selected(m, into(out, block), ...), a compress each.
template <class... Into> inline std::size_t store_selected(Lanes m, const Into&... outputs) {
  (store_selected(outputs.out, m, outputs.block), ...);
  return count(m);
}
inline Into<double, D8> into(double* out, const D8& block) { return {out, block}; }
inline Into<std::uint32_t, U8> into(std::uint32_t* out, const U8& block) { return {out, block}; }

// |d|^2 summed as dx^2 + dy^2 + dz^2 in this order, the form every SPH pass uses.
inline D8 norm2(const D8& dx, const D8& dy, const D8& dz) { return dx * dx + dy * dy + dz * dz; }

// Writes the entries k < n of `packed` with r2[k] < r2_max and packed[k] != skip, in order,
// to out (which must have room for n + 8 entries); returns how many.
inline std::size_t compact_within(const std::uint32_t* __restrict packed, const double* __restrict r2, std::size_t n,
                                  double r2_max, std::uint32_t skip, std::uint32_t* __restrict out) {
  std::size_t kept = 0;
  if constexpr (kBlocks) {
    const D8 limit = splat(r2_max);
    const U8 skip8 = splat(skip);
    for (std::size_t k = 0; k < n; k += kBlock) {
      const Lanes valid = first_lanes(n - k);
      const U8 p = load(packed + k, valid);
      kept += store_selected(out + kept, less(load(r2 + k, valid), limit, valid) & not_equal(p, skip8, valid), p);
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) {  // branch-free
      out[kept] = packed[k];
      kept += (r2[k] < r2_max) & (packed[k] != skip);
    }
  }
  return kept;
}

}  // namespace gcturb::sph::simd
