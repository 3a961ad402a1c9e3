// Stable LSD radix sort of (key, index) pairs by key, for the Morton orders of the trees
// (gravity/octree.cpp, sph/neighbour_tree.cpp): 11-bit digits, a pass skipped when its digit
// is the same for every key. On `threads` OpenMP threads each pass counts the digits of
// contiguous ranges and scatters them in (digit, range) order, which is the order the
// one-thread stable sort gives: the result does not depend on the thread count.
#pragma once

#include <omp.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace gcturb {

// keys_tmp, index_tmp: working space (resized here). key_bits: the keys are below 2^key_bits.
inline void radix_sort_by_key(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& index,
                              std::vector<std::uint64_t>& keys_tmp, std::vector<std::uint32_t>& index_tmp,
                              int threads = 1, int key_bits = 64) {
  constexpr int kBits = 11, kBuckets = 1 << kBits;
  const std::size_t n = keys.size();
  keys_tmp.resize(n);
  index_tmp.resize(n);
  if (n < 2) return;
  // below ~64k pairs a pass is too short to share
  const int parts = static_cast<int>(std::clamp<std::size_t>(static_cast<std::size_t>(std::max(threads, 1)), 1,
                                                             n / 65536 + 1));
  std::vector<std::array<std::uint32_t, kBuckets>> count(static_cast<std::size_t>(parts));
  const int passes = (key_bits + kBits - 1) / kBits;
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = pass * kBits;
    const auto digit = [&](std::uint64_t k) { return static_cast<std::size_t>((k >> shift) & (kBuckets - 1)); };
    bool constant = false;
    const auto sort_part = [&](int p, bool counting) {
      const std::size_t b = n * static_cast<std::size_t>(p) / static_cast<std::size_t>(parts),
                        e = n * static_cast<std::size_t>(p + 1) / static_cast<std::size_t>(parts);
      auto& c = count[static_cast<std::size_t>(p)];
      if (counting) {
        c.fill(0);
        for (std::size_t i = b; i < e; ++i) ++c[digit(keys[i])];
        return;
      }
      for (std::size_t i = b; i < e; ++i) {
        const std::uint32_t dst = c[digit(keys[i])]++;
        keys_tmp[dst] = keys[i];
        index_tmp[dst] = index[i];
      }
    };
    // the offsets: digit by digit, the ranges in order
    const auto offsets = [&] {
      std::uint32_t sum = 0;
      std::uint64_t first_digit_total = 0;
      for (const auto& c : count) first_digit_total += c[digit(keys[0])];
      constant = first_digit_total == n;
      for (std::size_t d = 0; d < kBuckets; ++d)
        for (auto& c : count) {
          const std::uint32_t t = c[d];
          c[d] = sum;
          sum += t;
        }
    };
    if (parts == 1) {
      sort_part(0, true);
      offsets();
      if (!constant) sort_part(0, false);
    } else {
#pragma omp parallel num_threads(parts)
      {  // (OpenMP may give fewer threads than asked for: each takes every so many parts)
        const int t = omp_get_thread_num(), stride = omp_get_num_threads();
        for (int p = t; p < parts; p += stride) sort_part(p, true);
#pragma omp barrier
#pragma omp single
        offsets();
        if (!constant)
          for (int p = t; p < parts; p += stride) sort_part(p, false);
      }
    }
    if (constant) continue;
    keys.swap(keys_tmp);
    index.swap(index_tmp);
  }
}

// After the sort: each run of equal keys (rare: one finest cell of the Morton grid) in the
// order of id[index], then of index, so that the order does not depend on the input order.
inline void order_equal_keys_by_id(const std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& index,
                                   std::span<const std::uint64_t> id) {
  const std::size_t n = keys.size();
  for (std::size_t b = 0, e = 0; b < n; b = e) {
    for (e = b + 1; e < n && keys[e] == keys[b]; ++e) {}
    if (e - b > 1)
      std::sort(index.begin() + static_cast<std::ptrdiff_t>(b), index.begin() + static_cast<std::ptrdiff_t>(e),
                [&](std::uint32_t x, std::uint32_t y) { return id[x] != id[y] ? id[x] < id[y] : x < y; });
  }
}

}  // namespace gcturb
