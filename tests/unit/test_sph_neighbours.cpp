// The SPH neighbour finders, the grid (src/sph/cell_grid.*) and the tree
// (src/sph/neighbour_tree.*), against brute force: every particle image within the radius
// is returned exactly once with the right separation, in open boxes, periodic cubes, and a
// thin periodic box where the radius exceeds half the box width (the 2 x 0.125 x 0.125 Sod
// box), so one neighbour appears in several images; the tree's group searches
// return a superset of every member's neighbours, on clustered gas too.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include "core/error.hpp"
#include "test_sph_support.hpp"

using namespace gcturb;
using namespace gcturb::sph;

namespace {

struct Found {
  std::uint32_t j;
  int image;
  double r2;
  bool operator<(const Found& o) const { return std::tie(j, image) < std::tie(o.j, o.image); }
};

std::vector<Found> brute(const std::vector<Vec3>& x, const Box& box, const Vec3& c, double radius) {
  std::vector<Found> out;
  const int lim = box.periodic ? 1 : 0;
  for (std::size_t j = 0; j < x.size(); ++j)
    for (int sz = -lim; sz <= lim; ++sz)
      for (int sy = -lim; sy <= lim; ++sy)
        for (int sx = -lim; sx <= lim; ++sx) {
          const Vec3 img = x[j] + Vec3{sx * box.length[0], sy * box.length[1], sz * box.length[2]};
          const double r2 = norm2(c - img);
          if (r2 < radius * radius) out.push_back({static_cast<std::uint32_t>(j), image_code(sx, sy, sz), r2});
        }
  std::sort(out.begin(), out.end());
  return out;
}

template <class Finder>
void check_finder_against_brute(const Finder& grid, const std::vector<Vec3>& x, const Box& box,
                                const std::vector<double>& radii) {
  Candidates cand;
  const ImageShifts shifts(box);
  for (std::size_t i = 0; i < x.size(); i += 7)
    for (double radius : radii) {
      cand.clear();
      grid.find(x[i], radius, cand);
      std::vector<Found> got;
      for (std::size_t k = 0; k < cand.n; ++k) {
        got.push_back({neighbour_index(cand.packed[k]), neighbour_image(cand.packed[k]), cand.r2[k]});
        // The separation is center - (x_j + s L).
        const Vec3 d{cand.dx[k], cand.dy[k], cand.dz[k]};
        const Vec3 expect = x[i] - (x[neighbour_index(cand.packed[k])] + shifts.shift[neighbour_image(cand.packed[k])]);
        ASSERT_NEAR(norm(d - expect), 0.0, 1e-14);
        ASSERT_NEAR(cand.r2[k], norm2(d), 1e-15);
      }
      std::sort(got.begin(), got.end());
      const auto want = brute(x, box, x[i], radius);
      ASSERT_EQ(got.size(), want.size()) << "particle " << i << " radius " << radius;
      for (std::size_t k = 0; k < got.size(); ++k) {
        ASSERT_EQ(got[k].j, want[k].j);
        ASSERT_EQ(got[k].image, want[k].image);
      }
    }
}

void check_against_brute(const std::vector<Vec3>& x, const Box& box, const std::vector<double>& radii,
                         double cell_size) {
  check_finder_against_brute(CellGrid(x, box, cell_size), x, box, radii);
}

// The tree: find() as the grid's, and every group's find_box() holds each member's neighbours
// (with image positions x_j + s L) in runs whose boxes hold their entries, and the groups
// partition the particles.
void check_tree_against_brute(const std::vector<Vec3>& x, const Box& box, const std::vector<double>& radii,
                              int leaf_size, int group_size) {
  const NeighbourTree tree(x, box, 1, leaf_size, group_size);
  check_finder_against_brute(tree, x, box, radii);
  const ImageShifts shifts(box);
  std::vector<int> seen(x.size(), 0);
  GroupCandidates cand;
  for (std::size_t g = 0; g < tree.groups(); ++g) {
    const auto members = tree.group(g);
    ASSERT_LE(members.size(), static_cast<std::size_t>(group_size));
    Vec3 lo = x[members[0]], hi = lo;
    for (std::uint32_t i : members) {
      ++seen[i];
      for (int d = 0; d < 3; ++d) { lo[d] = std::min(lo[d], x[i][d]); hi[d] = std::max(hi[d], x[i][d]); }
    }
    const double radius = radii[g % radii.size()];
    cand.clear();
    tree.find_box(lo, hi, radius, cand);
    std::set<std::pair<std::uint32_t, int>> found;
    for (std::size_t k = 0; k < cand.n; ++k) {
      const std::uint32_t j = neighbour_index(cand.packed[k]);
      const int image = neighbour_image(cand.packed[k]);
      ASSERT_TRUE(found.insert({j, image}).second) << "candidate " << j << " twice";
      ASSERT_EQ(norm(Vec3{cand.x[k], cand.y[k], cand.z[k]} - (x[j] + shifts.shift[image])), 0.0);
    }
    std::size_t covered = 0;
    const GroupCandidates::Runs& runs = cand.runs;
    for (std::size_t r = 0; r < runs.size(); ++r) {
      ASSERT_EQ(runs.begin[r], covered);
      ASSERT_LE(runs.end[r] - runs.begin[r], static_cast<std::uint32_t>(leaf_size));
      covered = runs.end[r];
      for (std::uint32_t k = runs.begin[r]; k < runs.end[r]; ++k) {
        const double p[3] = {cand.x[k], cand.y[k], cand.z[k]};
        for (int d = 0; d < 3; ++d) ASSERT_TRUE(p[d] >= runs.lo[d][r] && p[d] <= runs.hi[d][r]);
      }
    }
    ASSERT_EQ(covered, cand.n);
    for (std::uint32_t i : members)
      for (const Found& f : brute(x, box, x[i], radius)) ASSERT_TRUE(found.count({f.j, f.image})) << "member " << i;
  }
  for (std::size_t i = 0; i < x.size(); ++i) ASSERT_EQ(seen[i], 1) << "particle " << i;
}

std::vector<Vec3> random_points(int n, const std::array<double, 3>& l, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> x(n);
  for (auto& p : x) p = {l[0] * u(rng), l[1] * u(rng), l[2] * u(rng)};
  return x;
}

}  // namespace

TEST(SphNeighbourGrid, OpenBoxMatchesBruteForce) {
  const auto x = random_points(600, {1.0, 0.5, 2.0}, 1);
  check_against_brute(x, Box{}, {0.05, 0.2, 0.7, 3.0}, 0);
  check_against_brute(x, Box{}, {0.1, 0.4}, 0.03);  // many small cells
  check_against_brute(x, Box{}, {0.1, 0.4}, 5.0);   // one cell
}

TEST(SphNeighbourGrid, PeriodicCubeMatchesBruteForce) {
  const Box box{{1.0, 1.0, 1.0}, true};
  const auto x = random_points(600, box.length, 2);
  check_against_brute(x, box, {0.05, 0.2, 0.45, 0.7, 0.99}, 0);
  check_against_brute(x, box, {0.3}, 0.6);  // one cell per direction
}

TEST(SphNeighbourGrid, ThinPeriodicBoxFindsEveryImage) {
  // The Sod box: h ~ 0.08 in the low-density half exceeds half the 0.125 width.
  const Box box{{2.0, 0.125, 0.125}, true};
  const auto x = random_points(800, box.length, 3);
  check_against_brute(x, box, {0.04, 0.08, 0.1, 0.124}, 0);
  // A radius of 0.1 in a 0.125 box sees some neighbours twice (two images in y or z).
  CellGrid grid(x, box);
  Candidates cand;
  grid.find(x[0], 0.1, cand);
  std::set<std::uint32_t> distinct;
  for (std::size_t k = 0; k < cand.n; ++k) distinct.insert(neighbour_index(cand.packed[k]));
  EXPECT_LT(distinct.size(), cand.n);
}

TEST(SphNeighbourGrid, RejectsPositionsOutsideAPeriodicBoxAndTooLargeRadii) {
  const Box box{{1.0, 1.0, 1.0}, true};
  std::vector<Vec3> x{{0.5, 0.5, 0.5}, {1.0, 0.2, 0.2}};
  EXPECT_THROW(CellGrid(x, box), Error);
  x[1] = {0.99, 0.2, 0.2};
  CellGrid grid(x, box);
  Candidates cand;
  EXPECT_THROW(grid.find(x[0], 1.0, cand), Error);
  std::vector<Vec3> bad{{0.5, 0.5, std::nan("")}};
  EXPECT_THROW(CellGrid(bad, Box{}), Error);
}

TEST(SphNeighbourGrid, WrapIntoBox) {
  const Box box{{2.0, 1.0, 1.0}, true};
  std::vector<Vec3> x{{-0.5, 1.0, 3.25}, {2.0, -1e-20, 0.5}};
  wrap_into_box(x, box);
  EXPECT_DOUBLE_EQ(x[0].x, 1.5);
  EXPECT_DOUBLE_EQ(x[0].y, 0.0);
  EXPECT_DOUBLE_EQ(x[0].z, 0.25);
  EXPECT_DOUBLE_EQ(x[1].x, 0.0);
  EXPECT_GE(x[1].y, 0.0);
  EXPECT_LT(x[1].y, 1.0);
}

TEST(SphNeighbourTree, OpenBoxMatchesBruteForce) {
  const auto x = random_points(600, {1.0, 0.5, 2.0}, 1);
  check_tree_against_brute(x, Box{}, {0.05, 0.2, 0.7, 3.0}, 8, 32);
  check_tree_against_brute(x, Box{}, {0.1, 0.4}, 1, 1);       // a particle per leaf and group
  check_tree_against_brute(x, Box{}, {0.1, 0.4}, 1000, 1000);  // one leaf
}

TEST(SphNeighbourTree, PeriodicBoxesMatchBruteForce) {
  const Box cube{{1.0, 1.0, 1.0}, true};
  check_tree_against_brute(random_points(600, cube.length, 2), cube, {0.05, 0.2, 0.45, 0.7, 0.99}, 4, 16);
  // The thin Sod box: radii above half its width see some neighbours in two images.
  const Box thin{{2.0, 0.125, 0.125}, true};
  check_tree_against_brute(random_points(800, thin.length, 3), thin, {0.04, 0.08, 0.1, 0.124}, 8, 8);
}

TEST(SphNeighbourTree, ClusteredAndCoincidentGas) {
  // Two dense clumps far apart and a sparse background, plus 40 particles at one point (a
  // leaf cannot split them: it holds more than leaf_size, and is a group of its own).
  std::mt19937_64 rng(4);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<Vec3> x = random_points(200, {10.0, 10.0, 10.0}, 5);
  for (const Vec3 c : {Vec3{2, 2, 2}, Vec3{7, 8, 3}})
    for (int k = 0; k < 400; ++k) x.push_back(c + 0.05 * Vec3{gauss(rng), gauss(rng), gauss(rng)});
  for (int k = 0; k < 40; ++k) x.push_back({5, 5, 5});
  const NeighbourTree tree(x, Box{}, 2, 4, 12);
  check_finder_against_brute(tree, x, Box{}, {0.01, 0.05, 0.3, 2.0});
  std::size_t largest = 0;
  for (std::size_t g = 0; g < tree.groups(); ++g) largest = std::max(largest, tree.group(g).size());
  EXPECT_EQ(largest, 40u);
}

TEST(SphNeighbourTree, RejectsPositionsOutsideAPeriodicBoxAndTooLargeRadii) {
  const Box box{{1.0, 1.0, 1.0}, true};
  std::vector<Vec3> x{{0.5, 0.5, 0.5}, {1.0, 0.2, 0.2}};
  EXPECT_THROW(NeighbourTree(x, box), Error);
  x[1] = {0.99, 0.2, 0.2};
  NeighbourTree tree(x, box);
  Candidates cand;
  EXPECT_THROW(tree.find(x[0], 1.0, cand), Error);
  std::vector<Vec3> bad{{0.5, 0.5, std::nan("")}};
  EXPECT_THROW(NeighbourTree(bad, Box{}), Error);
}
