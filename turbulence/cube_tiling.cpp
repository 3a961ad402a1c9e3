// Cell draws and trilinear lookup of the tiled cubes (cube_tiling.hpp).
#include "turbulence/cube_tiling.hpp"

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "turbulence/philox.hpp"

namespace gcturb::turbulence {

void TilingParams::check() const {
  if (cubes_x < 1 || cubes_y < 1 || cubes_z < 1)
    throw Error("turbulence tiling: cube counts " + std::to_string(cubes_x) + " x " + std::to_string(cubes_y) +
                " x " + std::to_string(cubes_z) + ": each must be at least 1");
  if (cell_count() > 0xFFFFFFFFull)
    throw Error("turbulence tiling: " + std::to_string(cell_count()) + " cells: at most 2^32 - 1");
  if (!(cube_size > 0) || !std::isfinite(cube_size))
    throw Error("turbulence tiling: cube size " + std::to_string(cube_size) + ": must be positive");
  if (active_cubes < 0)
    throw Error("turbulence tiling: active cubes " + std::to_string(active_cubes) + ": must be >= 0 (0: all)");
}

CubeTiling::CubeTiling(const TilingParams& p, int library_size)
    : p_(p), library_size_(library_size), inverse_size_(1.0 / p.cube_size) {
  p_.check();
  if (library_size < 1) throw Error("turbulence tiling: the cube library is empty");
  half_ = {0.5 * p_.cubes_x * p_.cube_size, 0.5 * p_.cubes_y * p_.cube_size, 0.5 * p_.cubes_z * p_.cube_size};
}

namespace {
// The injection index as the two counter words it occupies.
inline std::uint32_t lo32(std::uint64_t v) { return static_cast<std::uint32_t>(v); }
inline std::uint32_t hi32(std::uint64_t v) { return static_cast<std::uint32_t>(v >> 32); }
}  // namespace

int CubeTiling::member(std::uint32_t cell, std::uint64_t injection) const {
  const CounterRandom random(p_.seed);
  const auto w = random.words(RandomStream::CubeMember, 0, lo32(injection), hi32(injection), cell);
  return static_cast<int>(CounterRandom::below(CounterRandom::bits64(w), static_cast<std::uint64_t>(library_size_)));
}

ActiveCells CubeTiling::active_cells(std::uint64_t injection) const {
  if (p_.all_active()) return ActiveCells::all();
  const std::uint64_t n = p_.cell_count();
  const auto k = static_cast<std::uint64_t>(p_.active_cubes);
  std::vector<std::uint64_t> bits((n + 63) / 64, 0);
  auto test = [&](std::uint64_t c) { return (bits[c >> 6] >> (c & 63)) & 1u; };
  auto set = [&](std::uint64_t c) { bits[c >> 6] |= std::uint64_t{1} << (c & 63); };
  // Floyd's algorithm (Bentley & Floyd 1987): a uniform K-subset of [0, N) in K draws.
  const CounterRandom random(p_.seed);
  for (std::uint64_t j = n - k; j < n; ++j) {
    const auto w = random.words(RandomStream::ActiveCubes, 0, lo32(injection), hi32(injection),
                                static_cast<std::uint32_t>(j));
    const std::uint64_t t = CounterRandom::below(CounterRandom::bits64(w), j + 1);
    if (test(t))
      set(j);
    else
      set(t);
  }
  return ActiveCells(std::move(bits));
}

}  // namespace gcturb::turbulence
