// The group walk (tree_gravity.hpp): per task, a recursion over target nodes that sorts
// source nodes into accepted (multipole or softened monopole), opened leaf (particles,
// softened or not), opened (descend) or passed down; at each group, the vectorised sums for
// each of its targets. OpenMP threads take tasks dynamically.
#include "gravity/tree_gravity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <omp.h>
#include <time.h>

#include "core/error.hpp"
#include "core/threads.hpp"
#include "gravity/interaction_kernels.hpp"

namespace gcturb::gravity {
namespace {

// Structure-of-arrays list whose columns grow together.
template <int Columns>
struct FloatList {
  std::vector<float> column[Columns];
  std::vector<std::int32_t> index;  // used by the softened list only
  int size = 0;
  void clear() { size = 0; }
  // Makes room for k more entries; returns the first of them.
  int extend(int k) {
    if (size + k > static_cast<int>(column[0].size())) {
      const std::size_t n = 2 * static_cast<std::size_t>(size + k) + 256;
      for (auto& c : column) c.resize(n);
      index.resize(n);
    }
    const int first = size;
    size += k;
    return first;
  }
  const float* operator[](int c) const { return column[c].data(); }
  // Appends massless entries far away (coordinates `far`, 1/h = inf, index -1) up to a
  // multiple of the vector width, so the sums run without scalar remainder loops.
  void pad(float far) {
    const int k = (kPad - size % kPad) % kPad;
    if (k == 0) return;
    const int b = extend(k);
    for (int j = b; j < b + k; ++j) {
      for (int c = 0; c < Columns; ++c) column[c][j] = 0.0f;
      column[0][j] = far;
      index[j] = -1;
      if constexpr (Columns == 6) column[5][j] = std::numeric_limits<float>::infinity();
    }
  }
  static constexpr int kPad = 16;  // floats per AVX-512 register
};

struct InteractionLists {
  FloatList<10> multipole;  // x y z m qxx qyy qzz qxy qxz qyz
  FloatList<4> monopole;    // x y z m
  FloatList<6> softened;    // x y z m h 1/h (+ index; -1 for a node)
  struct Mark {
    int multipole, monopole, softened;
  };
  Mark mark() const { return {multipole.size, monopole.size, softened.size}; }
  void truncate(const Mark& m) { multipole.size = m.multipole; monopole.size = m.monopole; softened.size = m.softened; }
  void clear() { truncate({0, 0, 0}); }
  int size() const { return multipole.size + monopole.size + softened.size; }
};

// A node of the tree seen as a set of targets: its particles' bounding box, softening range
// and the acceptance threshold of its weakest old acceleration.
struct TargetBox {
  Vec3 lower, upper;
  double min_softening, max_softening;
  bool geometric;           // Barnes-Hut test (first step, or BH criterion)
  double accept_threshold;  // relative criterion: accept if M l^2 <= threshold r^4
};

// Distance from the interval [lo, hi] to p (0 inside).
// (value ternaries: std::max returns a reference and compiles to a branch here)
inline double max0(double a, double b) {
  const double m = a > b ? a : b;
  return m > 0.0 ? m : 0.0;
}
inline double gap(double p, double lo, double hi) { return max0(lo - p, p - hi); }
inline double larger(double a, double b) { return a > b ? a : b; }

// The shift that moves p to its periodic image nearest ref (|p - ref| < side per
// dimension: positions and boxes lie in [0, side)). Zero without a period.
inline Vec3 image_shift(const Vec3& p, const Vec3& ref, const Vec3& period) {
  Vec3 s{};
  for (int k = 0; k < 3; ++k) {
    const double d = p[k] - ref[k], half = 0.5 * period[k];
    s[k] = d > half ? -period[k] : (d < -half ? period[k] : 0.0);
  }
  return s;
}

// Periodic: the squared distance between box [lo, hi] and box T over all images of the
// first, per dimension the smallest (conservative for the cut), and whether the box, at the
// image given, reaches beyond half a period from T in some dimension (then some of its
// particles are nearer at another image, and it must not be used whole).
struct PeriodicReach {
  double distance2;
  bool straddles;
};
inline PeriodicReach periodic_reach(const Vec3& lo, const Vec3& hi, const Vec3& tlo, const Vec3& thi,
                                    const Vec3& period) {
  PeriodicReach r{0.0, false};
  for (int k = 0; k < 3; ++k) {
    double e = max0(lo[k] - thi[k], tlo[k] - hi[k]);
    e = std::min({e, max0(lo[k] + period[k] - thi[k], tlo[k] - hi[k] - period[k]),
                  max0(lo[k] - period[k] - thi[k], tlo[k] - hi[k] + period[k])});
    r.distance2 += e * e;
    r.straddles = r.straddles || hi[k] - tlo[k] > 0.5 * period[k] || thi[k] - lo[k] > 0.5 * period[k];
  }
  return r;
}

inline double distance2_to_box(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const double ex = gap(p.x, lo.x, hi.x), ey = gap(p.y, lo.y, hi.y), ez = gap(p.z, lo.z, hi.z);
  return ex * ex + ey * ey + ez * ez;
}

inline double box_distance2(const Vec3& alo, const Vec3& ahi, const Vec3& blo, const Vec3& bhi) {
  const double ex = max0(alo.x - bhi.x, blo.x - ahi.x);
  const double ey = max0(alo.y - bhi.y, blo.y - ahi.y);
  const double ez = max0(alo.z - bhi.z, blo.z - ahi.z);
  return ex * ex + ey * ey + ez * ez;
}

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Per-call data of every node as a target: smallest softening and acceptance threshold.
struct TargetTable {
  std::vector<float> min_softening;
  std::vector<double> accept_threshold;  // 0: no old acceleration for some particle -> Barnes-Hut
};

TargetTable make_target_table(const Octree& tree, std::span<const double> old_acc_tree, double G,
                              const OpeningCriterion& crit) {
  const std::size_t nn = tree.nodes.size();
  TargetTable t;
  t.min_softening.resize(nn);
  t.accept_threshold.resize(nn);
  const bool relative = crit.type == OpeningCriterion::Type::Relative && !old_acc_tree.empty();
  // children are stored after their parent, so a reverse sweep sees them first
  for (std::size_t n = nn; n-- > 0;) {
    const TreeNode& node = tree.nodes[n];
    double hmin = std::numeric_limits<double>::infinity(), amin = std::numeric_limits<double>::infinity();
    if (node.is_leaf()) {
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
        hmin = std::min(hmin, tree.softening[k]);
        if (relative) amin = std::min(amin, old_acc_tree[k]);
      }
    } else {
      for (std::uint32_t c = node.child; c < node.child + node.child_count; ++c) {
        hmin = std::min(hmin, static_cast<double>(t.min_softening[c]));
        amin = std::min(amin, t.accept_threshold[c]);  // holds min |a_old| until the final pass
      }
    }
    t.min_softening[n] = static_cast<float>(hmin);
    t.accept_threshold[n] = relative ? amin : 0.0;
  }
  // G M l^2 / r^4 <= alpha |a_old|  <=>  M l^2 <= (alpha |a_old| / G) r^4   (Springel 2005 eq. 18)
  if (relative)
    for (auto& a : t.accept_threshold) a = a > 0 ? crit.error_tol_force_acc * a / G : 0.0;
  return t;
}

// The walk of one task (a subtree of targets) against the whole tree: a recursion over the
// target nodes that carries the candidate source nodes down. A source node accepted for a
// target node is accepted for all its targets, so it enters a list that every group below
// inherits; one that is neither accepted nor much larger than the target node is passed
// down to the children, who decide. At a group everything left is decided particle by
// particle: that is the group walk of the header, with the far part shared.
// Where the source nodes and particles of a walk live: the target tree itself, or the
// essential nodes imported from other ranks (ImportedTree), walked from several roots.
struct Sources {
  const TreeNode* nodes;
  const Vec3* position;
  const double* mass;
  const double* softening;
  std::span<const std::uint32_t> roots;
  bool foreign;  // the targets are not among the sources: no self-pair to skip
};

class Walker {
 public:
  Walker(const Octree& tree, const Sources& sources, const TargetTable& table, const TreeGravityOptions& options,
         const kernels::SplitTables& split, double G, GravityField& field,
         std::span<const std::uint32_t> active_before)
      : tree_(tree), src_(sources), table_(table), active_before_(active_before), theta2_(options.criterion.error_tol_theta * options.criterion.error_tol_theta),
        quadrupole_(options.quadrupole), split_on_(options.split.on()), cut2_(options.split.cut * options.split.cut),
        periodic_(options.periodic()), period_(options.period), split_(split), G_(G),
        max_group_(static_cast<std::uint32_t>(options.max_group_size)), field_(field), passed_(kMaxDepth + 2) {}

  void run_task(std::uint32_t task_node) {
    inherited_.clear();
    const TreeNode& t = tree_.nodes[task_node];
    task_origin_ = 0.5 * (t.lower() + t.upper());
    passed_[0].assign(src_.roots.begin(), src_.roots.end());  // the root(s)
    process(task_node, 0);
  }

  double walk_seconds = 0, eval_seconds = 0;
  std::uint64_t groups = 0, visited = 0, n_multipole = 0, n_particle = 0, n_softened = 0;

 private:
  static constexpr int kMaxDepth = 64;
  static constexpr std::size_t kPrefetchAhead = 16;

  // Active targets among tree-order particles [first, first + count).
  std::uint32_t active_in(std::uint32_t first, std::uint32_t count) const {
    return active_before_.empty() ? count : active_before_[first + count] - active_before_[first];
  }

  TargetBox target_box(std::uint32_t t) const {
    const TreeNode& node = tree_.nodes[t];
    const double thr = table_.accept_threshold[t];
    return {node.lower(), node.upper(), table_.min_softening[t], node.max_softening, !(thr > 0), thr};
  }

  // Gadget-2's tests for source node c against target box T; r2: squared distance from
  // c's centre of mass to T.
  // All tests are evaluated and combined without short-circuits: one unpredictable branch
  // per node instead of one per test.
  // com: c's centre of mass at the image used (periodic boxes).
  bool accepted(const TreeNode& c, const Vec3& com, double r2, const TargetBox& T) const {
    const double l = c.side, l2 = l * l;
    const bool geometric_ok = l2 <= theta2_ * r2;
    const bool relative_ok = c.mass * l2 <= T.accept_threshold * r2 * r2;
    const bool criterion_ok = T.geometric ? geometric_ok : relative_ok;
    // the guard: T within 0.6 l of the cube's centre in every dimension
    const double lim = 0.6 * l;
    const bool inside_guard = (gap(com.x + c.centre_offset[0], T.lower.x, T.upper.x) < lim) &
                              (gap(com.y + c.centre_offset[1], T.lower.y, T.upper.y) < lim) &
                              (gap(com.z + c.centre_offset[2], T.lower.z, T.upper.z) < lim);
    // ADAPTIVE_GRAVSOFT_FORGAS: a node holding a softening larger than a target's, and
    // closer than it, is opened; otherwise it may be used softened, h = max(h_i, h_node)
    const double hnode = c.max_softening;
    const bool too_soft = (hnode > T.min_softening) & (r2 < hnode * hnode);
    return criterion_ok & !inside_guard & !too_soft;
  }

  // Adds accepted node c (squared distance r2 to T) to `lists`, coordinates from `origin`,
  // at its image displaced by `shift`.
  void push_node(std::uint32_t c, const Vec3& shift, double r2, const TargetBox& T, InteractionLists& lists,
                 const Vec3& origin) {
    const TreeNode& node = src_.nodes[c];
    const double hs = larger(T.max_softening, node.max_softening);
    if (node.count == 1) {
      push_particles(node.first, 1, shift, r2, node.max_softening, T, lists, origin);
      return;
    }
    const Vec3 o = origin - shift;
    const float x = static_cast<float>(node.com.x - o.x), y = static_cast<float>(node.com.y - o.y),
                z = static_cast<float>(node.com.z - o.z);
    if (r2 < hs * hs) {  // softened monopole (Gadget-2 uses monopoles for every node)
      auto& s = lists.softened;
      const int i = s.extend(1);
      s.column[0][i] = x; s.column[1][i] = y; s.column[2][i] = z; s.column[3][i] = node.mass;
      s.column[4][i] = node.max_softening;
      s.column[5][i] = 1.0f / node.max_softening;  // inf for h = 0: the pair then uses the target's h
      s.index[i] = -1;
    } else if (quadrupole_) {
      auto& q = lists.multipole;
      const int i = q.extend(1);
      q.column[0][i] = x; q.column[1][i] = y; q.column[2][i] = z; q.column[3][i] = node.mass;
      for (int k = 0; k < 6; ++k) q.column[4 + k][i] = node.quadrupole[k];
    } else {
      auto& p = lists.monopole;
      const int i = p.extend(1);
      p.column[0][i] = x; p.column[1][i] = y; p.column[2][i] = z; p.column[3][i] = node.mass;
    }
  }

  // Particles [first, first + count) at squared distance >= distance2 from T: into the
  // softened list those that may be within a pair's softening of a target, else the
  // unsoftened one. "<=" puts T's own particles (distance 0) in the softened list even
  // when h = 0 (the self-pair is skipped by index). All are taken at the image `shift`
  // (periodic boxes: process() passes the particles of a leaf one by one, each with its own
  // nearest image, since a leaf of a sparse tree may span a good part of the box).
  void push_particles(std::uint32_t first, std::uint32_t count, const Vec3& shift, double distance2,
                      double source_max_softening, const TargetBox& T, InteractionLists& lists, const Vec3& list_origin) {
    const Vec3 origin = list_origin - shift;  // x + shift - list_origin = x - origin
    const TargetBox Ts{T.lower - shift, T.upper - shift, T.min_softening, T.max_softening, T.geometric,
                       T.accept_threshold};
    const double h = larger(T.max_softening, source_max_softening);
    const Vec3* x = src_.position + first;
    const double* m = src_.mass + first;
    const auto cnt = static_cast<int>(count);
    if (distance2 <= h * h) {
      // some pair may be softened: sort the particles one by one (a particle is softened
      // for some target only within max(h_target, h_j) of the targets' box)
      auto& s = lists.softened;
      auto& p = lists.monopole;
      s.extend(cnt);  // room for all, then keep what is used
      p.extend(cnt);
      s.size -= cnt;
      p.size -= cnt;
      const double* hs = src_.softening + first;
      for (int j = 0; j < cnt; ++j) {
        const double hj = larger(T.max_softening, hs[j]);
        const float rx = static_cast<float>(x[j].x - origin.x), ry = static_cast<float>(x[j].y - origin.y),
                    rz = static_cast<float>(x[j].z - origin.z), mj = static_cast<float>(m[j]);
        if (distance2_to_box(x[j], Ts.lower, Ts.upper) <= hj * hj) {
          const int i = s.size++;
          s.column[0][i] = rx; s.column[1][i] = ry; s.column[2][i] = rz; s.column[3][i] = mj;
          s.column[4][i] = static_cast<float>(hs[j]);
          s.column[5][i] = 1.0f / static_cast<float>(hs[j]);
          s.index[i] = src_.foreign ? -1 : static_cast<std::int32_t>(first) + j;
        } else {
          const int i = p.size++;
          p.column[0][i] = rx; p.column[1][i] = ry; p.column[2][i] = rz; p.column[3][i] = mj;
        }
      }
    } else {
      auto& p = lists.monopole;
      const int b = p.extend(cnt);
      for (int j = 0; j < cnt; ++j) {
        p.column[0][b + j] = static_cast<float>(x[j].x - origin.x);
        p.column[1][b + j] = static_cast<float>(x[j].y - origin.y);
        p.column[2][b + j] = static_cast<float>(x[j].z - origin.z);
        p.column[3][b + j] = static_cast<float>(m[j]);
      }
    }
  }

  // Target node t with the candidates in passed_[depth].
  void process(std::uint32_t t, int depth) {
    if (depth + 1 >= static_cast<int>(passed_.size())) passed_.resize(depth + 2);
    const double t0 = omp_get_wtime();
    const TreeNode& tn = tree_.nodes[t];
    if (active_in(tn.first, tn.count) == 0) return;  // no target here: nothing to walk for
    const TargetBox T = target_box(t);
    const Vec3 target_centre = 0.5 * (T.lower + T.upper);
    const bool group = tn.count <= max_group_ || tn.is_leaf();
    const InteractionLists::Mark mark = inherited_.mark();
    Vec3 group_origin{};
    if (group) {
      local_.clear();
      group_origin = 0.5 * (T.lower + T.upper);
    }
    // Accepted nodes go to the task-origin lists even at a group (they are never close to
    // it); particles of opened leaves go to the group-origin lists, where separations of
    // close pairs keep their digits in single precision.
    std::vector<std::uint32_t>& pass = passed_[depth + 1];
    pass.clear();
    stack_.assign(passed_[depth].begin(), passed_[depth].end());
    const TreeNode* nodes = src_.nodes;
    while (!stack_.empty()) {
      const std::uint32_t c = stack_.back();
      stack_.pop_back();
      // the walk is bound by the latency of loading nodes: ask for the ones a few pops ahead
      if (stack_.size() >= kPrefetchAhead) __builtin_prefetch(&nodes[stack_[stack_.size() - kPrefetchAhead]]);
      const TreeNode& cn = nodes[c];
      ++visited;
      if (cn.mass == 0) continue;  // no source here (massless tracers)
      const Vec3 shift = periodic_ ? image_shift(cn.com, target_centre, period_) : Vec3{};
      const Vec3 com = cn.com + shift;
      // TreePM: a node wholly beyond the cut adds nothing (Springel 2005 §2.2); periodic:
      // at any image, and a node reaching past half the box from T is opened
      bool whole_ok = true;
      if (periodic_) {
        const PeriodicReach reach = periodic_reach(cn.lower() + shift, cn.upper() + shift, T.lower, T.upper, period_);
        if (reach.distance2 > cut2_) continue;
        whole_ok = !reach.straddles;
      } else if (split_on_ && box_distance2(cn.lower(), cn.upper(), T.lower, T.upper) > cut2_) {
        continue;
      }
      const double r2 = distance2_to_box(com, T.lower, T.upper);
      // a node imported without its children (count 0) was accepted by its sender for
      // every target here, conservatively (tree_gravity_mpi.cpp): it is never opened
      if ((accepted(cn, com, r2, T) & whole_ok) | (cn.count == 0)) {
        if (cn.count == 1 && group) {
          push_particles(cn.first, 1, shift, r2, cn.max_softening, T, local_, group_origin);
        } else {
          push_node(c, shift, r2, T, inherited_, task_origin_);
        }
      } else if (group) {
        if (cn.is_leaf() && periodic_) {
          for (std::uint32_t k = cn.first; k < cn.first + cn.count; ++k) {
            const Vec3 sk = image_shift(src_.position[k], target_centre, period_);
            push_particles(k, 1, sk, distance2_to_box(src_.position[k] + sk, T.lower, T.upper), src_.softening[k], T,
                           local_, group_origin);
          }
        } else if (cn.is_leaf()) {
          push_particles(cn.first, cn.count, shift,
                         box_distance2(cn.lower() + shift, cn.upper() + shift, T.lower, T.upper),
                         cn.max_softening, T, local_, group_origin);
        } else {
          push_children(c);
        }
      } else if (cn.is_leaf() || cn.side <= tn.side) {
        pass.push_back(c);  // the children of t decide
      } else {
        push_children(c);   // split the larger node
      }
    }
    walk_seconds += omp_get_wtime() - t0;
    if (group) {
      evaluate(tn, group_origin);
    } else {
      for (std::uint32_t c = tn.child; c < tn.child + tn.child_count; ++c) process(c, depth + 1);
    }
    inherited_.truncate(mark);
  }

  void push_children(std::uint32_t c) {
    const TreeNode& node = src_.nodes[c];
    // the children are one block: ask for it now, it is read a few pops later
    for (std::uint32_t k = 0; k < node.child_count; ++k) {
      __builtin_prefetch(&src_.nodes[node.child + k]);
      stack_.push_back(node.child + k);
    }
  }

  void evaluate(const TreeNode& g, const Vec3& group_origin) {
    const double t0 = omp_get_wtime();
    ++groups;
    InteractionLists& I = inherited_;
    InteractionLists& L = local_;
    const int sizes = I.size() + L.size();
    const std::uint64_t targets = active_in(g.first, g.count);
    n_multipole += static_cast<std::uint64_t>(I.multipole.size) * targets;
    n_particle += static_cast<std::uint64_t>(I.monopole.size + L.monopole.size) * targets;
    const int self_pairs = src_.foreign ? 0 : 1;
    n_softened += static_cast<std::uint64_t>(I.softened.size + L.softened.size - self_pairs) * targets;
    // far beyond any particle, in the lists' units: a massless entry there adds exactly 0
    const auto far = static_cast<float>(1e6 * tree_.root.side);
    I.multipole.pad(far); I.monopole.pad(far); I.softened.pad(far);
    L.monopole.pad(far); L.softened.pad(far);
    for (std::uint32_t k = g.first; k < g.first + g.count; ++k) {
      if (active_in(k, 1) == 0) continue;
      const Vec3& x = tree_.position[k];
      const float ix = static_cast<float>(x.x - task_origin_.x), iy = static_cast<float>(x.y - task_origin_.y),
                  iz = static_cast<float>(x.z - task_origin_.z);
      const float lx = static_cast<float>(x.x - group_origin.x), ly = static_cast<float>(x.y - group_origin.y),
                  lz = static_cast<float>(x.z - group_origin.z);
      const float hk = static_cast<float>(tree_.softening[k]), hkinv = 1.0f / hk;
      const auto self = static_cast<std::int32_t>(k);
      kernels::Sums sum[5];
      if (split_on_) {
        sum[0] = multipole_sum<true>(I.multipole, ix, iy, iz);
        sum[1] = monopole_sum<true>(I.monopole, ix, iy, iz);
        sum[2] = I.softened.size > 0 ? softened_sum<true>(I.softened, ix, iy, iz, hk, hkinv, self) : kernels::Sums{};
        sum[3] = monopole_sum<true>(L.monopole, lx, ly, lz);
        sum[4] = softened_sum<true>(L.softened, lx, ly, lz, hk, hkinv, self);
      } else {
        sum[0] = multipole_sum<false>(I.multipole, ix, iy, iz);
        sum[1] = monopole_sum<false>(I.monopole, ix, iy, iz);
        sum[2] = I.softened.size > 0 ? softened_sum<false>(I.softened, ix, iy, iz, hk, hkinv, self) : kernels::Sums{};
        sum[3] = monopole_sum<false>(L.monopole, lx, ly, lz);
        sum[4] = softened_sum<false>(L.softened, lx, ly, lz, hk, hkinv, self);
      }
      double ax = 0, ay = 0, az = 0, phi = 0;
      for (const auto& s : sum) { ax += s.ax; ay += s.ay; az += s.az; phi += s.phi; }
      const std::uint32_t i = tree_.particle_index[k];
      // (added: the imported sources come as a second walk into the same field)
      field_.acceleration[i] += G_ * Vec3{ax, ay, az};
      field_.potential[i] -= G_ * phi;
      field_.interactions[i] += static_cast<std::uint32_t>(sizes - self_pairs);  // minus self
    }
    // (the padding is dropped with the group's entries when process() truncates)
    eval_seconds += omp_get_wtime() - t0;
  }

  template <bool Split>
  kernels::Sums multipole_sum(const FloatList<10>& q, float x, float y, float z) const {
    return kernels::quadrupole_sum<Split>(q.size, q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[9], x, y,
                                          z, split_);
  }
  template <bool Split>
  kernels::Sums monopole_sum(const FloatList<4>& p, float x, float y, float z) const {
    return kernels::monopole_sum<Split>(p.size, p[0], p[1], p[2], p[3], x, y, z, split_);
  }
  template <bool Split>
  kernels::Sums softened_sum(const FloatList<6>& s, float x, float y, float z, float h, float hinv,
                             std::int32_t self) const {
    return kernels::softened_sum<Split>(s.size, s[0], s[1], s[2], s[3], s[4], s[5], s.index.data(), x, y, z, h,
                                        hinv, self, split_);
  }

  const Octree& tree_;  // the targets
  Sources src_;
  const TargetTable& table_;
  std::span<const std::uint32_t> active_before_;  // tree order: active targets before k (empty: all)
  double theta2_;
  bool quadrupole_;
  bool split_on_;
  double cut2_;
  bool periodic_;
  Vec3 period_;
  const kernels::SplitTables& split_;
  double G_;
  std::uint32_t max_group_;
  GravityField& field_;
  InteractionLists inherited_;  // accepted for ancestors of the current target node (task origin)
  InteractionLists local_;      // decided at the current group (group origin)
  std::vector<std::vector<std::uint32_t>> passed_;  // candidates per target depth
  std::vector<std::uint32_t> stack_;
  Vec3 task_origin_;
};

}  // namespace

namespace {

void check_options(const TreeGravityOptions& options, bool first_step) {
  if (options.max_group_size < 1) throw Error("tree_gravity: max_group_size must be >= 1");
  if (options.split.on() && !(options.split.cut > 0))
    throw Error("tree_gravity: the force split needs a cut radius > 0");
  if (options.periodic()) {
    if (!options.split.on())
      throw Error("tree_gravity: a periodic box needs the TreePM force split (the mesh carries the images)");
    for (int k = 0; k < 3; ++k)
      if (!(2 * options.split.cut < options.period[k]))
        throw Error("tree_gravity: the short-range cut " + std::to_string(options.split.cut) +
                    " must be below half the periodic box side " + std::to_string(options.period[k]));
  }
  const OpeningCriterion& crit = options.criterion;
  if (crit.type == OpeningCriterion::Type::BarnesHut || first_step) {
    if (!(crit.error_tol_theta > 0)) throw Error("tree_gravity: ErrTolTheta must be > 0");
  } else if (!(crit.error_tol_force_acc > 0)) {
    throw Error("tree_gravity: ErrTolForceAcc must be > 0");
  }
}

// The walk of every target of `tree` against `sources`, added into `field`.
void walk(const Octree& tree, const Sources& sources, std::span<const double> old_acceleration, double G,
          const TreeGravityOptions& options, GravityField& field, TreeGravityStats* stats,
          std::span<const std::uint8_t> active) {
  const std::size_t n = tree.size();
  if (!old_acceleration.empty() && old_acceleration.size() != n)
    throw Error("tree_gravity: " + std::to_string(old_acceleration.size()) + " old accelerations for " +
                std::to_string(n) + " particles");
  if (!active.empty() && active.size() != n)
    throw Error("tree_gravity: " + std::to_string(active.size()) + " active flags for " + std::to_string(n) +
                " particles");
  check_options(options, old_acceleration.empty());
  if (n == 0 || sources.roots.empty()) return;

  std::vector<double> old_acc_tree;  // tree order
  if (!old_acceleration.empty()) {
    old_acc_tree.resize(n);
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
    for (std::size_t k = 0; k < n; ++k) old_acc_tree[k] = old_acceleration[tree.particle_index[k]];
  }
  const TargetTable table = make_target_table(tree, old_acc_tree, G, options.criterion);
  std::vector<std::uint32_t> active_before;  // tree order; empty: every particle a target
  if (!active.empty()) {
    active_before.resize(n + 1);
    active_before[0] = 0;
#pragma omp parallel for schedule(static) if (n >= kThreadedLoopFrom)
    for (std::size_t k = 0; k < n; ++k) active_before[k + 1] = active[tree.particle_index[k]] ? 1 : 0;
    for (std::size_t k = 0; k < n; ++k) active_before[k + 1] += active_before[k];
  }
  const ShortRangeTable split_table(options.split);
  kernels::SplitTables split;
  if (options.split.on()) {
    for (int c = 0; c < 4; ++c) {
      split.value[c] = split_table.value[c].data();
      split.slope[c] = split_table.slope[c].data();
    }
    split.bins_per_length = split_table.bins_per_length;
    split.cut2 = split_table.cut2;
    split.last_bin = ShortRangeTable::kBins;
  }
  // Tasks: subtrees of at most ~n/64 particles (independent of the thread count, so the
  // result is too), each walked by one thread.
  const auto task_size = std::max<std::uint32_t>(static_cast<std::uint32_t>(options.max_group_size),
                                                 static_cast<std::uint32_t>(n / 64));
  const std::vector<std::uint32_t> tasks = tree.groups(task_size);
  const auto ntasks = static_cast<std::int64_t>(tasks.size());

  double walk_s = 0, eval_s = 0, cpu_s = 0;
  std::uint64_t groups = 0, visited = 0, n_multipole = 0, n_particle = 0, n_softened = 0;
#pragma omp parallel reduction(+ : walk_s, eval_s, cpu_s, groups, visited, n_multipole, n_particle, n_softened)
  {
    const double cpu0 = thread_cpu_seconds();
    Walker walker(tree, sources, table, options, split, G, field, active_before);
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t i = 0; i < ntasks; ++i) walker.run_task(tasks[i]);
    walk_s += walker.walk_seconds;
    eval_s += walker.eval_seconds;
    groups += walker.groups;
    visited += walker.visited;
    n_multipole += walker.n_multipole;
    n_particle += walker.n_particle;
    n_softened += walker.n_softened;
    cpu_s += thread_cpu_seconds() - cpu0;
  }
  if (stats) {
    // CPU time split between walk and sums in the ratio of their wall-clock times (the
    // thread CPU clock is a system call, too slow to read per group)
    const double wall = walk_s + eval_s;
    stats->walk_seconds += wall > 0 ? cpu_s * walk_s / wall : 0;
    stats->evaluation_seconds += wall > 0 ? cpu_s * eval_s / wall : 0;
    stats->groups += groups;
    stats->nodes_visited += visited;
    stats->multipole_interactions += n_multipole;
    stats->particle_interactions += n_particle;
    stats->softened_interactions += n_softened;
  }
}

}  // namespace

GravityField tree_gravity(const Octree& tree, std::span<const double> old_acceleration, double G,
                          const TreeGravityOptions& options, TreeGravityStats* stats,
                          std::span<const std::uint8_t> active) {
  const std::size_t n = tree.size();
  GravityField field;
  field.acceleration.assign(n, Vec3{});
  field.potential.assign(n, 0.0);
  field.interactions.assign(n, 0);
  static constexpr std::uint32_t kRoot[1] = {0};
  const Sources self{tree.nodes.data(), tree.position.data(), tree.mass.data(), tree.softening.data(),
                     std::span<const std::uint32_t>(kRoot, tree.nodes.empty() ? 0 : 1), false};
  walk(tree, self, old_acceleration, G, options, field, stats, active);
  return field;
}

void add_imported_gravity(const Octree& tree, const ImportedTree& imported, std::span<const double> old_acceleration,
                          double G, const TreeGravityOptions& options, GravityField& field, TreeGravityStats* stats,
                          std::span<const std::uint8_t> active) {
  const std::size_t n = tree.size();
  if (field.acceleration.size() != n || field.potential.size() != n || field.interactions.size() != n)
    throw Error("add_imported_gravity: the field does not match the tree's " + std::to_string(n) + " particles");
  const std::size_t np = imported.position.size();
  if (imported.mass.size() != np || imported.softening.size() != np)
    throw Error("add_imported_gravity: imported particle arrays of different sizes");
  for (std::uint32_t r : imported.roots)
    if (r >= imported.nodes.size()) throw Error("add_imported_gravity: root " + std::to_string(r) + " out of range");
  const Sources sources{imported.nodes.data(), imported.position.data(), imported.mass.data(),
                        imported.softening.data(), imported.roots, true};
  walk(tree, sources, old_acceleration, G, options, field, stats, active);
}

}  // namespace gcturb::gravity
