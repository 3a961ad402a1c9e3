// Philox4x32-10, the counter-based random number generator of Salmon et al. (2011, "Parallel
// random numbers: as easy as 1, 2, 3", SC'11). A draw is a pure function of (key, counter):
// every rank computes the same number for the same counter without communication and without
// drawing the numbers it does not need, which is what makes the turbulence driving
// independent of the rank count (all random draws come from one stream that does not depend
// on the number of ranks). Checked against the Random123 known-answer vectors in
// tests/unit/test_turbulence_random.cpp.
#pragma once

#include <array>
#include <cstdint>

namespace gcturb::turbulence {

using PhiloxCounter = std::array<std::uint32_t, 4>;
using PhiloxKey = std::array<std::uint32_t, 2>;

// The ten rounds of Philox4x32 (Salmon et al. 2011, §4.2; constants from Random123).
constexpr PhiloxCounter philox4x32_10(PhiloxCounter c, PhiloxKey k) {
  constexpr std::uint64_t M0 = 0xD2511F53u, M1 = 0xCD9E8D57u;
  constexpr std::uint32_t W0 = 0x9E3779B9u, W1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    if (round > 0) {  // the key schedule: bump before every round but the first
      k[0] += W0;
      k[1] += W1;
    }
    const std::uint64_t p0 = M0 * c[0];
    const std::uint64_t p1 = M1 * c[2];
    c = {static_cast<std::uint32_t>(p1 >> 32) ^ c[1] ^ k[0], static_cast<std::uint32_t>(p1),
         static_cast<std::uint32_t>(p0 >> 32) ^ c[3] ^ k[1], static_cast<std::uint32_t>(p0)};
  }
  return c;
}

// The random streams gcturb draws from, one counter word each, so that the draws of one
// purpose never coincide with those of another under the same seed.
enum class RandomStream : std::uint32_t {
  CubeMode = 0x1000,      // + velocity component: the Fourier amplitudes of the cube library
  CubeMember = 0x2000,    // which library cube fills a tiling cell at an injection
  ActiveCubes = 0x3000,   // which K cells are active at an injection
};

// A keyed generator: draw(stream, a, b, c) is a fixed function of its arguments.
class CounterRandom {
 public:
  constexpr explicit CounterRandom(std::uint64_t seed)
      : key_{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)} {}

  constexpr PhiloxCounter words(RandomStream stream, std::uint32_t offset, std::uint32_t a,
                                std::uint32_t b, std::uint32_t c) const {
    return philox4x32_10({static_cast<std::uint32_t>(stream) + offset, a, b, c}, key_);
  }
  // 64 random bits from words 0 and 1.
  static constexpr std::uint64_t bits64(const PhiloxCounter& w, int pair = 0) {
    return (static_cast<std::uint64_t>(w[2 * pair + 1]) << 32) | w[2 * pair];
  }
  // Uniform in (0, 1]: 53 random bits, never 0 (so that log(u) is finite).
  static constexpr double uniform_open0(std::uint64_t bits) {
    return static_cast<double>((bits >> 11) + 1) * 0x1.0p-53;
  }
  // Uniform integer in [0, n): bias below n / 2^64, negligible for every n gcturb uses.
  static constexpr std::uint64_t below(std::uint64_t bits, std::uint64_t n) { return bits % n; }

 private:
  PhiloxKey key_;
};

}  // namespace gcturb::turbulence
