// The tiling of the driving domain and the trilinear lookup (thesis §2.3, §4.2.2-4.2.3).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "core/error.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/cube_tiling.hpp"

using namespace gcturb;
using namespace gcturb::turbulence;

namespace {

// A library whose values are known in closed form: component c of cube m at point
// (ix, iy, iz) is m + 10 c + 0.5 ix - 0.25 iy + 0.125 iz (exact in float).
CubeLibrary linear_library(int n, int cubes) {
  CubeLibrary lib;
  lib.params.points_per_side = n;
  lib.params.cube_count = cubes;
  lib.values.resize(lib.params.float_count());
  for (int m = 0; m < cubes; ++m)
    for (int ix = 0; ix < n; ++ix)
      for (int iy = 0; iy < n; ++iy)
        for (int iz = 0; iz < n; ++iz)
          for (int c = 0; c < 3; ++c)
            lib.values[lib.params.floats_per_cube() * m + (((std::size_t(ix) * n + iy) * n + iz) * 3) + c] =
                float(m + 10 * c + 0.5 * ix - 0.25 * iy + 0.125 * iz);
  return lib;
}

double linear_value(int m, int c, double ix, double iy, double iz) {
  return m + 10 * c + 0.5 * ix - 0.25 * iy + 0.125 * iz;
}

}  // namespace

TEST(CubeTiling, LocatesCellsCentredOnTheOrigin) {
  TilingParams p;
  p.cubes_x = 4;
  p.cubes_y = 2;
  p.cubes_z = 1;
  p.cube_size = 2.0;  // domain [-4, 4) x [-2, 2) x [-1, 1)
  const CubeTiling t(p, 10);
  EXPECT_EQ(t.half_extent(), (Vec3{4, 2, 1}));
  const auto a = t.locate({-4, -2, -1});
  ASSERT_TRUE(a);
  EXPECT_EQ(a->cell, 0u);
  EXPECT_EQ(a->fx, 0.0);
  const auto b = t.locate({3.5, 1.0, 0.5});  // ix = 3, iy = 1, iz = 0
  ASSERT_TRUE(b);
  EXPECT_EQ(b->cell, (3u * 2 + 1) * 1 + 0);
  EXPECT_DOUBLE_EQ(b->fx, 0.75);
  EXPECT_DOUBLE_EQ(b->fy, 0.5);
  EXPECT_DOUBLE_EQ(b->fz, 0.75);
  // Outside along each axis, on the upper faces (half-open cells), and NaN.
  for (const Vec3& x : {Vec3{4, 0, 0}, Vec3{-4.000001, 0, 0}, Vec3{0, 2, 0}, Vec3{0, -2.1, 0}, Vec3{0, 0, 1},
                        Vec3{0, 0, -1.5}, Vec3{NAN, 0, 0}, Vec3{0, 0, INFINITY}})
    EXPECT_FALSE(t.locate(x)) << x.x << " " << x.y << " " << x.z;
}

TEST(CubeTiling, TrilinearInterpolationWithPeriodicWrap) {
  const int n = 8;
  const CubeLibrary lib = linear_library(n, 3);
  const auto view = lib.view();
  // At lattice points: the stored values.
  for (int ix : {0, 3, 7})
    for (int iy : {0, 5})
      for (int iz : {1, 7}) {
        const Vec3 v = interpolate_cube(view, 2, double(ix) / n, double(iy) / n, double(iz) / n);
        EXPECT_DOUBLE_EQ(v.x, linear_value(2, 0, ix, iy, iz));
        EXPECT_DOUBLE_EQ(v.y, linear_value(2, 1, ix, iy, iz));
        EXPECT_DOUBLE_EQ(v.z, linear_value(2, 2, ix, iy, iz));
      }
  // Between lattice points the field is linear, so trilinear interpolation is exact.
  const Vec3 mid = interpolate_cube(view, 1, 2.3 / n, 4.6 / n, 0.1 / n);
  EXPECT_NEAR(mid.x, linear_value(1, 0, 2.3, 4.6, 0.1), 1e-12);
  EXPECT_NEAR(mid.z, linear_value(1, 2, 2.3, 4.6, 0.1), 1e-12);
  // The last interval wraps to point 0: at ix = n - 1 + t the value runs from point n-1 to 0.
  const double t = 0.25;
  const Vec3 wrap = interpolate_cube(view, 0, (n - 1 + t) / n, 0, 0);
  EXPECT_NEAR(wrap.x, (1 - t) * linear_value(0, 0, n - 1, 0, 0) + t * linear_value(0, 0, 0, 0, 0), 1e-12);
  // f = 1 (a position that rounds onto the upper face) is the periodic image of f = 0.
  const Vec3 one = interpolate_cube(view, 0, 1.0, 0.5, 0.5);
  const Vec3 zero = interpolate_cube(view, 0, 0.0, 0.5, 0.5);
  EXPECT_NEAR(one.x, zero.x, 1e-12);
}

// The assignment changes at every injection, uniformly over the library, and
// is a pure function of (seed, injection, cell), the same on every rank.
TEST(CubeTiling, MembersAreRedrawnAtEveryInjection) {
  TilingParams p;
  p.cubes_x = p.cubes_y = p.cubes_z = 16;  // 4096 cells
  p.seed = 7;
  const CubeTiling t(p, 10);
  const auto cells = static_cast<std::uint32_t>(p.cell_count());
  std::vector<int> previous(cells), counts(10, 0);
  for (std::uint32_t c = 0; c < cells; ++c) previous[c] = t.member(c, 0);
  for (std::uint64_t inj = 1; inj <= 20; ++inj) {
    int changed = 0;
    for (std::uint32_t c = 0; c < cells; ++c) {
      const int m = t.member(c, inj);
      ASSERT_GE(m, 0);
      ASSERT_LT(m, 10);
      ++counts[m];
      changed += m != previous[c];
      previous[c] = m;
    }
    // A fresh uniform draw differs from the last with probability 0.9: 3686 +- 19 of 4096.
    EXPECT_NEAR(changed, 0.9 * cells, 6 * std::sqrt(0.09 * cells)) << "injection " << inj;
  }
  const double expected = 20.0 * cells / 10;
  for (int m = 0; m < 10; ++m) EXPECT_NEAR(counts[m], expected, 6 * std::sqrt(expected * 0.9)) << m;
  // Pure function: a second tiling object with the same seed draws the same.
  const CubeTiling again(p, 10);
  for (std::uint32_t c = 0; c < cells; c += 97) EXPECT_EQ(again.member(c, 5), t.member(c, 5));
  TilingParams q = p;
  q.seed = 8;
  const CubeTiling other(q, 10);
  int same = 0;
  for (std::uint32_t c = 0; c < cells; ++c) same += other.member(c, 5) == t.member(c, 5);
  EXPECT_LT(same, 0.2 * cells);
}

TEST(CubeTiling, ExactlyKCellsAreActive) {
  TilingParams p;
  p.cubes_x = 10;
  p.cubes_y = 10;
  p.cubes_z = 10;
  p.active_cubes = 137;
  const CubeTiling t(p, 10);
  std::set<std::vector<bool>> sets;
  for (std::uint64_t inj = 0; inj < 5; ++inj) {
    const ActiveCells active = t.active_cells(inj);
    std::vector<bool> in(1000);
    int count = 0;
    for (std::uint32_t c = 0; c < 1000; ++c) count += (in[c] = active.contains(c));
    EXPECT_EQ(count, 137);
    sets.insert(in);
  }
  EXPECT_EQ(sets.size(), 5u);  // a new set every injection
  // K = 0 or K >= N: all cells.
  p.active_cubes = 0;
  EXPECT_TRUE(CubeTiling(p, 10).active_cells(3).contains(999));
  p.active_cubes = 1000;
  EXPECT_TRUE(CubeTiling(p, 10).active_cells(3).contains(0));
}

// CND LTS (thesis §4.2.3): 2 x 2 x 1 cubes of 4 pc, one random quadrant active per injection,
// each quadrant equally often.
TEST(CubeTiling, OneQuadrantOfFour) {
  TilingParams p;
  p.cubes_x = 2;
  p.cubes_y = 2;
  p.cubes_z = 1;
  p.cube_size = 4;
  p.active_cubes = 1;
  const CubeTiling t(p, 10);
  std::vector<int> chosen(4, 0);
  const int injections = 4000;
  for (int inj = 0; inj < injections; ++inj) {
    const ActiveCells a = t.active_cells(inj);
    int count = 0;
    for (std::uint32_t c = 0; c < 4; ++c)
      if (a.contains(c)) {
        ++count;
        ++chosen[c];
      }
    ASSERT_EQ(count, 1);
  }
  for (int c = 0; c < 4; ++c) EXPECT_NEAR(chosen[c], 1000, 6 * std::sqrt(1000 * 0.75)) << c;
}

TEST(CubeTiling, RejectsBadParameters) {
  TilingParams p;
  p.cube_size = 0;
  EXPECT_THROW(CubeTiling(p, 10), Error);
  p = TilingParams{};
  p.cubes_y = 0;
  EXPECT_THROW(CubeTiling(p, 10), Error);
  p = TilingParams{};
  p.active_cubes = -1;
  EXPECT_THROW(CubeTiling(p, 10), Error);
  EXPECT_THROW(CubeTiling(TilingParams{}, 0), Error);
}
