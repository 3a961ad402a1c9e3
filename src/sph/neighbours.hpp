// Neighbour finding for SPH: the interface the density and force passes are written against,
// the stored neighbour lists, and the encoding of periodic images.
//
// One list per particle serves both passes: the density pass finds
// candidates once per group of nearby particles within a radius a little beyond their h,
// iterates each h on that candidate set without searching again (unless h outgrows it), and
// stores the neighbours within the converged h_i. The force pass needs every j with r_ij < max(h_i, h_j); the
// pairs with h_i <= r_ij < h_j are found by transposing the stored lists of local neighbours
// and by one reverse search around each particle that has no list (imported or inactive),
// and kept as a second, short list per particle ("partners").
//
// A list entry packs the neighbour's index into the GasSet (27 bits) with the periodic image
// it is seen in (5 bits): code = (sx+1) + 3 (sy+1) + 9 (sz+1), s in {-1, 0, 1}^3, the image
// of j being x_j + s * L. Every neighbour image within h is found, even when h exceeds half
// the box (the thin 0.125-wide Sod box of tests/physics/test_sod.py needs it), which bounds h below L.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "core/vec3.hpp"
#include "sph/gas_set.hpp"
#include "sph/simd.hpp"

namespace gcturb::sph {

namespace detail {
// Pair sums run in this many explicit lanes (candidate and pair buffers are padded to whole
// lanes), so they vectorise without -ffast-math's reassociation.
inline constexpr int kLanes = 8;
static_assert(kLanes % simd::kWidth == 0, "pad pair buffers to whole vectors");
}  // namespace detail

inline constexpr int kImageShiftBits = 27;
inline constexpr std::uint32_t kIndexMask = (1u << kImageShiftBits) - 1;
inline constexpr std::uint32_t kMaxIndex = kIndexMask;  // particles per rank (local + imported)
inline constexpr int kNoImage = 13;                     // s = (0, 0, 0)

constexpr std::uint32_t pack_neighbour(std::uint32_t index, int image) {
  return index | (static_cast<std::uint32_t>(image) << kImageShiftBits);
}
constexpr std::uint32_t neighbour_index(std::uint32_t packed) { return packed & kIndexMask; }
constexpr int neighbour_image(std::uint32_t packed) { return static_cast<int>(packed >> kImageShiftBits); }
constexpr int image_code(int sx, int sy, int sz) { return (sx + 1) + 3 * (sy + 1) + 9 * (sz + 1); }
// The image of i seen from j, when j is seen from i in image `code`.
constexpr int opposite_image(int code) { return 26 - code; }

// The 27 shifts s * L of a box (all zero for an open box).
struct ImageShifts {
  std::array<Vec3, 27> shift{};
  explicit ImageShifts(const Box& box);
};

// What every finder derives from the positions first: the region it spans (the periodic box,
// or the bounding box of the gas) and the radii of NeighbourFinder.
struct SearchLimits {
  double origin[3] = {0, 0, 0}, extent[3] = {0, 0, 0};
  // Periodic: just below the smallest periodic length (images s in {-1, 0, 1}); open: none.
  double max_radius = 0;
  // Open box: twice the diagonal of the bounding box (every particle is then within h/2 of
  // any center), the cap of an isolated particle's h; periodic: max_radius.
  double useful_radius = 0;
};
// Throws gcturb::Error naming the particle when a periodic position lies outside
// [0, BoxSize) or a position is not finite, or when there are more particles than a list
// entry can index.
SearchLimits search_limits(const std::vector<Vec3>& positions, const Box& box);

// What a search returns: for every particle image within the radius, its packed entry and
// the separation d = center - (x_j + s L) (Gadget-2's dx = x_i - x_j) with r^2 = |d|^2.
// Every SPH pass computes separations in exactly this form, so a pair is within h the same
// way in all of them.
// Arrays are over-allocated by the finder; `n` entries are valid.
// One per thread, side by side in a vector: alignas(64) gives each its own cache lines (a
// thread writing n while another reads its neighbour's would share one).
struct alignas(64) Candidates {
  std::vector<std::uint32_t> packed;
  std::vector<double> dx, dy, dz, r2;
  std::size_t n = 0;
  void clear() { n = 0; }
  // Makes room for `extra` more entries beyond n.
  void reserve_more(std::size_t extra) {
    const std::size_t need = n + extra;
    if (packed.size() < need) {
      const std::size_t cap = need + need / 2 + 16;
      packed.resize(cap); dx.resize(cap); dy.resize(cap); dz.resize(cap); r2.resize(cap);
    }
  }
};

// What a group search returns: every particle image within the radius of a box, with the
// image position x_j + s L, from which each member of the group computes its separations
// x_i - (x_j + s L) exactly as find() does. A finder may also describe the entries as runs
// with the bounding box of their image positions, so that a member skips the runs beyond
// its own radius (none: one run of all entries, no box).
struct alignas(64) GroupCandidates {  // one per thread, as Candidates
  // The runs, as arrays (a member tests several run boxes at once): entries
  // [begin[r], end[r]) lie in the box lo[k][r] <= x_k <= hi[k][r].
  struct Runs {
    std::vector<std::uint32_t> begin, end;
    std::array<std::vector<double>, 3> lo, hi;
    std::size_t size() const { return begin.size(); }
    bool empty() const { return begin.empty(); }
    void clear() {
      begin.clear(); end.clear();
      for (int k = 0; k < 3; ++k) { lo[k].clear(); hi[k].clear(); }
    }
    void push_back(std::uint32_t first, std::uint32_t last, const double (&box_lo)[3], const double (&box_hi)[3]) {
      begin.push_back(first); end.push_back(last);
      for (int k = 0; k < 3; ++k) { lo[k].push_back(box_lo[k]); hi[k].push_back(box_hi[k]); }
    }
  };
  std::vector<std::uint32_t> packed;
  std::vector<double> x, y, z;
  Runs runs;
  std::size_t n = 0;
  void clear() { n = 0; runs.clear(); }
  void reserve_more(std::size_t extra) {
    const std::size_t need = n + extra;
    if (packed.size() < need) {
      const std::size_t cap = need + need / 2 + 16;
      packed.resize(cap);
      for (auto* v : {&x, &y, &z}) v->resize(cap);
    }
  }
  // Zero entries up to a whole number of lanes (read by vector loops, never kept).
  void pad(std::size_t lanes) {
    const std::size_t padded = (n + lanes - 1) / lanes * lanes;
    reserve_more(padded - n);
    for (std::size_t k = n; k < padded; ++k) { packed[k] = 0; x[k] = y[k] = z[k] = 0; }
  }
};

// A neighbour finder: the uniform cell grid (sph/cell_grid.hpp) or the tree
// (sph/neighbour_tree.hpp). find() appends every
// image of every particle (the center's own zero-shift self included) with r < radius.
template <class F>
concept NeighbourFinder = requires(const F& f, const Vec3& x, double radius, Candidates& out) {
  { f.find(x, radius, out) } -> std::same_as<void>;
  { f.max_search_radius() } -> std::convertible_to<double>;  // largest radius find() accepts
  { f.max_useful_radius() } -> std::convertible_to<double>;  // beyond it no new particle enters
  { f.shifts() } -> std::convertible_to<const ImageShifts&>;
  { f.box() } -> std::convertible_to<const Box&>;
};

// A finder that can also search for a group of particles at once: groups() groups of nearby
// particles (every particle in exactly one), group(g) the indices of group g, and
// find_box(lo, hi, radius, out) appends every image within `radius` of the box [lo, hi]
// (a superset is allowed: members filter by their own radius).
template <class F>
concept GroupNeighbourFinder =
    NeighbourFinder<F> && requires(const F& f, const Vec3& x, double radius, GroupCandidates& out, std::size_t g) {
      { f.find_box(x, x, radius, out) } -> std::same_as<void>;
      { f.groups() } -> std::convertible_to<std::size_t>;
      { f.group(g) } -> std::convertible_to<std::span<const std::uint32_t>>;
    };

// An allocator whose resize() leaves new elements uninitialised (the lists are written by
// compaction into room made beforehand; zero-filling it first showed in the profile).
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  using std::allocator<T>::allocator;
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
using EntryVector = std::vector<std::uint32_t, UninitialisedAllocator<std::uint32_t>>;

namespace detail {
// The per-particle quantities a force pair needs, packed for the gather (two cache lines).
struct alignas(64) ForceSource {
  double x, y, z, vx, vy, vz;
  double mass, hinv, pf;  // pf = f (P - P_ext) / rho^2
  double c, rho, balsara, dt;
};
}  // namespace detail

// The radii of a search by the found particles' radii (NeighbourTree::find_reaching),
// squared: per particle in the finder's order, and per node the largest below it.
struct NeighbourReach {
  std::vector<double> slot2, node2;
};

// Per particle: where its entries start in `entries` and how many (0: no list this pass).
struct NeighbourLists {
  EntryVector entries;  // density neighbours, r_ij < h_i, self excluded
  std::vector<std::size_t> begin;
  std::vector<std::uint32_t> count;
  std::vector<std::uint8_t> has_list;  // 1: the density pass of this call solved the particle
  // Force partners: h_i <= r_ij < h_j (filled by the force pass).
  EntryVector partner_entries;
  std::vector<std::size_t> partner_begin;  // size n_local + 1

  // Asks the cache for particle p's density list (the lists lie in the order the density
  // pass solved the particles, so a pass in index order jumps through them).
  void prefetch(std::size_t p) const {
    const char* first = reinterpret_cast<const char*>(entries.data() + begin[p]);
    for (std::size_t byte = 0; byte < count[p] * sizeof(std::uint32_t); byte += 64) __builtin_prefetch(first + byte);
  }

  void reset(std::size_t n_total) {
    entries.clear();  // keeps its capacity
    begin.assign(n_total, 0);
    count.assign(n_total, 0);
    has_list.assign(n_total, 0);
    partner_entries.clear();
    partner_begin.clear();
  }
  std::size_t total_entries() const { return entries.size() + partner_entries.size(); }
};

}  // namespace gcturb::sph
