// SPH density and smoothing lengths (Springel & Hernquist 2002; Springel 2005 eqs. 5-6;
// thesis eqs. 2.2 and 2.4).
//
// For each local particle, h_i solves (4 pi/3) h_i^3 rho_i = N_ngb m_mean (thesis eq. 2.4)
// to within DesNumNgb +- MaxNumNgbDeviation: the left side over m_mean is the kernel-weighted
// neighbour number N_i(h) = (4 pi/3) norm sum_j (m_j/m_mean) shape(r_ij/h), which grows
// monotonically with h (Gadget-2's weighted_numngb; for equal masses the two are the same).
// Newton-Raphson in ln h, d ln N / d ln h = 3 / f_i, is exact for uniform gas; it is kept
// inside a bracket [lo, hi] of h values known to give too few / too many neighbours, with
// bisection in h^3 when a step leaves it (Gadget-2's fallback). The particles of one finder
// group (a tree node or grid cell) share one search, of radius search_margin x their largest
// first h around their bounding box; each then selects from that set the candidates within
// search_margin x its own h and iterates alone on them (vector sums over all of them: the
// kernel vanishes beyond h), so converged particles never iterate again and h iterations
// need no new search unless h outgrows the candidates. Groups are spread
// over threads; a particle's result does not depend on which thread solved it.
//
// Then rho_i = sum_j m_j W(r_ij, h_i) (self included), the grad-h factor
// f_i = [1 + h_i/(3 rho_i) d rho_i/dh_i]^-1 (Springel 2005 eq. 8) evaluated as
// 3 sum m_j shape / (-sum m_j q dshape) (the same quantity without the cancellation), and
// Gadget-2's div v = -(1/rho_i) sum_j m_j v_ij . grad_i W_ij, |curl v| likewise.
//
// Bounds: h >= min_smoothing_length (Gadget-2's MinGasHsml = MinGasHsmlFractional x 2.8 x
// SofteningGas) and h <= max_smoothing_length. A particle at either bound has h fixed, for
// which the consistent grad-h factor is f = 1. An isolated particle (fewer neighbours than
// wanted even at the cap) keeps the cap and its self density: never NaN; the report counts
// it. Particles so coincident that even h -> 0 holds too many neighbours stop the run with
// an error naming them, unless a floor is set (then h is the floor).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "sph/gas_set.hpp"
#include "sph/neighbours.hpp"
#include "sph/simd.hpp"
#include "sph/threads.hpp"

namespace gcturb::sph {

struct DensityConfig {
  double des_num_ngb = 64;            // DesNumNgb
  double max_num_ngb_deviation = 2;   // MaxNumNgbDeviation
  double min_smoothing_length = 0;    // floor (0: none)
  double max_smoothing_length = 0;    // cap (0: the finder's max_useful_radius)
  double mean_mass = 0;               // m_mean of eq. 2.4 over all ranks (0: local mean)
  double initial_smoothing_length = 0;  // first guess for particles with h <= 0 (0: estimate)
  double search_margin = 1.1;         // candidates are searched within this x h
  int max_iterations = 200;
  std::span<const std::uint8_t> active = {};  // 1: solve this local particle (empty: all)
  int threads = 1;                            // threads of this rank (results do not depend on it)
  // Sums for results independent of the rank count (RankCountInvariant 1): over the
  // candidates within search_margin x h of the particle whatever its group's search found,
  // in the finder's order, which must be one global order (a NeighbourTree with a KeyFrame),
  // so a particle's h, rho, f, div v and curl v and its list do not depend on which
  // particles its rank holds.
  bool canonical_order = false;
};

struct DensityReport {
  std::size_t particles = 0;    // particles solved
  std::size_t evaluations = 0;  // kernel sums over a candidate set (h iterations)
  std::size_t searches = 0;     // neighbour searches around one particle (first ones, or h outgrew them)
  std::size_t group_searches = 0;  // searches shared by a group of particles
  std::size_t candidates = 0;   // candidates the group searches returned, in all
  int max_evaluations = 0;      // most any one particle needed
  std::size_t at_max_h = 0;     // too few neighbours even at the cap (isolated)
  std::size_t at_min_h = 0;     // too many neighbours even at the floor
  std::size_t neighbours = 0;   // entries stored in the lists
  double min_h = std::numeric_limits<double>::infinity(), max_h = 0, max_density = 0;
  std::size_t first_isolated = static_cast<std::size_t>(-1);  // a particle at the cap
};

namespace detail {

template <class Kernel>
struct NeighbourSums {
  double w = 0;    // sum m_j shape(q_j)
  double qdw = 0;  // sum m_j q_j dshape(q_j)
};

// Sums over n candidates (n a multiple of kLanes; padding entries have m = 0, r2 = 0).
template <class Kernel>
inline NeighbourSums<Kernel> kernel_sums(const double* __restrict r2, const double* __restrict m, std::size_t n,
                                         double h) {
  using simd::Vd;
  const double hinv2 = 1.0 / (h * h);
  Vd sw = 0.0, sq = 0.0;
  for (std::size_t k = 0; k < n; k += simd::kWidth) {
    const Vd q = simd::sqrt(simd::load(r2 + k) * hinv2), mk = simd::load(m + k);
    sw += mk * Kernel::shape(q);
    sq += mk * q * Kernel::dshape(q);
  }
  return {simd::sum(sw), simd::sum(sq)};
}

// The density block's velocity sums over the candidates within h: Gadget-2's
// -sum m_j v_ij . grad W and sum m_j v_ij x grad W (div v and curl v before the 1/rho).
template <class Kernel>
inline void velocity_sums(const double* __restrict r2, const double* __restrict dx, const double* __restrict dy,
                          const double* __restrict dz, const double* __restrict m, const double* __restrict vx,
                          const double* __restrict vy, const double* __restrict vz, std::size_t n, const Vec3& vi,
                          double h, double& divv, Vec3& rot) {
  using simd::Vd;
  const double hinv = 1.0 / h, dwnorm = Kernel::norm * hinv * hinv * hinv * hinv;
  Vd div = 0.0, rx = 0.0, ry = 0.0, rz = 0.0;
  for (std::size_t k = 0; k < n; k += simd::kWidth) {
    const Vd d2 = simd::load(r2 + k);
    const auto apart = d2 > 0.0;
    const Vd rinv = simd::select(apart, 1.0 / simd::sqrt(simd::select(apart, d2, Vd(1.0))), Vd(0.0));
    // m_j W'(r, h) / r; zero beyond h (dshape) and for padding (m = 0)
    const Vd fac = simd::load(m + k) * dwnorm * Kernel::dshape(d2 * rinv * hinv) * rinv;
    const Vd ex = simd::load(dx + k), ey = simd::load(dy + k), ez = simd::load(dz + k);
    const Vd ux = vi.x - simd::load(vx + k), uy = vi.y - simd::load(vy + k), uz = vi.z - simd::load(vz + k);
    div -= fac * (ex * ux + ey * uy + ez * uz);
    rx += fac * (uy * ez - uz * ey);
    ry += fac * (uz * ex - ux * ez);
    rz += fac * (ux * ey - uy * ex);
  }
  divv = simd::sum(div);
  rot = {simd::sum(rx), simd::sum(ry), simd::sum(rz)};
}

}  // namespace detail

namespace detail {

// The candidate set of a search with the data the density pass needs, padded to whole lanes.
struct CandidateData {
  GroupCandidates set;
  std::vector<double> m;
  double radius = 0;  // every image within this radius of the searched box is in the set

  void fill(const GasSet& gas) {
    const std::size_t n = set.n;
    set.pad(kLanes);
    const std::size_t pad = (n + kLanes - 1) / kLanes * kLanes;
    if (m.size() < pad) m.resize(pad + pad / 2);
    for (std::size_t k = 0; k < n; ++k) m[k] = gas.mass[neighbour_index(set.packed[k])];
    for (std::size_t k = n; k < pad; ++k) m[k] = 0;
  }
  std::size_t padded() const { return (set.n + kLanes - 1) / kLanes * kLanes; }
};

// The h solve of one particle at a time, on a candidate set shared with its group (or its
// own, when h outgrows the group's search radius). Of the set, the candidates within
// search_margin x h of the particle are selected once (again only if h outgrows them) into
// contiguous buffers, on which the h iterations, the velocity sums and the list are done:
// the group's set holds several times the particles within h. The kernel vanishes beyond
// h, so the sums need no further cut; the particle itself is in the set at r = 0 and gives
// the self term.
template <class Kernel, class Finder>
class DensitySolver {
 public:
  // Entries go to `pool` (one per thread; begin[i] is an offset into it until merged).
  DensitySolver(GasSet& gas, const Finder& finder, const DensityConfig& cfg, NeighbourLists& lists, EntryVector& pool,
                DensityReport& report)
      : gas_(gas), finder_(finder), cfg_(cfg), lists_(lists), pool_(pool), report_(report) {
    const std::size_t n_local = gas.n_local;
    double mean_mass = cfg.mean_mass;
    if (!(mean_mass > 0)) {
      double total = 0;
      for (std::size_t i = 0; i < n_local; ++i) total += gas.mass[i];
      mean_mass = total / static_cast<double>(n_local);
    }
    ngb_per_w_ = 4.0 * std::numbers::pi / 3.0 * Kernel::norm / mean_mass;  // N = ngb_per_w sum m shape
    n_des_ = cfg.des_num_ngb;
    n_low_ = n_des_ - cfg.max_num_ngb_deviation;
    n_high_ = n_des_ + cfg.max_num_ngb_deviation;
    // A particle alone in its kernel already counts (4 pi/3) norm shape(0) neighbours (10.7
    // for the cubic spline): a target below that has no solution.
    const double self_ngb = 4.0 * std::numbers::pi / 3.0 * Kernel::norm * Kernel::shape(0.0);
    if (n_high_ <= self_ngb)
      throw Error("SPH density: DesNumNgb + MaxNumNgbDeviation = " + std::to_string(n_high_) +
                  " is not above the " + std::to_string(self_ngb) + " neighbours a particle counts alone with the " +
                  Kernel::name + " kernel");
    h_min_ = std::max(0.0, cfg.min_smoothing_length);
    r_max_ = finder.max_search_radius();
    if (h_min_ >= r_max_)
      throw Error("SPH density: the smallest smoothing length " + std::to_string(h_min_) +
                  " (MinGasHsmlFractional x 2.8 x SofteningGas) is not below the periodic box length");
    // The cap: where no new particle enters (0 when all gas sits at one point), or the
    // configured one; never below the floor.
    h_cap_ = std::min<double>(finder.max_useful_radius(), r_max_);
    if (cfg.max_smoothing_length > 0)
      h_cap_ = h_cap_ > 0 ? std::min(h_cap_, cfg.max_smoothing_length) : std::min(cfg.max_smoothing_length, r_max_);
    h_cap_ = std::max(h_cap_, h_min_);
    margin_ = std::max(1.0, cfg.search_margin);
    h_guess_factor_ = std::cbrt(3.0 * n_des_ / (4.0 * std::numbers::pi));
  }

  // The first h of particle i (its h, or a guess), within the bounds.
  double first_h(std::size_t i) const {
    double h = gas_.smoothing_length[i];
    if (!(h > 0) || !std::isfinite(h)) {
      if (cfg_.initial_smoothing_length > 0) {
        h = cfg_.initial_smoothing_length;
      } else if constexpr (requires { finder_.spacing_at(gas_.position[i]); }) {
        h = h_guess_factor_ * finder_.spacing_at(gas_.position[i]);
      } else {
        h = h_cap_ * 0.01;
      }
    }
    return std::clamp(h, std::max(h_min_, std::numeric_limits<double>::min()), h_max(h));
  }
  // Radius of the candidate search for a particle starting at h.
  double search_radius(double h) const { return std::min(h * margin_, r_max_); }

  // Searches the candidates of the box [lo, hi] within radius into c.
  void search(const Vec3& lo, const Vec3& hi, double radius, CandidateData& c) const {
    c.set.clear();
    finder_.find_box(lo, hi, radius, c.set);
    c.radius = radius;
    c.fill(gas_);
  }

  // Solves particle i from h on the candidates `shared` (covering shared.radius around x_i).
  void solve(std::size_t i, double h, const CandidateData& shared) {
    const Vec3 xi = gas_.position[i];
    const double hmax = h_max(h);
    if (!(h_cap_ > 0) && !(gas_.smoothing_length[i] > 0) && !(cfg_.initial_smoothing_length > 0) &&
        !requires { finder_.spacing_at(xi); })
      throw Error("SPH density: " + describe_particle(gas_, i) +
                  " has no other gas particle in reach and no smoothing length to start from (give HSML in "
                  "the ICs, or a cap on h)");
    const CandidateData* c = &shared;
    if (cfg_.canonical_order)
      canonical_select(c, xi, h);
    else
      select(*c, xi, std::min(c->radius, search_radius(h)));

    // Coincident particles: N(h -> 0) = ngb_per_w shape(0) x (mass at r = 0, self included).
    const double n_at_zero = ngb_per_w_ * Kernel::shape(0.0) * zero_distance_mass();
    bool at_floor = false, at_cap = false;
    if (n_at_zero > n_high_) {
      if (h_min_ > 0) {
        h = h_min_;
        at_floor = true;
      } else {
        std::size_t count = 0;
        for (std::size_t k = 0; k < n_sel_; ++k) count += r2_[k] == 0;
        throw Error("SPH density: " + describe_particle(gas_, i) + " shares its position with " +
                    std::to_string(count - 1) + " other gas particles: they alone hold more than DesNumNgb + "
                    "MaxNumNgbDeviation neighbours at any h, so the density is undefined (set "
                    "MinGasHsmlFractional > 0 for a floor on h, or fix the ICs)");
      }
    }

    double lo = 0, hi = std::numeric_limits<double>::infinity();
    NeighbourSums<Kernel> s;
    int evaluations = 0;
    for (;;) {
      if (cfg_.canonical_order) {
        if (h > sel_radius_ && sel_radius_ < r_max_) canonical_select(c, xi, h);  // h outgrew the selection
      } else if (h > c->radius * (1 + 1e-15) && c->radius < r_max_) {  // h outgrew the candidates
        search(xi, xi, search_radius(h), own_);
        ++report_.searches;
        c = &own_;
        select(*c, xi, c->radius);
      } else if (h > sel_radius_ && sel_radius_ < c->radius) {  // h outgrew the selection
        select(*c, xi, std::min(c->radius, search_radius(h)));
      }
      s = kernel_sums<Kernel>(r2_.data(), m_.data(), padded(n_sel_), h);
      ++evaluations;
      if (at_floor) break;
      const double n_ngb = ngb_per_w_ * s.w;
      if (n_ngb >= n_low_ && n_ngb <= n_high_) break;
      if (n_ngb < n_low_) {
        if (h >= hmax) { at_cap = true; break; }
        lo = h;
      } else {
        if (h <= h_min_) { at_floor = true; break; }
        hi = h;
      }
      if (evaluations >= cfg_.max_iterations) {
        std::ostringstream o;
        o.precision(10);
        o << "SPH density: " << describe_particle(gas_, i) << ": the smoothing length did not converge in "
          << evaluations << " iterations (h = " << h << ", weighted neighbour number " << n_ngb << ", bracket ["
          << lo << ", " << hi << "])";
        throw Error(o.str());
      }
      // Newton in ln h: d ln N / d ln h = 3 x (-sum m q dshape) / (3 sum m shape) = 3 / f.
      const double dlnn_dlnh = -s.qdw / s.w;
      double h_new;
      if (dlnn_dlnh > 1e-3) {
        const double factor = std::exp(std::log(n_des_ / n_ngb) / dlnn_dlnh);
        h_new = h * std::clamp(factor, 0.5, 2.0);
      } else {
        h_new = n_ngb < n_des_ ? 2.0 * h : 0.5 * h;  // no neighbour inside h: grow
      }
      if (lo > 0 && std::isfinite(hi) && !(h_new > lo && h_new < hi))
        h_new = std::cbrt(0.5 * (lo * lo * lo + hi * hi * hi));  // bisection in h^3 (Gadget-2)
      h = std::clamp(h_new, std::max(h_min_, std::numeric_limits<double>::min()), hmax);
      if (lo > 0 && std::isfinite(hi) && hi - lo <= 1e-12 * hi) break;  // window narrower than round-off
    }

    // Final values at h (the sums above are at this h).
    const double hinv = 1.0 / h, hinv3 = hinv * hinv * hinv;
    const double rho = Kernel::norm * hinv3 * s.w;
    const double denom = -s.qdw / (3.0 * s.w);  // f_i^-1
    const bool h_fixed = at_floor || at_cap;
    gas_.smoothing_length[i] = h;
    gas_.density[i] = rho;
    gas_.grad_h_factor[i] = (!h_fixed && denom > 0) ? 1.0 / denom : 1.0;
    gas_.num_ngb[i] = ngb_per_w_ * s.w;

    // div v, curl v (Gadget-2 density.c) over r < h, and the list (self excluded).
    double divv = 0;
    Vec3 rot{};
    gather_selected(*c, xi);
    velocity_sums<Kernel>(r2_.data(), dx_.data(), dy_.data(), dz_.data(), m_.data(), vx_.data(), vy_.data(),
                          vz_.data(), padded(n_sel_), gas_.velocity[i], h, divv, rot);
    const double h2 = h * h;
    const std::uint32_t self = pack_neighbour(static_cast<std::uint32_t>(i), kNoImage);
    const std::size_t start = pool_.size();
    pool_.resize(start + n_sel_ + 16);
    const std::size_t kept = simd::compact_within(packed_.data(), r2_.data(), n_sel_, h2, self, pool_.data() + start);
    pool_.resize(start + kept);
    lists_.begin[i] = start;
    lists_.count[i] = static_cast<std::uint32_t>(kept);
    lists_.has_list[i] = 1;
    gas_.div_v[i] = divv / rho;
    gas_.curl_v[i] = norm(rot) / rho;

    ++report_.particles;
    report_.evaluations += static_cast<std::size_t>(evaluations);
    report_.max_evaluations = std::max(report_.max_evaluations, evaluations);
    report_.at_max_h += at_cap;
    report_.at_min_h += at_floor;
    if (at_cap) report_.first_isolated = std::min(report_.first_isolated, i);
    report_.min_h = std::min(report_.min_h, h);
    report_.max_h = std::max(report_.max_h, h);
    report_.max_density = std::max(report_.max_density, rho);
  }

 private:
  // All gas at one point and no cap: h stays where it is (it cannot matter).
  double h_max(double h) const { return h_cap_ > 0 ? h_cap_ : (h > 0 ? h : 1.0); }

  static std::size_t padded(std::size_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

  // Selects the candidates with r < radius of x, in order, into sel_, r2_ and m_ (padded
  // with zeros), r^2 = |x - (x_j + s L)|^2 computed as find() computes it (with blocks, eight
  // candidates at a time).
  void select(const CandidateData& c, const Vec3& x, double radius) {
    const GroupCandidates& g = c.set;
    const std::size_t n = g.n;
    if (sel_.size() < n + kLanes) {
      const std::size_t cap = n + n / 2 + kLanes;
      sel_.resize(cap);
      for (auto* v : {&r2_, &m_, &dx_, &dy_, &dz_, &vx_, &vy_, &vz_}) v->resize(cap);
      packed_.resize(cap);
    }
    const double r2max = radius * radius;
    std::size_t m = 0;
    using namespace simd;
    const D8 cx = splat(x.x), cy = splat(x.y), cz = splat(x.z);
    const auto select_run = [&](std::size_t begin, std::size_t end) {
      if constexpr (kBlocks) {
        const D8 limit = splat(r2max);
        for (std::size_t k = begin; k < end; k += kBlock) {
          const Lanes valid = first_lanes(end - k);
          const D8 r2 = norm2(cx - load(&g.x[k], valid), cy - load(&g.y[k], valid), cz - load(&g.z[k], valid));
          const Lanes inside = less(r2, limit, valid);
          m += store_selected(inside, into(&r2_[m], r2), into(&m_[m], load(&c.m[k], valid)),
                              into(&sel_[m], iota(static_cast<std::uint32_t>(k))));
        }
      } else {
        for (std::size_t k = begin; k < end; ++k) {  // branch-free compaction
          const double dx = x.x - g.x[k], dy = x.y - g.y[k], dz = x.z - g.z[k];
          const double r2 = dx * dx + dy * dy + dz * dz;
          sel_[m] = static_cast<std::uint32_t>(k);
          r2_[m] = r2;
          m_[m] = c.m[k];
          m += r2 < r2max;
        }
      }
    };
    if (g.runs.empty()) {
      select_run(0, n);
    } else {
      // Runs beyond the radius are skipped: every entry of a run is at least as far as its box
      // (the rounded distances are monotonic in the coordinates; the margin covers a
      // different contraction of the sums into fused multiply-adds), so none would be selected.
      // With blocks, eight run boxes at a time: one mask of the runs to scan instead of a
      // hard-to-predict branch per run.
      const GroupCandidates::Runs& runs = g.runs;
      const double run_r2max = r2max * (1 + 1e-12);
      const std::size_t n_runs = runs.size();
      if constexpr (kBlocks) {
        const D8 run_limit = splat(run_r2max), zero = splat(0.0);
        for (std::size_t r = 0; r < n_runs; r += kBlock) {
          const Lanes valid = first_lanes(n_runs - r);
          const auto gap = [&](const D8& centre, int k) {
            return max(zero, max(load(&runs.lo[k][r], valid) - centre, centre - load(&runs.hi[k][r], valid)));
          };
          for (Lanes near = less(norm2(gap(cx, 0), gap(cy, 1), gap(cz, 2)), run_limit, valid); near;
               near &= near - 1) {
            const std::size_t q = r + static_cast<std::size_t>(std::countr_zero(near));
            select_run(runs.begin[q], runs.end[q]);
          }
        }
      } else {
        for (std::size_t r = 0; r < n_runs; ++r) {
          double d2 = 0;
          for (int k = 0; k < 3; ++k) {
            const double d = std::max({0.0, runs.lo[k][r] - x[k], x[k] - runs.hi[k][r]});
            d2 += d * d;
          }
          if (d2 < run_r2max) select_run(runs.begin[r], runs.end[r]);
        }
      }
    }
    n_sel_ = m;
    sel_radius_ = radius;
    for (std::size_t q = m; q < padded(m); ++q) r2_[q] = m_[q] = 0;
  }
  // canonical_order: the selection is every candidate within search_radius(h) of x_i (the
  // group's set when it reaches that far, else a search of its own), so its members and
  // their order (the finder's global one) depend on x_i and h alone, not on the group.
  void canonical_select(const CandidateData*& c, const Vec3& x, double h) {
    const double radius = search_radius(h);
    if (c->radius < radius) {
      search(x, x, radius, own_);
      ++report_.searches;
      c = &own_;
    }
    select(*c, x, radius);
  }
  // The separations, velocities and entries of the selection (padding: zero).
  void gather_selected(const CandidateData& c, const Vec3& x) {
    const GroupCandidates& g = c.set;
    for (std::size_t q = 0; q < n_sel_; ++q) {
      const std::uint32_t k = sel_[q];
      dx_[q] = x.x - g.x[k]; dy_[q] = x.y - g.y[k]; dz_[q] = x.z - g.z[k];  // as select()
      packed_[q] = g.packed[k];
      const Vec3& v = gas_.velocity[neighbour_index(g.packed[k])];
      vx_[q] = v.x; vy_[q] = v.y; vz_[q] = v.z;
    }
    for (std::size_t q = n_sel_; q < padded(n_sel_); ++q) dx_[q] = dy_[q] = dz_[q] = vx_[q] = vy_[q] = vz_[q] = 0;
  }
  double zero_distance_mass() const {
    simd::Vd mass = 0.0;  // padding has m = 0
    for (std::size_t k = 0; k < padded(n_sel_); k += simd::kWidth)
      mass += simd::select(simd::load(&r2_[k]) == 0.0, simd::load(&m_[k]), simd::Vd(0.0));
    return simd::sum(mass);
  }

  GasSet& gas_;
  const Finder& finder_;
  const DensityConfig& cfg_;
  NeighbourLists& lists_;
  EntryVector& pool_;
  DensityReport& report_;
  double ngb_per_w_ = 0, n_des_ = 0, n_low_ = 0, n_high_ = 0, h_min_ = 0, r_max_ = 0, h_cap_ = 0, margin_ = 1;
  double h_guess_factor_ = 1;
  CandidateData own_;
  std::vector<std::uint32_t> sel_;    // the selection: candidate numbers with r < sel_radius_
  std::size_t n_sel_ = 0;
  double sel_radius_ = 0;
  std::vector<double> r2_, m_, dx_, dy_, dz_, vx_, vy_, vz_;  // per selected candidate
  std::vector<std::uint32_t> packed_;
};

}  // namespace detail

template <class Kernel, GroupNeighbourFinder Finder>
DensityReport compute_density(GasSet& gas, const Finder& finder, const DensityConfig& cfg, NeighbourLists& lists) {
  const std::size_t n_local = gas.n_local;
  DensityReport report;
  lists.reset(gas.size());
  if (n_local == 0) return report;
  if (!cfg.active.empty() && cfg.active.size() < n_local)
    throw Error("SPH density: the active flags cover fewer particles than the local gas");
  auto wanted = [&](std::size_t i) { return i < n_local && (cfg.active.empty() || cfg.active[i]); };

  // Particles close in space share one search: the finder's groups (cells, tree leaves),
  // each searched once around its bounding box. Chunks of groups go to the threads.
  // Thread 0 writes its entries straight into lists.entries, the others into pools of their
  // own, appended at the end.
  struct alignas(64) ThreadState {  // one per thread, as sph::Candidates
    DensityReport report;
    std::vector<std::uint32_t> solved, members;
    std::vector<double> first_h;
    detail::CandidateData shared;
  };
  const int threads = std::max(1, cfg.threads);
  std::vector<ThreadState> state(static_cast<std::size_t>(threads));
  std::vector<EntryVector> thread_entries(static_cast<std::size_t>(threads - 1));
  std::vector<std::unique_ptr<detail::DensitySolver<Kernel, Finder>>> solvers;
  for (int t = 0; t < threads; ++t) {
    EntryVector& pool = t == 0 ? lists.entries : thread_entries[static_cast<std::size_t>(t - 1)];
    pool.clear();
    // Thread 0's pool becomes the whole array: room for all (the merge then moves nothing).
    pool.reserve(static_cast<std::size_t>(static_cast<double>(n_local) / (t == 0 ? 1 : threads) *
                                          cfg.des_num_ngb * 1.2));
    solvers.push_back(std::make_unique<detail::DensitySolver<Kernel, Finder>>(
        gas, finder, cfg, lists, pool, state[static_cast<std::size_t>(t)].report));
  }
  const std::size_t n_groups = finder.groups(), per_chunk = chunk_size(n_groups, threads, 16, 256);
  parallel_chunks(threads, (n_groups + per_chunk - 1) / per_chunk, [&](int t, std::size_t chunk) {
    ThreadState& st = state[static_cast<std::size_t>(t)];
    auto& solver = *solvers[static_cast<std::size_t>(t)];
    for (std::size_t gi = chunk * per_chunk; gi < std::min(n_groups, (chunk + 1) * per_chunk); ++gi) {
      const std::span<const std::uint32_t> group = finder.group(gi);
      st.members.clear();
      for (std::uint32_t i : group)
        if (wanted(i)) st.members.push_back(i);
      if (st.members.empty()) continue;
      st.first_h.resize(st.members.size());
      Vec3 lo = gas.position[st.members[0]], hi = lo;
      double radius = 0;
      for (std::size_t k = 0; k < st.members.size(); ++k) {
        const Vec3& x = gas.position[st.members[k]];
        for (int d = 0; d < 3; ++d) { lo[d] = std::min(lo[d], x[d]); hi[d] = std::max(hi[d], x[d]); }
        st.first_h[k] = solver.first_h(st.members[k]);
        radius = std::max(radius, solver.search_radius(st.first_h[k]));
      }
      solver.search(lo, hi, radius, st.shared);
      ++st.report.group_searches;
      st.report.candidates += st.shared.set.n;
      for (std::size_t k = 0; k < st.members.size(); ++k) {
        solver.solve(st.members[k], st.first_h[k], st.shared);
        st.solved.push_back(st.members[k]);
      }
    }
  });

  // One entries array: the other threads' pools appended in thread order, copied in parallel.
  std::vector<std::size_t> offset(static_cast<std::size_t>(threads), lists.entries.size());
  for (int t = 1; t < threads; ++t)
    offset[static_cast<std::size_t>(t)] =
        offset[static_cast<std::size_t>(t - 1)] + (t == 1 ? 0 : thread_entries[static_cast<std::size_t>(t - 2)].size());
  if (threads > 1) {
    lists.entries.resize(offset.back() + thread_entries.back().size());
    parallel_chunks(threads, static_cast<std::size_t>(threads - 1), [&](int, std::size_t c) {
      const std::size_t t = c + 1;
      const EntryVector& pool = thread_entries[t - 1];
      std::copy(pool.begin(), pool.end(), lists.entries.begin() + static_cast<std::ptrdiff_t>(offset[t]));
      for (std::uint32_t i : state[t].solved) lists.begin[i] += offset[t];
    });
  }
  for (const auto& st : state) {
    const DensityReport& r = st.report;
    report.particles += r.particles;
    report.evaluations += r.evaluations;
    report.searches += r.searches;
    report.group_searches += r.group_searches;
    report.candidates += r.candidates;
    report.max_evaluations = std::max(report.max_evaluations, r.max_evaluations);
    report.at_max_h += r.at_max_h;
    report.at_min_h += r.at_min_h;
    report.min_h = std::min(report.min_h, r.min_h);
    report.max_h = std::max(report.max_h, r.max_h);
    report.max_density = std::max(report.max_density, r.max_density);
    report.first_isolated = std::min(report.first_isolated, r.first_isolated);
  }
  report.neighbours = lists.entries.size();
  return report;
}

}  // namespace gcturb::sph
