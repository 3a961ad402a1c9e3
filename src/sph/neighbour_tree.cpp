#include "sph/neighbour_tree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "core/error.hpp"
#include "core/radix_sort.hpp"
#include "gravity/morton.hpp"
#include "sph/simd.hpp"
#include "sph/threads.hpp"

namespace gcturb::sph {

namespace {

constexpr int kBitsPerAxis = gravity::kMortonBitsPerDim;

// Squared distance between the boxes [alo, ahi] and [blo, bhi] (0 if they overlap).
inline double box_distance2(const double* alo, const double* ahi, const double* blo, const double* bhi) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double d = std::max({0.0, blo[k] - ahi[k], alo[k] - bhi[k]});
    d2 += d * d;
  }
  return d2;
}

}  // namespace

NeighbourTree::NeighbourTree(const std::vector<Vec3>& positions, const Box& box, int threads, int leaf_size,
                             int group_size, const KeyFrame* frame)
    : box_(box),
      shifts_(box),
      limits_(search_limits(positions, box)),
      leaf_size_(static_cast<std::uint32_t>(std::max(1, leaf_size))),
      group_size_(static_cast<std::uint32_t>(std::max(1, group_size))) {
  const std::size_t n = positions.size();
  if (n == 0) return;
  // Morton keys on the cube of the largest extent (ties broken by index: deterministic).
  if (frame && frame->id.size() != n) throw Error("NeighbourTree: the key frame's IDs do not match the particles");
  const double side = frame ? frame->side : std::max({limits_.extent[0], limits_.extent[1], limits_.extent[2]});
  const double scale = side > 0 ? static_cast<double>(1u << kBitsPerAxis) / side : 0.0;
  const double origin[3] = {frame ? frame->origin.x : limits_.origin[0], frame ? frame->origin.y : limits_.origin[1],
                            frame ? frame->origin.z : limits_.origin[2]};
  // Slots in the order of (key, ID with a frame, index): a stable radix sort of the keys from
  // index order, then runs of equal keys by ID.
  const double top = static_cast<double>((1u << kBitsPerAxis) - 1);
  std::vector<std::uint64_t> key(n), key_tmp;
  std::vector<std::uint32_t> tmp;
  index_.resize(n);
  const std::size_t parts = std::clamp<std::size_t>(static_cast<std::size_t>(threads), 1, n / 4096 + 1);
  parallel_chunks(threads, parts, [&](int, std::size_t p) {
    for (std::size_t i = n * p / parts; i < n * (p + 1) / parts; ++i) {
      std::uint64_t k3 = 0;
      for (int k = 0; k < 3; ++k) {
        const double q = std::clamp((positions[i][k] - origin[k]) * scale, 0.0, top);
        k3 |= gravity::morton_spread(static_cast<std::uint64_t>(q)) << k;
      }
      key[i] = k3;
      index_[i] = static_cast<std::uint32_t>(i);
    }
  });
  radix_sort_by_key(key, index_, key_tmp, tmp, threads, 3 * kBitsPerAxis);
  if (frame) order_equal_keys_by_id(key, index_, frame->id);
  x_.resize(n); y_.resize(n); z_.resize(n);
  parallel_chunks(threads, parts, [&](int, std::size_t p) {
    for (std::size_t s = n * p / parts; s < n * (p + 1) / parts; ++s) {
      const std::uint32_t i = index_[s];
      x_[s] = positions[i].x; y_[s] = positions[i].y; z_[s] = positions[i].z;
    }
  });
  nodes_.reserve(2 * n / leaf_size_ + 16);
  build(0, static_cast<std::uint32_t>(n), 3 * kBitsPerAxis - 1, key, false);
}

// Splits the sorted slots [begin, end) at the highest key bit (<= bit) that divides them;
// returns the node's index. Bounding boxes are tight (from the children). The first node
// down a branch (not in_group) with at most group_size particles, or a leaf, is a group.
std::int32_t NeighbourTree::build(std::uint32_t begin, std::uint32_t end, int bit,
                                  const std::vector<std::uint64_t>& key, bool in_group) {
  const auto self = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(Node{{0, 0, 0}, {0, 0, 0}, begin, end});
  std::uint32_t split = begin;
  if (end - begin > leaf_size_) {
    // The keys share every bit above `bit`: the first key with the bit set starts the upper half.
    for (; bit >= 0; --bit) {
      const std::uint64_t mask = std::uint64_t{1} << bit;
      split = static_cast<std::uint32_t>(
          std::partition_point(key.begin() + begin, key.begin() + end, [&](std::uint64_t k) { return !(k & mask); }) -
          key.begin());
      if (split != begin && split != end) break;
    }
  }
  const bool is_leaf = bit < 0 || end - begin <= leaf_size_;
  if (!in_group && (is_leaf || end - begin <= group_size_)) {
    groups_.push_back(static_cast<std::uint32_t>(self));
    in_group = true;
  }
  if (is_leaf) {
    Node& leaf = nodes_[static_cast<std::size_t>(self)];
    for (int k = 0; k < 3; ++k) {
      leaf.lo[k] = std::numeric_limits<double>::max();
      leaf.hi[k] = std::numeric_limits<double>::lowest();
    }
    for (std::uint32_t s = begin; s < end; ++s) {
      const double p[3] = {x_[s], y_[s], z_[s]};
      for (int k = 0; k < 3; ++k) {
        leaf.lo[k] = std::min(leaf.lo[k], p[k]);
        leaf.hi[k] = std::max(leaf.hi[k], p[k]);
      }
    }
    return self;
  }
  const std::int32_t left = build(begin, split, bit - 1, key, in_group);
  const std::int32_t right = build(split, end, bit - 1, key, in_group);
  Node& node = nodes_[static_cast<std::size_t>(self)];  // after the pushes of the children
  const Node& a = nodes_[static_cast<std::size_t>(left)];
  const Node& b = nodes_[static_cast<std::size_t>(right)];
  node.left = left;
  node.right = right;
  for (int k = 0; k < 3; ++k) {
    node.lo[k] = std::min(a.lo[k], b.lo[k]);
    node.hi[k] = std::max(a.hi[k], b.hi[k]);
  }
  return self;
}

double NeighbourTree::spacing_at(const Vec3& x) const {
  if (nodes_.empty()) return 1.0;
  const Node* node = &nodes_[0];
  while (node->left >= 0) {
    const Node* next = nullptr;
    for (const std::int32_t c : {node->left, node->right}) {
      const Node& child = nodes_[static_cast<std::size_t>(c)];
      bool inside = child.end - child.begin >= 64;
      for (int k = 0; k < 3; ++k) inside = inside && x[k] >= child.lo[k] && x[k] <= child.hi[k];
      if (inside) next = &child;
    }
    if (!next) break;
    node = next;
  }
  double volume = 1, largest = 0;
  for (int k = 0; k < 3; ++k) largest = std::max(largest, node->hi[k] - node->lo[k]);
  for (int k = 0; k < 3; ++k) volume *= std::max(node->hi[k] - node->lo[k], 1e-3 * largest);
  const double count = static_cast<double>(node->end - node->begin);
  return largest > 0 ? std::cbrt(volume / count) : 1.0;
}

// Visits every leaf whose bounding box lies within `radius` of the box [lo, hi] (a point for
// find()), once per image: visit(leaf, image code, shift).
template <class Visit>
void NeighbourTree::walk(const Vec3& lo, const Vec3& hi, double radius, Visit&& visit) const {
  if (nodes_.empty() || !(radius > 0)) return;
  if (radius > limits_.max_radius)
    throw Error("SPH neighbour search: search radius " + std::to_string(radius) +
                " reaches beyond the periodic box (the smoothing length must stay below the box length)");
  const double r2max = radius * radius;
  walk_nodes(lo, hi, [r2max](std::size_t) { return r2max; }, visit);
}

// The same with a squared radius per node, limit2(node index).
template <class Limit2, class Visit>
void NeighbourTree::walk_nodes(const Vec3& lo, const Vec3& hi, Limit2&& limit2, Visit&& visit) const {
  if (nodes_.empty()) return;
  std::int32_t stack[192];
  for (int code = 0; code < 27; ++code) {
    if (!box_.periodic && code != kNoImage) continue;
    const Vec3& s = shifts_.shift[code];
    // |c - (x_j + s L)| = |(c - s L) - x_j|: the shifted query against the primary box.
    const double qlo[3] = {lo.x - s.x, lo.y - s.y, lo.z - s.z}, qhi[3] = {hi.x - s.x, hi.y - s.y, hi.z - s.z};
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const std::int32_t k = stack[--top];
      const Node& node = nodes_[static_cast<std::size_t>(k)];
      // A node is skipped only when clearly beyond the radius: its box distance and a
      // particle's r are rounded differently.
      if (box_distance2(qlo, qhi, node.lo, node.hi) > limit2(static_cast<std::size_t>(k)) * (1 + 1e-12)) continue;
      if (node.left < 0) {
        visit(node, code, s);
      } else {
        stack[top++] = node.right;  // left first: candidates come in tree order
        stack[top++] = node.left;
      }
    }
  }
}

void NeighbourTree::find(const Vec3& center, double radius, Candidates& out) const {
  const double r2max = radius * radius;
  walk(center, center, radius, [&](const Node& leaf, int code, const Vec3& s) {
    const std::uint32_t first = leaf.begin, last = leaf.end;
    const std::uint32_t image = static_cast<std::uint32_t>(code) << kImageShiftBits;
    out.reserve_more(last - first + simd::kBlock);
    std::size_t m = out.n;
    // d = x_i - (x_j + s L), the one form every SPH pass uses; the entries inside kept in order.
    if constexpr (simd::kBlocks) {  // eight at a time
      using namespace simd;
      const D8 limit = splat(r2max), sx = splat(s.x), sy = splat(s.y), sz = splat(s.z);
      const D8 qx = splat(center.x), qy = splat(center.y), qz = splat(center.z);
      const U8 image8 = splat(image);
      for (std::uint32_t p = first; p < last; p += kBlock) {
        const Lanes valid = first_lanes(last - p);
        const D8 dx = qx - (load(&x_[p], valid) + sx);
        const D8 dy = qy - (load(&y_[p], valid) + sy);
        const D8 dz = qz - (load(&z_[p], valid) + sz);
        const D8 r2 = norm2(dx, dy, dz);
        const Lanes inside = less(r2, limit, valid);
        m += store_selected(inside, into(&out.packed[m], load(&index_[p], valid) | image8), into(&out.dx[m], dx),
                            into(&out.dy[m], dy), into(&out.dz[m], dz), into(&out.r2[m], r2));
      }
    } else {
      for (std::uint32_t p = first; p < last; ++p) {
        const double dx = center.x - (x_[p] + s.x), dy = center.y - (y_[p] + s.y), dz = center.z - (z_[p] + s.z);
        const double r2 = dx * dx + dy * dy + dz * dz;
        out.packed[m] = index_[p] | image;  // branch-free append: write always, advance when inside
        out.dx[m] = dx; out.dy[m] = dy; out.dz[m] = dz; out.r2[m] = r2;
        m += r2 < r2max;
      }
    }
    out.n = m;
  });
}

void NeighbourTree::reach(std::span<const double> radius, Reach& out, int threads) const {
  const std::size_t n = index_.size();
  if (radius.size() != n) throw Error("NeighbourTree::reach: the radii do not match the particles");
  out.slot2.resize(n);
  const std::size_t parts = std::clamp<std::size_t>(static_cast<std::size_t>(threads), 1, n / 4096 + 1);
  parallel_chunks(threads, parts, [&](int, std::size_t p) {
    for (std::size_t s = n * p / parts; s < n * (p + 1) / parts; ++s) {
      const double r = radius[index_[s]];
      if (r > limits_.max_radius)
        throw Error("SPH neighbour search: search radius " + std::to_string(r) +
                    " reaches beyond the periodic box (the smoothing length must stay below the box length)");
      out.slot2[s] = r * r;
    }
  });
  // Children come after their parent: a backward sweep has every child's value first.
  out.node2.resize(nodes_.size());
  for (std::size_t k = nodes_.size(); k-- > 0;) {
    const Node& node = nodes_[k];
    double m = 0;
    if (node.left < 0) {
      for (std::uint32_t s = node.begin; s < node.end; ++s) m = std::max(m, out.slot2[s]);
    } else {
      m = std::max(out.node2[static_cast<std::size_t>(node.left)], out.node2[static_cast<std::size_t>(node.right)]);
    }
    out.node2[k] = m;
  }
}

void NeighbourTree::find_reaching(const Vec3& x, const Reach& reach, Candidates& out, double inner2) const {
  // x_j + s L near x: x_j near x - s L, against the primary box (walk_nodes()); from j's side
  // x is at the opposite image, x + s' L with s' = -s, and find(x_j) computes d = x_j - (x + s' L).
  walk_nodes(x, x, [&](std::size_t k) { return reach.node2[k]; }, [&](const Node& leaf, int code, const Vec3&) {
    const Vec3& s_from_j = shifts_.shift[opposite_image(code)];
    const double cx = x.x + s_from_j.x, cy = x.y + s_from_j.y, cz = x.z + s_from_j.z;
    const std::uint32_t image = static_cast<std::uint32_t>(code) << kImageShiftBits;
    const double inner = code == kNoImage ? inner2 : 0.0;
    const std::uint32_t first = leaf.begin, last = leaf.end;
    out.reserve_more(last - first + simd::kBlock);
    std::size_t m = out.n;
    if constexpr (simd::kBlocks) {
      using namespace simd;
      const D8 qx = splat(cx), qy = splat(cy), qz = splat(cz);
      const U8 image8 = splat(image);
      for (std::uint32_t p = first; p < last; p += kBlock) {
        const Lanes valid = first_lanes(last - p);
        const D8 dx = load(&x_[p], valid) - qx, dy = load(&y_[p], valid) - qy, dz = load(&z_[p], valid) - qz;
        const D8 r2 = norm2(dx, dy, dz);
        const Lanes inside = less(r2, load(&reach.slot2[p], valid), greater_equal(r2, splat(inner), valid));
        m += store_selected(inside, into(&out.packed[m], load(&index_[p], valid) | image8), into(&out.dx[m], dx),
                            into(&out.dy[m], dy), into(&out.dz[m], dz), into(&out.r2[m], r2));
      }
    } else {
      for (std::uint32_t p = first; p < last; ++p) {
        const double dx = x_[p] - cx, dy = y_[p] - cy, dz = z_[p] - cz;
        const double r2 = dx * dx + dy * dy + dz * dz;
        out.packed[m] = index_[p] | image;
        out.dx[m] = dx; out.dy[m] = dy; out.dz[m] = dz; out.r2[m] = r2;
        m += (r2 < reach.slot2[p]) & (r2 >= inner);
      }
    }
    out.n = m;
  });
}

void NeighbourTree::find_box(const Vec3& lo, const Vec3& hi, double radius, GroupCandidates& out) const {
  walk(lo, hi, radius, [&](const Node& leaf, int code, const Vec3& s) {
    const std::uint32_t first = leaf.begin, last = leaf.end;
    const std::uint32_t image = static_cast<std::uint32_t>(code) << kImageShiftBits;
    out.reserve_more(last - first);
    const std::size_t m = out.n, len = last - first;
    // The box of the image positions (x_j + s L rounds monotonically in x_j, so it holds them).
    double run_lo[3], run_hi[3];
    for (int k = 0; k < 3; ++k) {
      run_lo[k] = leaf.lo[k] + s[k];
      run_hi[k] = leaf.hi[k] + s[k];
    }
    out.runs.push_back(static_cast<std::uint32_t>(m), static_cast<std::uint32_t>(m + len), run_lo, run_hi);
    for (std::size_t p = 0; p < len; ++p) {
      out.packed[m + p] = index_[first + p] | image;
      out.x[m + p] = x_[first + p] + s.x;  // image positions
      out.y[m + p] = y_[first + p] + s.y;
      out.z[m + p] = z_[first + p] + s.z;
    }
    out.n = m + len;
  });
}

}  // namespace gcturb::sph
