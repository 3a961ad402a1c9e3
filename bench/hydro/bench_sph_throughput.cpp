// Seconds per particle-step of the SPH density (h iteration) + force passes at N = 1e5 on one
// core or more threads.
//   bench_sph_throughput [N=100000] [steps=3] [threads=1] [particles per grid cell=2] [all kernels: any 5th arg]
//   bench_sph_throughput cmz [steps=3] [threads=1] [grid: any 4th arg]
// The neighbour tree (the finder of the time loop) and the uniform grid side by side.
// Gas: a cubic lattice perturbed by +-0.3 of its spacing in a periodic unit box (glass-like disorder), in Morton order as the domain layer's
// Peano-Hilbert order would leave it, with random subsonic velocities. Each timed step drifts
// the particles by ~1% of h first, so the h solve starts from the previous step's h as in a
// run; or (cmz) the clumpy CMZ-like set of sph_speed.py, in an open box. Prints a table and
// one machine-readable line per finder.
#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "../gravity/distributions.hpp"
#include "gravity/morton.hpp"
#include "sph/cell_grid.hpp"
#include "sph/density.hpp"
#include "sph/eos.hpp"
#include "sph/external_pressure.hpp"
#include "sph/forces.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbour_tree.hpp"

using namespace gcturb;
using namespace gcturb::sph;

namespace {

using gravity::morton_spread;

// CPU time of this thread (1 thread: the machine is shared, and wall time would count other
// jobs), or wall time with threads.
bool g_wall = false;
double cpu_seconds() {
  timespec t;
  clock_gettime(g_wall ? CLOCK_MONOTONIC : CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// A lattice perturbed by +-0.3 of its spacing in the periodic unit box, in Morton order.
GasSet lattice_gas(int n_side, Box& box) {
  const int n = n_side * n_side * n_side;
  const double a = 1.0 / n_side;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.3 * a, 0.3 * a);
  std::normal_distribution<double> gauss(0.0, 0.1);
  std::vector<Vec3> x(n);
  for (int k = 0, p = 0; k < n_side; ++k)
    for (int j = 0; j < n_side; ++j)
      for (int i = 0; i < n_side; ++i, ++p) x[p] = {(i + 0.5) * a + u(rng), (j + 0.5) * a + u(rng), (k + 0.5) * a + u(rng)};
  box = Box{{1, 1, 1}, true};
  wrap_into_box(x, box);
  std::vector<std::pair<std::uint64_t, int>> key(n);
  for (int p = 0; p < n; ++p) {
    auto q = [&](double c) { return static_cast<std::uint64_t>(c * (1 << 21)); };
    key[p] = {morton_spread(q(x[p].x)) | morton_spread(q(x[p].y)) << 1 | morton_spread(q(x[p].z)) << 2, p};
  }
  std::sort(key.begin(), key.end());
  GasSet g;
  g.n_local = n;
  g.resize(n);
  for (int p = 0; p < n; ++p) {
    g.id[p] = p;
    g.position[p] = x[key[p].second];
    g.velocity[p] = {gauss(rng), gauss(rng), gauss(rng)};
    g.mass[p] = 1.0 / n;
    g.entropy[p] = 1.0;
  }
  return g;
}

// The clumpy CMZ-like set of sph_speed.py (open box, pc), in Morton order as the domain
// layer would leave it, with random velocities of 1 (km/s).
GasSet cmz_gas(Box& box) {
  const bench::ParticleSet set = bench::clumpy_galactic_centre();
  const std::size_t n = set.position.size();
  box = Box{};
  Vec3 lo = set.position[0], hi = lo;
  for (const Vec3& x : set.position)
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], x[k]); hi[k] = std::max(hi[k], x[k]); }
  const double side = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  std::vector<std::pair<std::uint64_t, std::size_t>> key(n);
  for (std::size_t p = 0; p < n; ++p) {
    auto q = [&](int k) { return static_cast<std::uint64_t>((set.position[p][k] - lo[k]) / side * ((1 << 21) - 1)); };
    key[p] = {morton_spread(q(0)) | morton_spread(q(1)) << 1 | morton_spread(q(2)) << 2, p};
  }
  std::sort(key.begin(), key.end());
  std::mt19937_64 rng(1);
  std::normal_distribution<double> gauss(0.0, 1.0);
  GasSet g;
  g.n_local = n;
  g.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    g.id[p] = p;
    g.position[p] = set.position[key[p].second];
    g.velocity[p] = {gauss(rng), gauss(rng), gauss(rng)};
    g.mass[p] = set.mass[key[p].second];
    g.entropy[p] = 1.0;
  }
  return g;
}

// Times `steps` steps of grid/tree build, density and forces; make_finder(positions, box).
template <class K, class MakeFinder>
void run(GasSet g, const Box& box, const char* set_name, const char* finder_name, int steps, double ngb,
         int threads, MakeFinder&& make_finder) {
  const std::size_t n = g.n_local;
  DensityConfig dcfg;
  dcfg.des_num_ngb = ngb;
  dcfg.threads = threads;
  ForceConfig fcfg;
  fcfg.threads = threads;
  NeighbourLists lists;
  {  // first step: h from nothing
    const auto finder = make_finder(g.position, box);
    compute_density<K>(g, finder, dcfg, lists);
    compute_forces<K, Adiabatic>(g, lists, finder, fcfg, NoExternalPressure{});
  }
  double v_max = 0;
  for (const Vec3& v : g.velocity) v_max = std::max(v_max, norm(v));
  double t_grid = 0, t_density = 0, t_force = 0;
  std::size_t evaluations = 0, searches = 0, candidates = 0, pairs = 0, partners = 0;
  for (int s = 0; s < steps; ++s) {
    const double h_min = *std::min_element(g.smoothing_length.begin(), g.smoothing_length.end());
    const double dt = 0.01 * h_min / v_max;
    for (std::size_t p = 0; p < n; ++p) g.position[p] += dt * g.velocity[p];
    if (box.periodic) wrap_into_box(g.position, box);
    double t0 = cpu_seconds();
    const auto finder = make_finder(g.position, box);
    t_grid += (cpu_seconds() - t0);
    t0 = cpu_seconds();
    const DensityReport dr = compute_density<K>(g, finder, dcfg, lists);
    t_density += (cpu_seconds() - t0);
    t0 = cpu_seconds();
    const ForceReport fr = compute_forces<K, Adiabatic>(g, lists, finder, fcfg, NoExternalPressure{});
    t_force += (cpu_seconds() - t0);
    evaluations += dr.evaluations;
    searches += dr.searches + dr.group_searches;
    candidates += dr.candidates;
    pairs += fr.pairs;
    partners += fr.partners;
  }
  const double per = 1.0 / (static_cast<double>(n) * steps);
  const double total = (t_grid + t_density + t_force) * per;
  std::printf("%-12s %s, N = %zu, %g neighbours, %s, %d steps, %d thread(s) (%s)\n", K::name, set_name, n, ngb,
              finder_name, steps, threads, g_wall ? "wall time" : "thread CPU time");
  std::printf("  %-4s build          %9.3e s per particle-step\n", finder_name, t_grid * per);
  std::printf("  density + h solve   %9.3e s per particle-step (%.2f h evaluations, %.2f searches (group or single), "
              "%.0f group candidates per particle)\n",
              t_density * per, evaluations * per, searches * per, candidates * per);
  std::printf("  forces              %9.3e s per particle-step (%.1f pairs per particle, %.2f of them partners)\n",
              t_force * per, pairs * per, partners * per);
  std::printf("  total               %9.3e s per particle-step = %.4f s per step for N = %zu\n", total,
              total * static_cast<double>(n), n);
  std::printf("BENCH sph_throughput set=%s finder=%s kernel=%s N=%zu ngb=%g threads=%d s_per_particle_step=%.4e "
              "build=%.4e density=%.4e force=%.4e\n",
              set_name, finder_name, K::name, n, ngb, threads, total, t_grid * per, t_density * per, t_force * per);
}

}  // namespace

int main(int argc, char** argv) {
  // bench_sph_throughput cmz [steps=3] [threads=1] [grid]: the clumpy set (tree; grid too).
  if (argc > 1 && std::string(argv[1]) == "cmz") {
    const int steps = argc > 2 ? std::atoi(argv[2]) : 3;
    const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
    g_wall = threads > 1;
    Box box;
    const GasSet g = cmz_gas(box);
    run<CubicSpline>(g, box, "clumpy CMZ set", "tree", steps, 64, threads,
                     [threads](const std::vector<Vec3>& x, const Box& b) { return NeighbourTree(x, b, threads); });
    if (argc > 4)
      run<CubicSpline>(g, box, "clumpy CMZ set", "grid", steps, 64, threads,
                       [](const std::vector<Vec3>& x, const Box& b) { return CellGrid(x, b); });
    return 0;
  }
  const int n_target = argc > 1 ? std::atoi(argv[1]) : 100000;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 3;
  const int threads = argc > 3 ? std::atoi(argv[3]) : 1;
  const double per_cell = argc > 4 ? std::atof(argv[4]) : 2.0;  // grid cell size: particles per cell
  g_wall = threads > 1;
  const int n_side = static_cast<int>(std::lround(std::cbrt(static_cast<double>(n_target))));
  Box box;
  const GasSet g = lattice_gas(n_side, box);
  const double cell = std::cbrt(per_cell / static_cast<double>(g.n_local));
  const auto grid = [cell](const std::vector<Vec3>& x, const Box& b) { return CellGrid(x, b, cell); };
  const auto tree = [threads](const std::vector<Vec3>& x, const Box& b) { return NeighbourTree(x, b, threads); };
  run<CubicSpline>(g, box, "lattice", "tree", steps, 64, threads, tree);
  run<CubicSpline>(g, box, "lattice", "grid", steps, 64, threads, grid);
  if (argc > 5) {
    run<WendlandC2>(g, box, "lattice", "tree", steps, 100, threads, tree);
    run<WendlandC4>(g, box, "lattice", "tree", steps, 200, threads, tree);
  }
}
