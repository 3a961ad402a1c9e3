// The tiling of the driving domain by library cubes (thesis §2.3 and Fig. 2.1; §4.2.2-4.2.3):
// N_x x N_y x N_z cells of side L_cube, centred on the origin (CMZ 64^3 x 8 pc, ring 64^3 x
// 64 pc, CND STS 100^3 x 0.1 pc, CND LTS 2 x 2 x 1 x 4 pc). At each injection every cell is
// filled with a library member drawn at random (the thesis re-draws all cells every time,
// §2.8), and optionally only K cells, chosen at random, are active (CND LTS: one quadrant of
// four, §4.2.3).
//
// Every draw is a pure function of (seed, injection index, cell index) through the
// counter-based stream of philox.hpp: each rank evaluates it for the cells its particles
// occupy and nothing is drawn, stored or communicated for the others (the thesis code
// re-drew 64^3 assignments on one rank for 0.2 s per injection). The K-of-N active set is
// drawn with Floyd's algorithm (K draws) into a bitmap of N bits, only when K < N.
//
// Inside a cell the field is interpolated trilinearly between the library's lattice points
// with the periodic wrap of the library (its fields are periodic over the cube; point j at
// fractional position j / n, and the last interval runs from point n-1 back to point 0), so
// the whole cell is covered at the lattice spacing L_cube / n and the field is continuous
// inside a cell. Cells are half-open: [lo, lo + L_cube) along each axis; a position outside
// [-N L_cube / 2, N L_cube / 2) along any axis is outside the domain and gets no kick.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/vec3.hpp"
#include "turbulence/cube_library.hpp"

namespace gcturb::turbulence {

struct TilingParams {
  int cubes_x = 64, cubes_y = 64, cubes_z = 64;
  double cube_size = 8.0;      // L_cube, code length
  long active_cubes = 0;       // K cells active per injection; 0 (or >= all cells): all
  std::uint64_t seed = 1;      // the driving stream's seed (cell draws)

  void check() const;  // throws gcturb::Error
  std::uint64_t cell_count() const {
    return static_cast<std::uint64_t>(cubes_x) * static_cast<std::uint64_t>(cubes_y) *
           static_cast<std::uint64_t>(cubes_z);
  }
  bool all_active() const {
    return active_cubes <= 0 || static_cast<std::uint64_t>(active_cubes) >= cell_count();
  }
};

// Where a position falls: its cell and its fractional position in [0, 1)^3 inside the cell.
struct CellLocation {
  std::uint32_t cell = 0;  // (ix * N_y + iy) * N_z + iz
  double fx = 0, fy = 0, fz = 0;
};

// The active cells of one injection.
class ActiveCells {
 public:
  static ActiveCells all() { return ActiveCells(); }
  explicit ActiveCells(std::vector<std::uint64_t> bits) : all_(false), bits_(std::move(bits)) {}
  bool contains(std::uint32_t cell) const { return all_ || ((bits_[cell >> 6] >> (cell & 63)) & 1u); }

 private:
  ActiveCells() = default;
  bool all_ = true;
  std::vector<std::uint64_t> bits_;
};

class CubeTiling {
 public:
  CubeTiling(const TilingParams& p, int library_size);

  const TilingParams& params() const { return p_; }
  // The domain's half extents N_i L_cube / 2.
  Vec3 half_extent() const { return half_; }

  std::optional<CellLocation> locate(const Vec3& x) const {
    const double sx = (x.x + half_.x) * inverse_size_;
    const double sy = (x.y + half_.y) * inverse_size_;
    const double sz = (x.z + half_.z) * inverse_size_;
    // The negated tests also send NaN positions outside.
    if (!(sx >= 0 && sx < p_.cubes_x && sy >= 0 && sy < p_.cubes_y && sz >= 0 && sz < p_.cubes_z))
      return std::nullopt;
    const int ix = static_cast<int>(sx), iy = static_cast<int>(sy), iz = static_cast<int>(sz);
    CellLocation at;
    at.cell = static_cast<std::uint32_t>((static_cast<std::int64_t>(ix) * p_.cubes_y + iy) * p_.cubes_z + iz);
    at.fx = sx - ix;
    at.fy = sy - iy;
    at.fz = sz - iz;
    return at;
  }

  // The library member filling `cell` at injection `injection`: uniform over the library,
  // independently for every (cell, injection).
  int member(std::uint32_t cell, std::uint64_t injection) const;
  // The cells active at `injection`: all, or K of them chosen uniformly without replacement.
  ActiveCells active_cells(std::uint64_t injection) const;

 private:
  TilingParams p_;
  int library_size_;
  Vec3 half_;
  double inverse_size_;
};

// The eight lattice points of library cube `member` around the fractional position
// (fx, fy, fz) in [0, 1]^3, with the library's periodic wrap (see above), and their
// trilinear weights. Computing stencils first lets the kick prefetch the lattice values a
// few particles ahead: the lookups are scattered over a 250 MB library, so they are
// memory-latency bound.
struct CubeStencil {
  const float* row[4] = {nullptr, nullptr, nullptr, nullptr};  // (x_a, y_b) at z = 0: row[2a + b]
  int z[2] = {0, 0};                                            // the two z indices
  double t[3] = {0, 0, 0};                                      // weights of the upper points
};

// Inline: built once per kicked particle; returned through memory from an out-of-line call,
// the stencil was read back before its stores had retired (a store-forwarding stall, the
// injection's most sampled instruction with a library in cache).
inline CubeStencil cube_stencil(const CubeLibraryView& library, int member, double fx, double fy, double fz) {
  const int n = library.points_per_side;
  int j[3][2];
  CubeStencil st;
  const double f[3] = {fx, fy, fz};
  for (int a = 0; a < 3; ++a) {
    const double s = f[a] * n;
    int j0 = static_cast<int>(std::floor(s));
    if (j0 < 0) j0 = 0;  // guards against f = 1 or round-off outside [0, 1)
    if (j0 > n - 1) j0 = n - 1;
    const double w = s - j0;
    st.t[a] = w < 0 ? 0 : (w > 1 ? 1 : w);
    j[a][0] = j0;
    j[a][1] = j0 + 1 == n ? 0 : j0 + 1;  // the periodic wrap of the library field
  }
  const auto nn = static_cast<std::size_t>(n);
  const float* cube = library.cube(member);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      st.row[2 * a + b] = cube + 3 * (static_cast<std::size_t>(j[0][a]) * nn + static_cast<std::size_t>(j[1][b])) * nn;
  st.z[0] = j[2][0];
  st.z[1] = j[2][1];
  return st;
}

inline void prefetch(const CubeStencil& s) {
  for (const float* r : s.row) {
    __builtin_prefetch(r + 3 * s.z[0]);
    __builtin_prefetch(r + 3 * s.z[1] + 2);
  }
}

inline Vec3 interpolate(const CubeStencil& s) {
  Vec3 v;
  for (int r = 0; r < 4; ++r) {
    const double wxy = (r & 2 ? s.t[0] : 1 - s.t[0]) * (r & 1 ? s.t[1] : 1 - s.t[1]);
    for (int c = 0; c < 2; ++c) {
      const double w = wxy * (c ? s.t[2] : 1 - s.t[2]);
      const float* q = s.row[r] + 3 * s.z[c];
      v.x += w * q[0];
      v.y += w * q[1];
      v.z += w * q[2];
    }
  }
  return v;
}

// Trilinear interpolation of library cube `member` at (fx, fy, fz).
inline Vec3 interpolate_cube(const CubeLibraryView& library, int member, double fx, double fy, double fz) {
  return interpolate(cube_stencil(library, member, fx, fy, fz));
}

}  // namespace gcturb::turbulence
