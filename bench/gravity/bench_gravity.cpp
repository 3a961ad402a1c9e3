// bench/gravity: tree forces against direct summation.
// For a Plummer sphere of 10^5 particles and the clumpy galactic-centre set (100 clouds of
// 1000), the exact force on a random subset of targets is summed directly (double
// precision, same spline softening); then for Barnes-Hut (ErrTolTheta 0.3, 0.5, 0.7) and the
// relative criterion (ErrTolForceAcc 0.0025 ... 0.02, old accelerations from a previous tree
// force, as in a run) it prints the median and 99th percentile of |a_tree - a_exact| /
// |a_exact|, interactions per particle, seconds per force evaluation (walk + sums; the tree
// build is listed separately), one machine-readable line per row ("BENCH {...}"), and the
// particle-force evaluations per second per core on the clumpy set. On the clumpy sets two
// more rows walk per particle (group 1, leaf 1) at ErrTolForceAcc 0.005 and 0.0025.
//
// usage: bench_gravity [--quick] [--sweep] [--only plummer|clumpy|clumpy20k] [--group N]
//                      [--leaf N] [--monopole] [--targets N] [--reps N]
// (--sweep: group and leaf sizes, monopole and quadrupole; --monopole: monopoles only)
#include <omp.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/common/timing.hpp"
#include "bench/gravity/distributions.hpp"
#include "gravity/octree.hpp"
#include "gravity/softening.hpp"
#include "gravity/tree_gravity.hpp"

using namespace gcturb;
using gravity::OpeningCriterion;

namespace {

struct Settings {
  bool quick = false, sweep = false, monopole = false;
  std::string only;
  int group = 128, leaf = 16, targets = 2000, reps = 3;
};

using bench::process_cpu_seconds;

struct Exact {
  std::vector<std::uint32_t> target;  // particle indices
  std::vector<Vec3> acceleration;
};

// Direct summation for a subset of targets: O(n_targets N), double precision, pair support
// max(h_i, h_j) (the same spline as the tree; softening.hpp).
Exact exact_forces(const bench::ParticleSet& s, const std::vector<double>& h, int n_targets, std::uint64_t seed) {
  Exact e;
  const std::size_t n = s.position.size();
  bench::Random rng(seed);
  std::vector<char> taken(n, 0);
  while (static_cast<int>(e.target.size()) < std::min<int>(n_targets, static_cast<int>(n))) {
    const auto i = static_cast<std::uint32_t>(rng.uniform() * static_cast<double>(n));
    if (!taken[i]) { taken[i] = 1; e.target.push_back(i); }
  }
  e.acceleration.resize(e.target.size());
  const auto nt = static_cast<std::int64_t>(e.target.size());
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t t = 0; t < nt; ++t) {
    const std::uint32_t i = e.target[t];
    double ax = 0, ay = 0, az = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec3 d = s.position[j] - s.position[i];
      const double r = norm(d);
      const double f = s.mass[j] * gravity::spline_force_factor(r, std::max(h[i], h[j]));
      ax += f * d.x; ay += f * d.y; az += f * d.z;
    }
    e.acceleration[t] = s.G * Vec3{ax, ay, az};
  }
  return e;
}

struct Row {
  std::string set, criterion;
  double parameter = 0;
  bool quadrupole = true;
  int group = 0, leaf = 0;
  double median = 0, p99 = 0, max = 0, interactions = 0, seconds = 0, walk = 0, eval = 0, build = 0;
  double cpu_seconds = 0, build_cpu = 0;  // CPU time summed over threads
  double visited_per_group = 0;
  double multipoles = 0, particles = 0, softened = 0;  // per target
  std::uint64_t groups = 0;
  std::size_t n = 0;
};

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double x = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(x);
  return i + 1 < v.size() ? v[i] + (x - static_cast<double>(i)) * (v[i + 1] - v[i]) : v.back();
}

std::vector<double> magnitudes(const std::vector<Vec3>& a) {
  std::vector<double> m(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) m[i] = norm(a[i]);
  return m;
}

Row run(const std::string& name, const bench::ParticleSet& s, const std::vector<double>& h, const Exact& exact,
        OpeningCriterion crit, bool quadrupole, int group, int leaf, int reps) {
  Row row;
  row.set = name;
  row.n = s.position.size();
  row.criterion = crit.type == OpeningCriterion::Type::BarnesHut ? "theta" : "forceacc";
  row.parameter = crit.type == OpeningCriterion::Type::BarnesHut ? crit.error_tol_theta : crit.error_tol_force_acc;
  row.quadrupole = quadrupole;
  row.group = group;
  row.leaf = leaf;
  gravity::OctreeOptions topt;
  topt.max_leaf_size = leaf;
  gravity::TreeGravityOptions opt;
  opt.criterion = crit;
  opt.quadrupole = quadrupole;
  opt.max_group_size = group;

  row.build = row.build_cpu = 1e30;
  gravity::Octree tree;
  for (int r = 0; r < reps; ++r) {
    const double t0 = omp_get_wtime(), c0 = process_cpu_seconds();
    tree = gravity::Octree::build(s.position, s.mass, h, topt);
    row.build = std::min(row.build, omp_get_wtime() - t0);
    row.build_cpu = std::min(row.build_cpu, process_cpu_seconds() - c0);
  }
  // Old accelerations as in a run: the first step is Barnes-Hut with ErrTolTheta; a later
  // step uses the previous step's relative-criterion force.
  std::vector<double> old_acc;
  if (crit.type == OpeningCriterion::Type::Relative) {
    gravity::TreeGravityOptions first = opt;
    first.criterion.type = OpeningCriterion::Type::BarnesHut;
    first.criterion.error_tol_theta = 0.5;
    old_acc = magnitudes(gravity::tree_gravity(tree, {}, s.G, first).acceleration);
    old_acc = magnitudes(gravity::tree_gravity(tree, old_acc, s.G, opt).acceleration);
  }
  gravity::GravityField field;
  row.seconds = row.cpu_seconds = 1e30;
  for (int r = 0; r < reps; ++r) {
    gravity::TreeGravityStats st;
    const double t0 = omp_get_wtime(), c0 = process_cpu_seconds();
    field = gravity::tree_gravity(tree, old_acc, s.G, opt, &st);
    const double dt = omp_get_wtime() - t0, dc = process_cpu_seconds() - c0;
    row.seconds = std::min(row.seconds, dt);
    if (dc < row.cpu_seconds) {
      row.cpu_seconds = dc;
      row.walk = st.walk_seconds;
      row.eval = st.evaluation_seconds;
      row.visited_per_group = static_cast<double>(st.nodes_visited) / static_cast<double>(st.groups);
      const double np = static_cast<double>(s.position.size());
      row.multipoles = static_cast<double>(st.multipole_interactions) / np;
      row.particles = static_cast<double>(st.particle_interactions) / np;
      row.softened = static_cast<double>(st.softened_interactions) / np;
      row.groups = st.groups;
    }
  }
  std::vector<double> err(exact.target.size());
  for (std::size_t t = 0; t < exact.target.size(); ++t)
    err[t] = norm(field.acceleration[exact.target[t]] - exact.acceleration[t]) / norm(exact.acceleration[t]);
  row.median = percentile(err, 0.5);
  row.p99 = percentile(err, 0.99);
  row.max = *std::max_element(err.begin(), err.end());
  double sum = 0;
  for (auto c : field.interactions) sum += c;
  row.interactions = sum / static_cast<double>(field.interactions.size());
  return row;
}

void print_header() {
  std::printf("%-10s %-8s %6s %4s %3s %3s %9s %9s %9s %7s %16s %8s %8s %5s %7s %7s\n", "set", "criter.", "value",
              "mult", "grp", "leaf", "median", "p99", "max", "int/p", "node/part/soft", "wall_s", "cpu_s", "walk%",
              "build_s", "Mpf/s/c");
}

// cpu_s: CPU seconds per force summed over threads (robust on a shared machine); Mpf/s/c:
// particle-force evaluations per second per core from it.
void print_row(const Row& r) {
  std::printf("%-10s %-8s %6.4g %4s %3d %3d %9.2e %9.2e %9.2e %7.1f %5.0f/%5.0f/%4.0f %8.4f %8.4f %4.0f%% %7.4f %7.3f\n",
              r.set.c_str(), r.criterion.c_str(), r.parameter, r.quadrupole ? "quad" : "mono", r.group, r.leaf,
              r.median, r.p99, r.max, r.interactions, r.multipoles, r.particles, r.softened, r.seconds, r.cpu_seconds,
              100 * r.walk / (r.walk + r.eval), r.build_cpu, static_cast<double>(r.n) / r.cpu_seconds * 1e-6);
}

void print_machine(const Row& r, int threads) {
  std::printf(
      "BENCH {\"bench\":\"gravity\",\"set\":\"%s\",\"n\":%zu,\"criterion\":\"%s\",\"value\":%g,\"multipoles\":\"%s\","
      "\"group\":%d,\"leaf\":%d,\"median\":%.4e,\"p99\":%.4e,\"max\":%.4e,\"interactions_per_particle\":%.2f,"
      "\"wall_seconds_per_force\":%.5f,\"cpu_seconds_per_force\":%.5f,\"walk_cpu_seconds\":%.5f,"
      "\"eval_cpu_seconds\":%.5f,\"build_cpu_seconds\":%.5f,\"threads\":%d}\n",
      r.set.c_str(), r.n, r.criterion.c_str(), r.parameter, r.quadrupole ? "quadrupole" : "monopole", r.group,
      r.leaf, r.median, r.p99, r.max, r.interactions, r.seconds, r.cpu_seconds, r.walk, r.eval, r.build_cpu,
      threads);
}

}  // namespace

int main(int argc, char** argv) {
  Settings set;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::atoi(argv[++i]) : 0; };
    if (a == "--quick") set.quick = true;
    else if (a == "--sweep") set.sweep = true;
    else if (a == "--monopole") set.monopole = true;
    else if (a == "--only" && i + 1 < argc) set.only = argv[++i];
    else if (a == "--group") set.group = next();
    else if (a == "--leaf") set.leaf = next();
    else if (a == "--targets") set.targets = next();
    else if (a == "--reps") set.reps = next();
    else { std::fprintf(stderr, "bench_gravity: unknown argument %s\n", a.c_str()); return 2; }
  }
  const int threads = omp_get_max_threads();
  std::printf("# bench/gravity: tree vs direct summation on %d targets, %d OpenMP threads\n", set.targets, threads);

  struct Case {
    std::string name;
    bench::ParticleSet s;
    std::vector<double> h;
  };
  std::vector<Case> cases;
  if (set.only.empty() || set.only == "plummer") {
    Case c{"plummer", bench::plummer_sphere(100000, 1), {}};
    // fixed Plummer-equivalent softening 0.01 a (spline support 2.8 x that)
    c.h.assign(c.s.position.size(), gravity::kSplineSupportPerPlummer * 0.01);
    cases.push_back(std::move(c));
  }
  // the clumpy set: 100 clouds of 1000, and of 200 (the 20k on which the reference fork's
  // interaction counts were measured); adaptive gas softening: spline support = SPH smoothing
  // length (64 neighbours), floor 2.8 x 0.001 pc (SofteningGas)
  for (const auto& [name, per_cloud] : {std::pair<std::string, int>{"clumpy", 1000}, {"clumpy20k", 200}}) {
    if (!set.only.empty() && set.only != name) continue;
    Case c{name, bench::clumpy_galactic_centre(100, per_cloud), {}};
    c.h = bench::neighbour_radii(c.s.position, 64);
    for (auto& x : c.h) x = std::max(x, gravity::kSplineSupportPerPlummer * 0.001);
    cases.push_back(std::move(c));
  }

  std::vector<OpeningCriterion> criteria;
  for (double theta : {0.3, 0.5, 0.7}) criteria.push_back({OpeningCriterion::Type::BarnesHut, theta, 0});
  for (double alpha : {0.0025, 0.005, 0.01, 0.02}) criteria.push_back({OpeningCriterion::Type::Relative, 0.5, alpha});
  if (set.quick) criteria = {{OpeningCriterion::Type::BarnesHut, 0.5, 0}, {OpeningCriterion::Type::Relative, 0.5, 0.005}};

  std::vector<Row> rows;
  for (const Case& c : cases) {
    const double t0 = omp_get_wtime();
    const Exact exact = exact_forces(c.s, c.h, set.targets, 7);
    std::printf("# %s: N = %zu, direct summation for %zu targets in %.2f s\n", c.name.c_str(), c.s.position.size(),
                exact.target.size(), omp_get_wtime() - t0);
    print_header();
    // quadrupoles, and on the clumpy sets also monopoles (Gadget-2's choice) for the
    // accuracy-per-cost comparison
    std::vector<std::pair<bool, std::pair<int, int>>> variants = {{!set.monopole, {set.group, set.leaf}}};
    if (!set.monopole && c.name != "plummer") variants.push_back({false, {set.group, set.leaf}});
    if (set.sweep) {
      variants.clear();
      for (bool q : {false, true})
        for (auto gl : std::vector<std::pair<int, int>>{{1, 1}, {32, 8}, {64, 16}, {128, 16}, {256, 16}, {128, 32}})
          variants.push_back({q, gl});
    }
    for (const auto& v : variants)
      for (const auto& crit : criteria) {
        const Row r = run(c.name, c.s, c.h, exact, crit, v.first, v.second.first, v.second.second, set.reps);
        print_row(r);
        rows.push_back(r);
      }
    // Interactions are counted per particle: a group shares one list among up to
    // `group` targets, so its count is that of the group's most demanding target. Per-particle
    // walks (group 1, leaf 1: every target walks alone, as in Gadget-2) give the count to
    // set beside the reference fork's (281 at 0.005, 356 at 0.0025, clumpy20k), and the time.
    if (c.name != "plummer" && !set.sweep && !set.quick)
      for (double alpha : {0.005, 0.0025}) {
        const Row r = run(c.name, c.s, c.h, exact, {OpeningCriterion::Type::Relative, 0.5, alpha}, !set.monopole, 1, 1,
                          set.reps);
        print_row(r);
        rows.push_back(r);
      }
  }
  for (const Row& r : rows) print_machine(r, threads);
  for (const Row& r : rows)
    if (r.set == "clumpy" && r.criterion == "forceacc" && r.parameter == 0.005 && r.quadrupole == !set.monopole &&
        r.group == set.group && r.leaf == set.leaf)
      std::printf("BENCH_THROUGHPUT clumpy ErrTolForceAcc=0.005: %.3g particle-force evaluations per second per core "
                  "(CPU time; %d threads, %.4f s wall and %.4f CPU s per force, tree build %.4f CPU s)\n",
                  static_cast<double>(r.n) / r.cpu_seconds, threads, r.seconds, r.cpu_seconds, r.build_cpu);
  return 0;
}
