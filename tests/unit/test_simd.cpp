// The selection primitives of the SIMD layer (sph/simd.hpp) against plain scalar loops, bit
// for bit, at every tail length. make test runs this binary twice: from the native build
// (AVX-512 registers where the machine has them) and from the x86-64-v2 build (the plain
// form), so both forms are held to the same scalar answers.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <random>
#include <vector>

#include "sph/simd.hpp"

namespace {

using namespace gcturb::sph::simd;

std::uint64_t bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// Random multiples of 1/16 in [-2, 2] with ties, signed zeros and repeated values, so that <,
// <= and >= differ. Their sums and products are exact, so the answers do not depend on
// whether the compiler fuses a multiply and an add (GCC does where the target has FMA, in
// the kernels and in the loops here alike); the layer's own order of operations is what the
// kernels rely on, and what this checks.
std::vector<double> sample(std::size_t n, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> pick(0, 9), sixteenths(-32, 32);
  std::vector<double> v(n);
  for (double& x : v) {
    const int c = pick(rng);
    x = c == 0 ? 0.0 : c == 1 ? -0.0 : c == 2 ? 1.0 : sixteenths(rng) / 16.0;
  }
  return v;
}

struct Lists {
  std::vector<double> a, b;
  std::vector<std::uint32_t> u;
};

Lists lists(std::size_t n, std::mt19937_64& rng) {
  Lists l{sample(n, rng), sample(n, rng), std::vector<std::uint32_t>(n)};
  for (std::uint32_t& x : l.u) x = static_cast<std::uint32_t>(rng() % 12);  // ties with the bounds below
  return l;
}

// The lanes of a block that passed, as read back from a compress (the rest is padding).
std::vector<double> stored(Lanes m, const D8& a) {
  std::vector<double> out(kBlock);
  out.resize(store_selected(out.data(), m, a));
  return out;
}
std::vector<std::uint32_t> stored(Lanes m, const U8& a) {
  std::vector<std::uint32_t> out(kBlock);
  out.resize(store_selected(out.data(), m, a));
  return out;
}

TEST(SimdLayer, BlockOperationsMatchPlainLoopsAtEveryTail) {
  std::mt19937_64 rng(7);
  for (std::size_t n = 0; n <= 3 * kBlock + 1; ++n) {
    const Lists l = lists(n, rng);
    const D8 bound = splat(0.25);
    for (std::size_t k = 0; k < n; k += kBlock) {
      const Lanes valid = first_lanes(n - k);
      ASSERT_EQ(count(valid), std::min(kBlock, n - k));
      const D8 a = load(&l.a[k], valid), b = load(&l.b[k], valid);
      const U8 u = load(&l.u[k], valid);
      std::vector<double> want_a, want_sum, want_diff, want_prod, want_max, want_norm;
      std::vector<std::uint32_t> want_u, want_iota, want_or, want_shift;
      Lanes lt = 0, le = 0, ge = 0, lo = 0, ne = 0;
      for (std::size_t q = 0; q < kBlock; ++q) {
        if (!(valid >> q & 1)) continue;
        const double x = l.a[k + q], y = l.b[k + q];
        const std::uint32_t v = l.u[k + q];
        want_a.push_back(x);
        want_sum.push_back(x + y);
        want_diff.push_back(x - y);
        want_prod.push_back(x * y);
        want_max.push_back(x > y ? x : y);
        want_norm.push_back(x * x + y * y + (x - y) * (x - y));
        want_u.push_back(v);
        want_iota.push_back(static_cast<std::uint32_t>(k + q));
        want_or.push_back(((v & 6u) | 1u) + v - 1u);
        want_shift.push_back((v << 27) >> 25);
        lt |= static_cast<Lanes>(x < 0.25) << q;
        le |= static_cast<Lanes>(x <= y) << q;
        ge |= static_cast<Lanes>(x >= y) << q;
        lo |= static_cast<Lanes>(v < 5u) << q;
        ne |= static_cast<Lanes>(v != 3u) << q;
      }
      EXPECT_EQ(less(a, bound, valid), lt) << "n " << n << " k " << k;
      EXPECT_EQ(less_equal(a, b, valid), le);
      EXPECT_EQ(greater_equal(a, b, valid), ge);
      EXPECT_EQ(below(u, splat(5u), valid), lo);
      EXPECT_EQ(not_equal(u, splat(3u), valid), ne);
      const auto same_bits = [](const std::vector<double>& got, const std::vector<double>& want) {
        if (got.size() != want.size()) return false;
        for (std::size_t q = 0; q < got.size(); ++q)
          if (bits(got[q]) != bits(want[q])) return false;
        return true;
      };
      EXPECT_TRUE(same_bits(stored(valid, a), want_a)) << "load/compress, n " << n << " k " << k;
      EXPECT_TRUE(same_bits(stored(valid, a + b), want_sum));
      EXPECT_TRUE(same_bits(stored(valid, a - b), want_diff));
      EXPECT_TRUE(same_bits(stored(valid, a * b), want_prod));
      EXPECT_TRUE(same_bits(stored(valid, max(a, b)), want_max)) << "max keeps b on ties and signed zeros";
      EXPECT_TRUE(same_bits(stored(valid, norm2(a, b, a - b)), want_norm));
      EXPECT_EQ(stored(valid, u), want_u);
      EXPECT_EQ(stored(valid, iota(static_cast<std::uint32_t>(k))), want_iota);
      EXPECT_EQ(stored(valid, ((u & splat(6u)) | splat(1u)) + u - splat(1u)), want_or);
      EXPECT_EQ(stored(valid, shift_right<25>(shift_left<27>(u))), want_shift);
      // Lanes outside `valid` load as 0 (kernels rely on it for gathers' indices).
      std::vector<std::uint32_t> all(kBlock);
      store_selected(all.data(), first_lanes(kBlock), u);
      for (std::size_t q = count(valid); q < kBlock; ++q) EXPECT_EQ(all[q], 0u) << "lane " << q << " of a tail";
    }
  }
}

TEST(SimdLayer, GatherReadsOnlyTheMaskedLanes) {
  std::mt19937_64 rng(11);
  const std::vector<double> base = sample(40, rng);
  std::vector<std::uint32_t> index(kBlock);
  for (int trial = 0; trial < 200; ++trial) {
    for (auto& i : index) i = static_cast<std::uint32_t>(rng() % base.size());
    const Lanes m = static_cast<Lanes>(rng() & 0xff);
    std::vector<double> all(kBlock);
    store_selected(all.data(), first_lanes(kBlock), gather(base.data(), load(index.data(), first_lanes(kBlock)), m));
    for (std::size_t q = 0; q < kBlock; ++q)
      EXPECT_EQ(bits(all[q]), bits((m >> q & 1) ? base[index[q]] : 0.0)) << "trial " << trial << " lane " << q;
  }
}

TEST(SimdLayer, SeveralBlocksUnderOneMaskAsEachAlone) {
  std::mt19937_64 rng(5);
  const Lists l = lists(kBlock, rng);
  const D8 a = load(l.a.data(), first_lanes(kBlock));
  const U8 u = load(l.u.data(), first_lanes(kBlock));
  for (Lanes m = 0; m <= first_lanes(kBlock); ++m) {
    std::vector<double> a_one(kBlock), a_both(kBlock);
    std::vector<std::uint32_t> u_one(kBlock), u_both(kBlock);
    const std::size_t n = store_selected(a_one.data(), m, a);
    ASSERT_EQ(store_selected(u_one.data(), m, u), n);
    ASSERT_EQ(store_selected(m, into(a_both.data(), a), into(u_both.data(), u)), n) << "mask " << m;
    for (std::size_t q = 0; q < n; ++q) {
      EXPECT_EQ(bits(a_both[q]), bits(a_one[q])) << "mask " << m << " entry " << q;
      EXPECT_EQ(u_both[q], u_one[q]) << "mask " << m << " entry " << q;
    }
  }
}

TEST(SimdLayer, CompactWithinMatchesAPlainLoop) {
  std::mt19937_64 rng(3);
  for (std::size_t n = 0; n <= 45; ++n) {
    const Lists l = lists(n, rng);
    std::vector<double> r2(n);
    for (std::size_t k = 0; k < n; ++k) r2[k] = l.a[k] * l.a[k];
    const double r2_max = 1.0;  // ties: entries with a = +-1
    const std::uint32_t skip = 4;
    std::vector<std::uint32_t> want;
    for (std::size_t k = 0; k < n; ++k)
      if (r2[k] < r2_max && l.u[k] != skip) want.push_back(l.u[k]);
    std::vector<std::uint32_t> got(n + kBlock);
    got.resize(compact_within(l.u.data(), r2.data(), n, r2_max, skip, got.data()));
    EXPECT_EQ(got, want) << "n " << n;
  }
}

}  // namespace
