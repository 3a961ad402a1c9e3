// SPH forces: Gadget-2's momentum and entropy equations (Springel & Hernquist 2002;
// Springel 2005 eqs. 7, 9-15; thesis eq. 2.5 with P -> P - P_ext, section 2.2.2).
//
//   dv_i/dt = - sum_j m_j [ f_i (P_i - P_ext)/rho_i^2 grad_i W_ij(h_i)
//                         + f_j (P_j - P_ext)/rho_j^2 grad_i W_ij(h_j)
//                         + Pi_ij grad_i Wbar_ij ],          Wbar = (W(h_i) + W(h_j)) / 2
//   (in the P_ext parts rho_i, rho_j floored at a fraction of the pressure-balance density:
//   sph/external_pressure.hpp; docs/physics.md, "External pressure")
//   dA_i/dt = (gamma - 1)/rho_i^(gamma-1) x 1/2 sum_j m_j Pi_ij v_ij . grad_i Wbar_ij
//
// Monaghan-Balsara viscosity (Springel 2005 eq. 14 with the Balsara 1995 switch, as Gadget-2
// writes it): for approaching pairs (w_ij = v_ij . r_ij / |r_ij| < 0)
//   Pi_ij = -(alpha/2) v_sig w_ij / rho_ij x (F_i + F_j)/2,  v_sig = c_i + c_j - 3 w_ij,
//   rho_ij = (rho_i + rho_j)/2, F_i = |div v|_i / (|div v|_i + |curl v|_i + 1e-4 c_i / h_i),
// and 0 for receding pairs (F_i = 1 with BalsaraSwitch 0: Monaghan 1992); optionally Gadget-2's limiter, which keeps the viscous
// deceleration of a pair within one step from exceeding its approach speed. The signal
// velocity max_j [c_i + c_j - 3 min(w_ij, 0)] (at least c_i) sets the Courant step
// dt = 2 CourantFac h_i / v_sig,max (Gadget-2's timestep.c, with h the kernel support).
//
// Pairs: j with r_ij < max(h_i, h_j): the density list of i (r < h_i) and i's force partners
// (h_i <= r < h_j), found here by transposing the lists and by a reverse search around the
// particles that have none. Each particle gathers its pairs' data into contiguous buffers and
// sums with vector types (sph/simd.hpp), so the pair arithmetic vectorises; particles are
// spread over threads, each writing only its own results.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "sph/external_pressure.hpp"
#include "sph/gas_set.hpp"
#include "sph/neighbour_tree.hpp"
#include "sph/neighbours.hpp"
#include "sph/simd.hpp"
#include "sph/threads.hpp"

namespace gcturb::sph {

struct ForceConfig {
  double art_bulk_visc_const = 0.75;          // ArtBulkViscConst (alpha)
  bool balsara_switch = true;                 // BalsaraSwitch: F_i as below; false: F_i = 1
  std::span<const double> timestep = {};      // per particle (local + imported): Gadget-2's
                                              // viscosity limiter uses max(dt_i, dt_j); empty: off
  std::span<const std::uint8_t> active = {};  // local particles to compute (empty: all)
  int threads = 1;                            // threads of this rank (results do not depend on it)
  // Pairs summed in (ID, image) order (RankCountInvariant 1): the density lists come sorted
  // (DensityConfig::canonical_order), the force partners are sorted here, so a particle's
  // sums do not depend on which particles its rank holds.
  bool canonical_order = false;
};

struct alignas(64) ForceReport {  // one per thread, as sph::Candidates
  std::size_t particles = 0;
  std::size_t pairs = 0;     // pair evaluations (i, j), both lists
  std::size_t partners = 0;  // of which pairs with h_i <= r_ij < h_j
  double max_signal_velocity = 0;
};

// Gadget-2's Courant step: dt = 2 CourantFac h / v_sig,max (h the kernel support).
inline double courant_timestep(double courant_fac, double h, double max_signal_velocity) {
  return max_signal_velocity > 0 ? 2.0 * courant_fac * h / max_signal_velocity
                                 : std::numeric_limits<double>::infinity();
}

namespace detail {

// Pair buffers of one particle, sized in whole lanes.
struct alignas(64) PairBuffers {  // one per thread, as sph::Candidates
  std::vector<double> dx, dy, dz, dvx, dvy, dvz, m, hinv, pf, c, rho, bal, dt;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // canonical_order: the partners' sort
  void ensure(std::size_t n) {
    if (dx.size() >= n) return;
    const std::size_t cap = n + n / 2 + kLanes;
    for (auto* v : {&dx, &dy, &dz, &dvx, &dvy, &dvz, &m, &hinv, &pf, &c, &rho, &bal, &dt}) v->resize(cap);
  }
};

// r^2 of the pair (i, j) with j seen from i in image `code`, computed exactly as the finder
// computes it for a search centred on x_i, so a pair is in i's list iff this is < h_i^2.
inline double pair_r2(const Vec3& xi, const Vec3& xj, const Vec3& shift) {
  const double dx = xi.x - (xj.x + shift.x), dy = xi.y - (xj.y + shift.y), dz = xi.z - (xj.z + shift.z);
  return dx * dx + dy * dy + dz * dz;
}

struct PairSums {
  Vec3 acc;
  double heating = 0;  // 1/2 sum_j m_j Pi_ij v_ij . grad_i Wbar_ij
  double compression = 0;  // sum_j m_j v_ij . grad_i W_ij(h_i), the SPH estimate of -rho_i div v_i
  double max_signal_velocity = 0;
};

// The pair loop of one particle over its gathered pairs (padded to whole lanes).
template <class Kernel, bool Limiter>
inline PairSums pair_sums(const PairBuffers& b, std::size_t padded, const ForceSource& si, double alpha) {
  using simd::Vd;
  const double hinv_i = si.hinv, dwnorm_i = Kernel::norm * hinv_i * hinv_i * hinv_i * hinv_i;
  const double c_i = si.c, rho_i = si.rho, bal_i = si.balsara, pf_i = si.pf, m_i = si.mass, dt_i = si.dt;
  Vd ax = 0.0, ay = 0.0, az = 0.0, heat = 0.0, compress = 0.0, vmax = c_i;
  for (std::size_t k = 0; k < padded; k += simd::kWidth) {
    const Vd dx = simd::load(&b.dx[k]), dy = simd::load(&b.dy[k]), dz = simd::load(&b.dz[k]);
    const Vd r2 = dx * dx + dy * dy + dz * dz;
    const auto apart = r2 > 0.0;
    const Vd rinv = simd::select(apart, 1.0 / simd::sqrt(simd::select(apart, r2, Vd(1.0))), Vd(0.0));
    const Vd r = r2 * rinv;
    const Vd hinv_j = simd::load(&b.hinv[k]), h2inv_j = hinv_j * hinv_j;
    const Vd dwi = dwnorm_i * Kernel::dshape(r * hinv_i);  // 0 for r >= h_i
    const Vd dwj = Kernel::norm * h2inv_j * h2inv_j * Kernel::dshape(r * hinv_j);
    const Vd vdotr = dx * simd::load(&b.dvx[k]) + dy * simd::load(&b.dvy[k]) + dz * simd::load(&b.dvz[k]);
    const Vd w = simd::stdx::min(vdotr * rinv, Vd(0.0));  // approach speed along r_ij (<= 0)
    const Vd vsig = c_i + simd::load(&b.c[k]) - 3.0 * w;
    vmax = simd::stdx::max(vmax, vsig);
    const Vd mj = simd::load(&b.m[k]);
    // Pi_ij = -(alpha/2) v_sig w / rho_ij x (F_i + F_j)/2 (Springel 2005 eq. 14)
    Vd visc = 0.25 * alpha * vsig * (-w) * (bal_i + simd::load(&b.bal[k])) / (0.5 * (rho_i + simd::load(&b.rho[k])));
    const Vd dwsum = dwi + dwj;
    if constexpr (Limiter) {
      const Vd dtij = simd::stdx::max(Vd(dt_i), simd::load(&b.dt[k]));
      const auto limit = (vdotr < 0.0) && (dtij > 0.0) && (dwsum < 0.0);
      const Vd den = simd::select(limit, 0.5 * (m_i + mj) * dwsum * r * dtij, Vd(-1.0));
      visc = simd::select(limit, simd::stdx::min(visc, 0.5 * vdotr / den), visc);
    }
    const Vd hfc_visc = 0.5 * mj * visc * dwsum * rinv;
    const Vd hfc = hfc_visc + mj * (pf_i * dwi + simd::load(&b.pf[k]) * dwj) * rinv;
    ax -= hfc * dx;
    ay -= hfc * dy;
    az -= hfc * dz;
    heat += 0.5 * hfc_visc * vdotr;
    compress += mj * dwi * rinv * vdotr;
  }
  return {{simd::sum(ax), simd::sum(ay), simd::sum(az)}, simd::sum(heat), simd::sum(compress), simd::max_of(vmax)};
}

// A chunk's pairs of the partner search, filled as locals and put back when done: the
// chunks' vectors lie side by side, and a thread appending to one while another appends to
// its neighbour would share the cache line of their ends with it at every append.
struct ChunkPairs {
  EntryVector &kept_i, &kept_entry;
  EntryVector i, entry;
  ChunkPairs(EntryVector& chunk_i, EntryVector& chunk_entry) : kept_i(chunk_i), kept_entry(chunk_entry) {
    i.swap(chunk_i);
    entry.swap(chunk_entry);
    i.clear();
    entry.clear();
  }
  ChunkPairs(const ChunkPairs&) = delete;
  ChunkPairs& operator=(const ChunkPairs&) = delete;
  ~ChunkPairs() {
    kept_i.swap(i);
    kept_entry.swap(entry);
  }
};

}  // namespace detail

namespace detail {
// The working arrays of find_force_partners.
struct PartnerScratch {
  std::vector<double> h2;
  std::vector<EntryVector> chunk_i, chunk_entry;  // per chunk of j
  std::vector<std::uint32_t> active_index;        // the active gas and its positions
  std::vector<Vec3> active_position;
  std::vector<std::size_t> fill;                  // the counting sort's write positions
  std::vector<EntryVector> reach_i, reach_entry;  // found from the active side, per chunk of i
  std::vector<double> reach_radius;               // the gas without a list: its h; others 0
  std::vector<std::size_t> middle;                // per active i: where its reached pairs begin
  NeighbourReach reach;
};
}  // namespace detail

// Which side finds the pairs of a j without a density list (the results are the same);
// from_active needs a finder that can (NeighbourTree) and holds every particle of the set.
enum class PartnerSearch { automatic, from_inactive, from_active };
// automatic: from the active side below this fraction of the gas active (on the evolved 1e6
// CMZ state, docs/scene_runs.md: faster at 2% active, slower at 9%).
inline constexpr double kFromActiveBelow = 0.05;

// Finds i's force partners (h_i <= r_ij < h_j) into lists.partner_*; needs the density lists
// and h of every particle (imported ones from their owners).
template <NeighbourFinder Finder>
std::size_t find_force_partners(const GasSet& gas, NeighbourLists& lists, const Finder& finder,
                                std::span<const std::uint8_t> active, int threads = 1,
                                PartnerSearch search = PartnerSearch::automatic) {
  const std::size_t n_local = gas.n_local, n_all = gas.size();
  const ImageShifts& shifts = finder.shifts();
  const std::vector<Vec3>& x = gas.position;
  auto wanted = [&](std::uint32_t i) { return i < n_local && (active.empty() || active[i]); };
  // Working arrays, freed at the end (the heap keeps their memory for the passes that follow:
  // src/core/heap.hpp).
  detail::PartnerScratch scratch;
  // h^2 as the density pass computes it (a pair is in i's list iff r^2 < h_i * h_i); for a
  // local particle that is not active, +infinity, so that the test on h_i below leaves it out
  // of the transposed lists (and the vector path needs no active flags).
  std::vector<double>& h2 = scratch.h2;
  h2.resize(n_all);
  const std::size_t fill_chunk = 65536;
  parallel_chunks(threads, (n_all + fill_chunk - 1) / fill_chunk, [&](int, std::size_t c) {
    for (std::size_t p = c * fill_chunk; p < std::min(n_all, (c + 1) * fill_chunk); ++p)
      h2[p] = p < n_local && !active.empty() && !active[p] ? std::numeric_limits<double>::infinity()
                                                           : gas.smoothing_length[p] * gas.smoothing_length[p];
  });
  // Individual time steps: a j without a density list (inactive, or imported) looks for its
  // partners among the active ones only, instead of finding all its neighbours in the whole
  // set and dropping the inactive (which costs the same whatever the active count). With
  // fewer active than such j, the other way round is cheaper: each active i finds the j
  // whose h_j reaches it (NeighbourTree::find_reaching), with r_ij computed from j's side as
  // j's search would. Either way the same pairs result, and the sorts below put them in the
  // same order (each i's partners in ascending j).
  constexpr bool kReaching = requires(const Finder& f, const Vec3& c, const NeighbourReach& r, Candidates& out) {
    f.find_reaching(c, r, out);
  };
  std::vector<std::uint32_t>& active_index = scratch.active_index;
  std::optional<NeighbourTree> active_tree;
  active_index.clear();
  bool from_active = false;
  if (!active.empty()) {
    for (std::uint32_t i = 0; i < n_local; ++i)
      if (active[i]) active_index.push_back(i);
    // (not when gas was imported after the finder was built: that j is not in it)
    if constexpr (kReaching)
      from_active = finder.size() == n_all && search != PartnerSearch::from_inactive &&
                    (search == PartnerSearch::from_active ||
                    kFromActiveBelow * static_cast<double>(n_all) > static_cast<double>(active_index.size()));
    if (!from_active && active_index.size() < n_local) {
      std::vector<Vec3>& active_x = scratch.active_position;
      active_x.clear();
      for (std::uint32_t i : active_index) active_x.push_back(x[i]);
      active_tree.emplace(active_x, finder.box(), threads);
    }
  }
  // Pairs (i, j seen from i) per chunk of j, merged in chunk order: the same for any thread
  // count. From the active side, only the j with a list (the active) are visited here.
  const std::size_t n_visited = from_active ? active_index.size() : n_all;
  const std::size_t per_chunk = chunk_size(n_visited, threads, 512, 4096), chunks = (n_visited + per_chunk - 1) / per_chunk;
  auto& chunk_i = scratch.chunk_i;
  auto& chunk_entry = scratch.chunk_entry;
  if (chunk_i.size() < chunks) {
    chunk_i.resize(chunks);
    chunk_entry.resize(chunks);
  }
  // The partners among j's list entries i: i local (and active) with h_i not clearly above
  // h_j (h2_limit) and r_ij >= h_i, the separation from i's side as its search computed it.
  // Appends i to pair_i and (j seen from i) to pair_entry. With blocks, eight entries at a
  // time with gathers (a branch on h_i and r_ij per entry is taken about half the time, in no
  // predictable order).
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  bool shifted = false;
  for (const Vec3& s : shifts.shift) shifted = shifted || s.x != 0 || s.y != 0 || s.z != 0;
  const auto transpose_list = [&](const std::uint32_t* e, std::uint32_t count, std::uint32_t ju, double h2_limit,
                                  EntryVector& pair_i, EntryVector& pair_entry) {
    using namespace simd;
    std::size_t m = pair_i.size();
    pair_i.resize(m + count + kBlock);
    pair_entry.resize(m + count + kBlock);
    if constexpr (kBlocks) {
      const double* xs = &x[0].x;
      const double* ss = &shifts.shift[0].x;
      const Vec3& xj = x[ju];
      const D8 limit = splat(h2_limit), xjx = splat(xj.x), xjy = splat(xj.y), xjz = splat(xj.z);
      const U8 index_mask = splat(kIndexMask), locals = splat(static_cast<std::uint32_t>(n_local));
      const U8 all_images = splat(std::uint32_t{26}), j_entry = splat(ju);
      for (std::uint32_t k = 0; k < count; k += kBlock) {
        const Lanes valid = first_lanes(count - k);
        const U8 entry = load(e + k, valid);
        const U8 i = entry & index_mask;
        const Lanes local = below(i, locals, valid);
        const D8 h2i = gather(h2.data(), i, local);
        const Lanes maybe = less_equal(h2i, limit, local);
        if (!maybe) continue;
        const U8 i3 = i + (i + i);
        const D8 xix = gather(xs, i3, maybe), xiy = gather(xs + 1, i3, maybe), xiz = gather(xs + 2, i3, maybe);
        const U8 code_from_i = all_images - shift_right<kImageShiftBits>(entry);
        D8 dx, dy, dz;  // x_i - (x_j + s L), as pair_r2
        if (shifted) {
          const U8 c3 = code_from_i + (code_from_i + code_from_i);
          dx = xix - (xjx + gather(ss, c3, maybe));
          dy = xiy - (xjy + gather(ss + 1, c3, maybe));
          dz = xiz - (xjz + gather(ss + 2, c3, maybe));
        } else {
          dx = xix - xjx;
          dy = xiy - xjy;
          dz = xiz - xjz;
        }
        const Lanes partner = greater_equal(norm2(dx, dy, dz), h2i, maybe);
        m += store_selected(partner, into(pair_i.data() + m, i),
                            into(pair_entry.data() + m, j_entry | shift_left<kImageShiftBits>(code_from_i)));
      }
    } else {
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t i = neighbour_index(e[k]);
        if (i >= n_local || h2[i] > h2_limit) continue;
        const int code_from_i = opposite_image(neighbour_image(e[k]));
        if (detail::pair_r2(x[i], x[ju], shifts.shift[code_from_i]) >= h2[i]) {
          pair_i[m] = i;
          pair_entry[m] = pack_neighbour(ju, code_from_i);
          ++m;
        }
      }
    }
    pair_i.resize(m);
    pair_entry.resize(m);
  };
  std::vector<Candidates> cands(static_cast<std::size_t>(std::max(threads, 1)));
  parallel_chunks(threads, chunks, [&](int t, std::size_t chunk) {
    detail::ChunkPairs pairs(chunk_i[chunk], chunk_entry[chunk]);
    EntryVector &pair_i = pairs.i, &pair_entry = pairs.entry;
    Candidates& cand = cands[static_cast<std::size_t>(t)];
    for (std::size_t v = chunk * per_chunk; v < std::min(n_visited, (chunk + 1) * per_chunk); ++v) {
      const std::size_t j = from_active ? active_index[v] : v;
      // The lists lie in the order the density pass solved them: fetch one a few ahead.
      if (const std::size_t ahead = from_active ? (v + 4 < n_visited ? active_index[v + 4] : n_all) : v + 4;
          ahead < lists.has_list.size() && lists.has_list[ahead])
        lists.prefetch(ahead);
      const double hj = gas.smoothing_length[j];
      const std::uint32_t ju = static_cast<std::uint32_t>(j);
      if (j < lists.has_list.size() && lists.has_list[j]) {
        // r < h_j; with h_j clearly below h_i the pair is in i's list (the margin covers the
        // rounding of r computed from j's side rather than i's), so only larger h_i matter.
        transpose_list(lists.entries.data() + lists.begin[j], lists.count[j], ju, hj * hj * (1 + 1e-12), pair_i,
                       pair_entry);
      } else if (hj > 0 && !from_active && !(active_tree && active_index.empty())) {
        cand.clear();
        const double radius = std::min<double>(hj, finder.max_search_radius());
        if (active_tree)
          active_tree->find(gas.position[j], radius, cand);
        else
          finder.find(gas.position[j], radius, cand);
        for (std::size_t k = 0; k < cand.n; ++k) {
          const std::uint32_t i =
              active_tree ? active_index[neighbour_index(cand.packed[k])] : neighbour_index(cand.packed[k]);
          const int code_from_j = neighbour_image(cand.packed[k]);
          if (!wanted(i) || (i == ju && code_from_j == kNoImage)) continue;
          const int code_from_i = opposite_image(code_from_j);
          if (detail::pair_r2(x[i], x[j], shifts.shift[code_from_i]) >= h2[i]) {
            pair_i.push_back(i);
            pair_entry.push_back(pack_neighbour(ju, code_from_i));
          }
        }
      }
    }
  });
  // From the active side: per chunk of active i, each i's partners j without a list in the
  // order j's own searches would have given them (ascending j; for one j, its images in the
  // order j's search meets them: ascending code seen from j).
  const std::size_t per_reach_chunk = 512;
  const std::size_t reach_chunks = from_active ? (active_index.size() + per_reach_chunk - 1) / per_reach_chunk : 0;
  auto& reach_i = scratch.reach_i;
  auto& reach_entry = scratch.reach_entry;
  if (reach_i.size() < reach_chunks) {
    reach_i.resize(reach_chunks);
    reach_entry.resize(reach_chunks);
  }
  if constexpr (kReaching) if (from_active) {  // (a CellGrid has no find_reaching)
    std::vector<double>& radius = scratch.reach_radius;
    radius.resize(n_all);
    parallel_chunks(threads, (n_all + fill_chunk - 1) / fill_chunk, [&](int, std::size_t c) {
      for (std::size_t j = c * fill_chunk; j < std::min(n_all, (c + 1) * fill_chunk); ++j) {
        const double hj = gas.smoothing_length[j];
        radius[j] = (j < lists.has_list.size() && lists.has_list[j]) || !(hj > 0)
                        ? 0.0 : std::min<double>(hj, finder.max_search_radius());
      }
    });
    finder.reach(radius, scratch.reach, threads);
    parallel_chunks(threads, reach_chunks, [&](int t, std::size_t chunk) {
      detail::ChunkPairs pairs(reach_i[chunk], reach_entry[chunk]);
      EntryVector &pair_i = pairs.i, &pair_entry = pairs.entry;
      Candidates& cand = cands[static_cast<std::size_t>(t)];
      std::vector<std::uint64_t> keyed;
      for (std::size_t a = chunk * per_reach_chunk; a < std::min(active_index.size(), (chunk + 1) * per_reach_chunk); ++a) {
        const std::uint32_t i = active_index[a];
        cand.clear();
        // those clearly within h_i are in i's list
        finder.find_reaching(x[i], scratch.reach, cand, h2[i] * (1 - 1e-12));
        keyed.clear();
        for (std::size_t k = 0; k < cand.n; ++k) {
          const std::uint32_t j = neighbour_index(cand.packed[k]);
          const int code_from_i = neighbour_image(cand.packed[k]);
          if (detail::pair_r2(x[i], x[j], shifts.shift[code_from_i]) >= h2[i])
            keyed.push_back(std::uint64_t{j} << 5 | static_cast<std::uint64_t>(opposite_image(code_from_i)));
        }
        std::sort(keyed.begin(), keyed.end());
        for (const std::uint64_t key : keyed) {
          pair_i.push_back(i);
          pair_entry.push_back(pack_neighbour(static_cast<std::uint32_t>(key >> 5),
                                              opposite_image(static_cast<int>(key & 31))));
        }
      }
    });
  }
  // Counting sort by i (stable: each i's partners stay in ascending j); the pairs found from
  // the active side after each i's others, then merged with them by j.
  lists.partner_begin.assign(n_local + 1, 0);
  std::size_t total = 0;
  const auto count = [&](const std::vector<EntryVector>& by_i, std::size_t n_chunks) {
    for (std::size_t c = 0; c < n_chunks; ++c) {
      total += by_i[c].size();
      for (auto i : by_i[c]) ++lists.partner_begin[i + 1];
    }
  };
  count(chunk_i, chunks);
  count(reach_i, reach_chunks);
  for (std::size_t i = 0; i < n_local; ++i) lists.partner_begin[i + 1] += lists.partner_begin[i];
  lists.partner_entries.resize(total);
  std::vector<std::size_t>& fill = scratch.fill;
  fill.assign(lists.partner_begin.begin(), lists.partner_begin.end() - 1);
  for (std::size_t c = 0; c < chunks; ++c)
    for (std::size_t k = 0; k < chunk_i[c].size(); ++k) lists.partner_entries[fill[chunk_i[c][k]]++] = chunk_entry[c][k];
  if (from_active) {
    std::vector<std::size_t>& middle = scratch.middle;  // per active i: where its reached pairs begin
    middle.resize(active_index.size());
    for (std::size_t a = 0; a < active_index.size(); ++a) middle[a] = fill[active_index[a]];
    for (std::size_t c = 0; c < reach_chunks; ++c)
      for (std::size_t k = 0; k < reach_i[c].size(); ++k) lists.partner_entries[fill[reach_i[c][k]]++] = reach_entry[c][k];
    const auto by_j = [](std::uint32_t a, std::uint32_t b) { return neighbour_index(a) < neighbour_index(b); };
    parallel_chunks(threads, reach_chunks, [&](int, std::size_t chunk) {
      for (std::size_t a = chunk * per_reach_chunk; a < std::min(active_index.size(), (chunk + 1) * per_reach_chunk); ++a) {
        const std::uint32_t i = active_index[a];
        std::uint32_t* e = lists.partner_entries.data();
        const std::size_t b = lists.partner_begin[i], m = middle[a], end = lists.partner_begin[i + 1];
        if (b < m && m < end) std::inplace_merge(e + b, e + m, e + end, by_j);  // two disjoint sets of j
      }
    });
  }
  return total;
}

template <class Kernel, class Eos, class ExternalPressure, NeighbourFinder Finder>
ForceReport compute_forces(GasSet& gas, NeighbourLists& lists, const Finder& finder, const ForceConfig& cfg,
                           const ExternalPressure& external) {
  using detail::kLanes;
  const std::size_t n_local = gas.n_local, n_all = gas.size();
  ForceReport report;
  if (lists.begin.size() != n_all)
    throw Error("SPH forces: the neighbour lists are not those of this gas set (run compute_density first)");
  if (!cfg.timestep.empty() && cfg.timestep.size() < n_all)
    throw Error("SPH forces: the timestep span covers fewer particles than the gas set");
  const bool limiter = !cfg.timestep.empty();

  const int threads = std::max(1, cfg.threads);
  // The partners first: their search's working arrays are freed before the records exist.
  report.partners = find_force_partners(gas, lists, finder, cfg.active, threads);

  // Per particle: P, c, f (P/rho^2 - P_ext/rhot^2) (P_ext with the same f as P: thesis eq. 2.5;
  // rhot: sph/external_pressure.hpp), the Balsara factor.
  std::vector<detail::ForceSource, UninitialisedAllocator<detail::ForceSource>> records(n_all);
  const std::span<detail::ForceSource> src(records);
  const std::size_t per_chunk = chunk_size(n_all, threads, 256, 2048);
  parallel_chunks(threads, (n_all + per_chunk - 1) / per_chunk, [&](int, std::size_t chunk) {
    for (std::size_t p = chunk * per_chunk; p < std::min(n_all, (chunk + 1) * per_chunk); ++p) {
      const double rho = gas.density[p], h = gas.smoothing_length[p];
      if (!(rho > 0) || !(h > 0))
        throw Error("SPH forces: " + describe_particle(gas, p) + " has density " + std::to_string(rho) +
                    " and smoothing length " + std::to_string(h) + " (the density pass must come first)");
      const double pressure = Eos::pressure_from_entropy(gas.entropy[p], rho);
      const double c = Eos::sound_speed(pressure, rho);
      gas.pressure[p] = pressure;
      gas.sound_speed[p] = c;
      const double adivv = std::abs(gas.div_v[p]);
      const double bal_den = adivv + gas.curl_v[p] + 1e-4 * c / h;
      auto& s = src[p];
      const Vec3& x = gas.position[p];
      const Vec3& v = gas.velocity[p];
      s.x = x.x; s.y = x.y; s.z = x.z;
      s.vx = v.x; s.vy = v.y; s.vz = v.z;
      s.mass = gas.mass[p];
      s.hinv = 1.0 / h;
      s.pf = gas.grad_h_factor[p] * pressure / (rho * rho) -
             external_pressure_factor<Eos>(external, gas.grad_h_factor[p], rho, gas.entropy[p]);
      s.c = c;
      s.rho = rho;
      s.balsara = !cfg.balsara_switch ? 1.0 : bal_den > 0 ? adivv / bal_den : 0.0;
      s.dt = limiter ? cfg.timestep[p] : 0.0;
    }
  });

  const ImageShifts& shifts = finder.shifts();
  const double alpha = cfg.art_bulk_visc_const;
  std::vector<detail::PairBuffers> buffers(static_cast<std::size_t>(threads));
  std::vector<ForceReport> reports(static_cast<std::size_t>(threads));

  parallel_chunks(threads, (n_local + per_chunk - 1) / per_chunk, [&](int t, std::size_t chunk) {
    detail::PairBuffers& b = buffers[static_cast<std::size_t>(t)];
    ForceReport& rep = reports[static_cast<std::size_t>(t)];
    for (std::size_t i = chunk * per_chunk; i < std::min(n_local, (chunk + 1) * per_chunk); ++i) {
      if (const std::size_t ahead = i + 4; ahead < n_local) lists.prefetch(ahead);  // lists are in solve order
      if (!cfg.active.empty() && !cfg.active[i]) continue;
      const detail::ForceSource& si = src[i];
      const std::size_t n_list = lists.count[i];
      const std::size_t n_partner = lists.partner_begin[i + 1] - lists.partner_begin[i];
      const std::size_t n = n_list + n_partner, padded = (n + kLanes - 1) / kLanes * kLanes;
      b.ensure(padded);
      if (cfg.canonical_order && n_partner > 1) {  // i's own range of the partners: no other thread touches it
        // (ID, image) keys looked up once per entry, then sorted with their entries
        std::uint32_t* first = lists.partner_entries.data() + lists.partner_begin[i];
        b.keyed.resize(n_partner);
        for (std::size_t q = 0; q < n_partner; ++q)
          b.keyed[q] = {(gas.id[neighbour_index(first[q])] << 5) | static_cast<std::uint64_t>(neighbour_image(first[q])),
                        first[q]};
        std::sort(b.keyed.begin(), b.keyed.end());
        for (std::size_t q = 0; q < n_partner; ++q) first[q] = b.keyed[q].second;
      }

      // Gather: the list, then the partners.
      const auto gather = [&](const std::uint32_t* __restrict entries, std::size_t count, std::size_t offset) {
        for (std::size_t q = 0; q < count; ++q) {
          const std::uint32_t e = entries[q];
          const detail::ForceSource& sj = src[neighbour_index(e)];
          const Vec3& s = shifts.shift[neighbour_image(e)];
          const std::size_t k = offset + q;
          b.dx[k] = si.x - (sj.x + s.x); b.dy[k] = si.y - (sj.y + s.y); b.dz[k] = si.z - (sj.z + s.z);
          b.dvx[k] = si.vx - sj.vx; b.dvy[k] = si.vy - sj.vy; b.dvz[k] = si.vz - sj.vz;
          b.m[k] = sj.mass; b.hinv[k] = sj.hinv; b.pf[k] = sj.pf; b.c[k] = sj.c;
          b.rho[k] = sj.rho; b.bal[k] = sj.balsara; b.dt[k] = sj.dt;
        }
      };
      gather(lists.entries.data() + lists.begin[i], n_list, 0);
      gather(lists.partner_entries.data() + lists.partner_begin[i], n_partner, n_list);
      for (std::size_t k = n; k < padded; ++k) {  // padding: zero mass at zero distance adds nothing
        b.dx[k] = b.dy[k] = b.dz[k] = b.dvx[k] = b.dvy[k] = b.dvz[k] = 0;
        b.m[k] = 0; b.hinv[k] = si.hinv; b.pf[k] = 0; b.c[k] = 0; b.rho[k] = si.rho; b.bal[k] = 0; b.dt[k] = 0;
      }

      // Pair sums.
      const detail::PairSums sums = limiter ? detail::pair_sums<Kernel, true>(b, padded, si, alpha)
                                            : detail::pair_sums<Kernel, false>(b, padded, si, alpha);
      gas.acceleration[i] = sums.acc;
      gas.entropy_rate[i] = Eos::entropy_evolves ? Eos::entropy_rate_factor(si.rho) * sums.heating : 0.0;
      // The energy equation's terms, with the factors of the momentum equation (thesis eq. 2.5):
      // the pressure pair terms of the momentum equation do work -m_i f_i (P_i / rho_i^2 -
      // P_ext / rhot_i^2) x compression summed over i, the viscous ones -m_i heating.
      const double f_rho2 = gas.grad_h_factor[i] / (si.rho * si.rho);
      gas.heating_rate[i] = f_rho2 * gas.pressure[i] * sums.compression + sums.heating;
      gas.external_work_rate[i] =
          -external_pressure_factor<Eos>(external, gas.grad_h_factor[i], si.rho, gas.entropy[i]) * sums.compression;
      gas.max_signal_velocity[i] = sums.max_signal_velocity;
      ++rep.particles;
      rep.pairs += n;
      rep.max_signal_velocity = std::max(rep.max_signal_velocity, sums.max_signal_velocity);
    }
  });
  for (const ForceReport& r : reports) {
    report.particles += r.particles;
    report.pairs += r.pairs;
    report.max_signal_velocity = std::max(report.max_signal_velocity, r.max_signal_velocity);
  }
  return report;
}

}  // namespace gcturb::sph
