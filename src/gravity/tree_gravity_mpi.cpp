// The MPI tree (tree_gravity_mpi.hpp): root cube and domain pieces allgathered, an essential-tree
// walk of the local tree per destination rank, one MPI_Alltoallv of node records and one of
// particles, then the local walk and the walk of the imported pieces.
#include "gravity/tree_gravity_mpi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>

#include "core/error.hpp"
#include "domain/collective_error.hpp"
#include "domain/decomposition.hpp"
#include "gravity/octree.hpp"
#include "gravity/tree_gravity_replicated.hpp"

namespace gcturb::gravity {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxInt = std::numeric_limits<int>::max();

// A piece of a rank's particles seen as one target set (the conservative side of every
// test): a node of its tree with at most kPieceSize(n) particles. Every target group of the
// rank's walk lies inside one piece (pieces hold at least max_group_size particles), so a
// node that passes the tests for a piece passes them for each of its groups. Many small
// pieces, rather than the rank's whole box, let the sender use a node whole for the pieces
// far from it and open it only towards the near ones.
struct Domain {
  double lower[3], upper[3];   // tight bounding box, slightly enlarged
  double min_softening, max_softening;
  double any_geometric;        // 1: some particle uses the Barnes-Hut test
  double min_old_acceleration; // smallest |a_old| > 0 among the others (inf if none)
  double count;                // particles
};
constexpr int kDomainDoubles = sizeof(Domain) / sizeof(double);
static_assert(sizeof(Domain) == kDomainDoubles * sizeof(double));

// One imported particle, as sent.
struct ParticleRecord {
  double x, y, z, mass, h;
};

// The tree-order particles [begin, end) of `tree` as one target set.
Domain piece_domain(const Octree& tree, std::uint32_t begin, std::uint32_t end, const std::vector<double>& old_acc,
                    const OpeningCriterion& crit) {
  Domain d{{kInf, kInf, kInf}, {-kInf, -kInf, -kInf}, kInf, 0, 0, kInf, static_cast<double>(end - begin)};
  const bool geometric_all = crit.type == OpeningCriterion::Type::BarnesHut || old_acc.empty();
  for (std::uint32_t k = begin; k < end; ++k) {
    for (int c = 0; c < 3; ++c) {
      d.lower[c] = std::min(d.lower[c], tree.position[k][c]);
      d.upper[c] = std::max(d.upper[c], tree.position[k][c]);
    }
    d.min_softening = std::min(d.min_softening, tree.softening[k]);
    d.max_softening = std::max(d.max_softening, tree.softening[k]);
    // as tree_gravity's target table: a group with some |a_old| = 0 uses Barnes-Hut
    const double a = geometric_all ? 0.0 : old_acc[tree.particle_index[k]];
    if (!(a > 0)) d.any_geometric = 1;
    else d.min_old_acceleration = std::min(d.min_old_acceleration, a);
  }
  // The walk's target boxes are node boxes rounded outwards in single precision about
  // their centres of mass: enlarge by far more than that rounding.
  if (end > begin) {
    double extent = 0, magnitude = 0;
    for (int k = 0; k < 3; ++k) {
      extent = std::max(extent, d.upper[k] - d.lower[k]);
      magnitude = std::max({magnitude, std::abs(d.lower[k]), std::abs(d.upper[k])});
    }
    const double pad = 1e-5 * extent + 1e-12 * magnitude;
    for (int k = 0; k < 3; ++k) { d.lower[k] -= pad; d.upper[k] += pad; }
  }
  return d;
}

// The pieces of this rank: its tree's nodes of at most max(max_group_size, n / 128)
// particles (a few hundred pieces). Measured on the clumpy 1e5 set on 2 ranks
// (bench_gravity_mpi): one box per rank imported 14994 nodes and 69567 particles in all;
// pieces import 2107 nodes and 6260 particles, the same forces, half the exchange time.
// With an active set, only the pieces that hold an active target (each still with the box of
// all its particles, the box its groups are walked with).
std::vector<Domain> local_pieces(const Octree& tree, const std::vector<double>& old_acc,
                                 const TreeGravityOptions& options, std::span<const std::uint8_t> active) {
  const auto size = std::max<std::size_t>(static_cast<std::size_t>(options.max_group_size), tree.size() / 128);
  std::vector<Domain> pieces;
  for (std::uint32_t n : tree.groups(static_cast<std::uint32_t>(size))) {
    const TreeNode& node = tree.nodes[n];
    bool wanted = node.count > 0 && active.empty();
    for (std::uint32_t k = node.first; !wanted && k < node.first + node.count; ++k)
      wanted = active[tree.particle_index[k]] != 0;
    if (wanted) pieces.push_back(piece_domain(tree, node.first, node.first + node.count, old_acc, options.criterion));
  }
  return pieces;
}

inline double gap(double p, double lo, double hi) { return std::max({lo - p, p - hi, 0.0}); }

// In a periodic box, the smallest gap over the images of p (conservative for every target
// group of the domain, which each takes the image nearest to itself). period 0: plain.
inline double image_gap(double p, double lo, double hi, double period) {
  if (!(period > 0)) return gap(p, lo, hi);
  return std::min({gap(p, lo, hi), gap(p - period, lo, hi), gap(p + period, lo, hi)});
}

// The essential tree of `tree` for the pieces of one rank: node records (children
// consecutive, indices local to this message) and particles, appended to nodes/particles.
// The walk carries the pieces for which a node still matters: a piece for which the node
// passes every test (or lies beyond the short-range cut) drops out below it, since the
// receiver's groups in that piece use the node whole (or skip it) and never its children.
class EssentialWalk {
 public:
  EssentialWalk(const Octree& tree, std::span<const Domain> pieces, const TreeGravityOptions& options, double G,
                std::vector<TreeNode>& nodes, std::vector<ParticleRecord>& particles)
      : tree_(tree), pieces_(pieces), nodes_(nodes), particles_(particles), base_(nodes.size()),
        particle_base_(particles.size()), period_(options.period),
        cut2_(options.split.on() ? options.split.cut * options.split.cut : -1.0) {
    const OpeningCriterion& crit = options.criterion;
    theta2_ = crit.error_tol_theta * crit.error_tol_theta;
    // G M l^2 / r^4 <= alpha |a_old|  <=>  M l^2 <= (alpha |a_old| / G) r^4  (Springel 2005 eq. 18)
    alpha_over_G_ = crit.error_tol_force_acc / G;
  }

  void run() {
    if (tree_.nodes.empty() || pieces_.empty() || !(tree_.nodes[0].mass > 0)) return;
    std::vector<std::uint32_t> all(pieces_.size());
    for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
    std::vector<std::uint32_t> near;
    for (std::uint32_t i : all)
      if (!beyond_cut(tree_.nodes[0], pieces_[i])) near.push_back(i);
    if (near.empty()) return;
    nodes_.emplace_back();
    emit(0, nodes_.size() - 1, near);
  }

 private:
  // TreePM: the node's particles all lie beyond the short-range cut of every target of D.
  bool beyond_cut(const TreeNode& c, const Domain& D) const {
    if (!(cut2_ > 0)) return false;
    const Vec3 lo = c.lower(), hi = c.upper();
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      // the gap between [lo, hi] and the domain: that of its centre to the widened domain
      const double half = 0.5 * (hi[k] - lo[k]);
      const double e = image_gap(0.5 * (lo[k] + hi[k]), D.lower[k] - half, D.upper[k] + half, period_[k]);
      d2 += e * e;
    }
    return d2 > cut2_;
  }
  bool accepted(const TreeNode& c, const Domain& D) const {
    double r2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double e = image_gap(c.com[k], D.lower[k], D.upper[k], period_[k]);
      r2 += e * e;
    }
    const double l2 = static_cast<double>(c.side) * c.side;
    if (D.any_geometric > 0 && !(l2 <= theta2_ * r2)) return false;
    if (D.min_old_acceleration < kInf && !(c.mass * l2 <= alpha_over_G_ * D.min_old_acceleration * r2 * r2))
      return false;
    const Vec3 centre = c.centre();
    const double lim = 0.6 * c.side;
    if (image_gap(centre.x, D.lower[0], D.upper[0], period_[0]) < lim &&
        image_gap(centre.y, D.lower[1], D.upper[1], period_[1]) < lim &&
        image_gap(centre.z, D.lower[2], D.upper[2], period_[2]) < lim)
      return false;
    const double hnode = c.max_softening;
    if (hnode > D.min_softening && r2 < hnode * hnode) return false;
    // periodic: a node used whole must lie within half a box of every target at one image
    // (the receiver's walk opens one that does not: it must have the children)
    for (int k = 0; k < 3; ++k)
      if (period_[k] > 0 && (c.upper_offset[k] - c.lower_offset[k]) + (D.upper[k] - D.lower[k]) > 0.5 * period_[k])
        return false;
    return true;
  }

  // Fills record `slot` (already allocated) for tree node c, needed by the pieces `active`
  // (none of which has it beyond its cut), appending what it needs.
  void emit(std::uint32_t c, std::size_t slot, const std::vector<std::uint32_t>& active) {
    const TreeNode& node = tree_.nodes[c];
    TreeNode rec = node;
    rec.child = 0;
    rec.child_count = 0;
    std::vector<std::uint32_t> opened;  // the pieces that need its children
    for (std::uint32_t i : active)
      if (!accepted(node, pieces_[i])) opened.push_back(i);
    if (opened.empty() && node.count > 1) {
      rec.first = 0;
      rec.count = 0;  // whole: never opened by the receiver
    } else if (node.is_leaf() || opened.empty()) {
      rec.first = static_cast<std::uint32_t>(particles_.size() - particle_base_);
      for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
        const Vec3& x = tree_.position[k];
        particles_.push_back({x.x, x.y, x.z, tree_.mass[k], tree_.softening[k]});
      }
    } else {
      std::uint32_t massive[8];
      std::vector<std::uint32_t> near[8];
      std::uint32_t k = 0;
      for (std::uint32_t ch = node.child; ch < node.child + node.child_count; ++ch) {
        if (!(tree_.nodes[ch].mass > 0)) continue;
        for (std::uint32_t i : opened)
          if (!beyond_cut(tree_.nodes[ch], pieces_[i])) near[k].push_back(i);
        if (!near[k].empty()) massive[k++] = ch;
      }
      const std::size_t first = nodes_.size();
      nodes_.resize(first + k);
      rec.child = static_cast<std::uint32_t>(first - base_);
      rec.child_count = static_cast<std::uint8_t>(k);
      rec.first = 0;  // count stays: > 1, so the receiver never takes it for one particle
      for (std::uint32_t i = 0; i < k; ++i) emit(massive[i], first + i, near[i]);
    }
    nodes_[slot] = rec;
  }

  const Octree& tree_;
  std::span<const Domain> pieces_;
  std::vector<TreeNode>& nodes_;
  std::vector<ParticleRecord>& particles_;
  std::size_t base_, particle_base_;  // where this message begins
  Vec3 period_;
  double cut2_;  // < 0: no cut
  double theta2_ = 0, alpha_over_G_ = 0;
};

std::vector<int> displacements(const std::vector<int>& counts) {
  std::vector<int> d(counts.size(), 0);
  for (std::size_t i = 1; i < counts.size(); ++i) d[i] = d[i - 1] + counts[i - 1];
  return d;
}

void check_input(const ParticleStore& local, const std::vector<double>& h, const std::vector<double>& old_acc,
                 std::span<const std::uint8_t> active, MPI_Comm comm) {
  std::string problem;
  const std::size_t n = local.size();
  if (!active.empty() && active.size() != n) {
    problem = "tree_gravity_mpi: " + std::to_string(active.size()) + " active flags for " + std::to_string(n) +
              " particles";
  } else if (h.size() != n) {
    problem = "tree_gravity_mpi: " + std::to_string(h.size()) + " softening lengths for " + std::to_string(n) +
              " particles";
  } else if (!old_acc.empty() && old_acc.size() != n) {
    problem = "tree_gravity_mpi: " + std::to_string(old_acc.size()) + " old accelerations for " +
              std::to_string(n) + " particles";
  } else {
    for (std::size_t i = 0; i < n && problem.empty(); ++i) {
      if (!(std::isfinite(h[i]) && h[i] >= 0))
        problem = "tree_gravity_mpi: particle ID " + std::to_string(local.id[i]) + " has softening " +
                  std::to_string(h[i]);
      else if (!(std::isfinite(local.mass[i]) && local.mass[i] >= 0))
        problem = "tree_gravity_mpi: particle ID " + std::to_string(local.id[i]) + " has mass " +
                  std::to_string(local.mass[i]);
    }
  }
  domain::throw_if_any_rank(problem, comm);
}

}  // namespace

std::vector<std::uint32_t> tree_gravity_mpi(ParticleStore& local, const std::vector<double>& spline_support,
                                            const std::vector<double>& old_acceleration_magnitude, double G,
                                            const TreeGravityOptions& options, MPI_Comm comm,
                                            TreeGravityStats* stats, EssentialTreeStats* exchange,
                                            std::span<const std::uint8_t> active) {
  if (options.rank_invariant) {
    const double t0 = MPI_Wtime();
    auto cost = tree_gravity_replicated(local, spline_support, old_acceleration_magnitude, G, options, comm, stats,
                                        active);
    if (exchange) exchange->walk_seconds += MPI_Wtime() - t0;
    return cost;
  }
  int ranks = 1, rank = 0;
  MPI_Comm_size(comm, &ranks);
  MPI_Comm_rank(comm, &rank);
  Octree tree;

  if (ranks == 1) {  // the single-rank tree, nothing added
    const double t0 = MPI_Wtime();
    tree.rebuild(local.position, local.mass, spline_support);
    const double t1 = MPI_Wtime();
    GravityField field = tree_gravity(tree, old_acceleration_magnitude, G, options, stats, active);
    local.gravity_acceleration = std::move(field.acceleration);
    local.potential = std::move(field.potential);
    if (exchange) {
      exchange->build_seconds += t1 - t0;
      exchange->walk_seconds += MPI_Wtime() - t1;
    }
    return field.interactions;
  }

  check_input(local, spline_support, old_acceleration_magnitude, active, comm);
  const double t0 = MPI_Wtime();
  // (global_bounding_box checks positions on every rank)
  const domain::BoundingBox box = domain::global_bounding_box(local, comm);
  const Cube root{0.5 * (box.lower + box.upper), box.upper.x - box.lower.x};
  std::string problem;
  try {
    tree.rebuild(local.position, local.mass, spline_support, OctreeOptions{}, root);
  } catch (const Error& e) {
    problem = e.what();
  }
  domain::throw_if_any_rank(problem, comm);
  const double t1 = MPI_Wtime();

  // Every rank's pieces.
  const std::vector<Domain> mine = local_pieces(tree, old_acceleration_magnitude, options, active);
  std::vector<int> piece_count(ranks), piece_offset(ranks, 0);
  const int my_doubles = static_cast<int>(mine.size()) * kDomainDoubles;
  MPI_Allgather(&my_doubles, 1, MPI_INT, piece_count.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) piece_offset[r] = piece_offset[r - 1] + piece_count[r - 1];
  std::vector<Domain> pieces(static_cast<std::size_t>(piece_offset.back() + piece_count.back()) / kDomainDoubles);
  MPI_Allgatherv(mine.data(), my_doubles, MPI_DOUBLE, pieces.data(), piece_count.data(), piece_offset.data(),
                 MPI_DOUBLE, comm);

  // The essential tree for each other rank, in rank order.
  std::vector<TreeNode> send_nodes;
  std::vector<ParticleRecord> send_particles;
  std::vector<int> node_count(ranks, 0), particle_count(ranks, 0);
  for (int r = 0; r < ranks; ++r) {
    if (r == rank) continue;
    const std::size_t nb = send_nodes.size(), pb = send_particles.size();
    const std::span<const Domain> theirs(pieces.data() + piece_offset[r] / kDomainDoubles,
                                         static_cast<std::size_t>(piece_count[r] / kDomainDoubles));
    EssentialWalk(tree, theirs, options, G, send_nodes, send_particles).run();
    node_count[r] = static_cast<int>(std::min<std::size_t>(send_nodes.size() - nb, kMaxInt));
    particle_count[r] = static_cast<int>(std::min<std::size_t>(send_particles.size() - pb, kMaxInt));
  }
  // MPI counts and displacements are ints
  if (send_nodes.size() >= kMaxInt || send_particles.size() >= kMaxInt)
    problem = "tree_gravity_mpi: rank " + std::to_string(rank) + " would send " + std::to_string(send_nodes.size()) +
              " nodes and " + std::to_string(send_particles.size()) + " particles, more than one MPI call moves";
  domain::throw_if_any_rank(problem, comm);
  std::vector<int> node_recv(ranks), particle_recv(ranks);
  MPI_Alltoall(node_count.data(), 1, MPI_INT, node_recv.data(), 1, MPI_INT, comm);
  MPI_Alltoall(particle_count.data(), 1, MPI_INT, particle_recv.data(), 1, MPI_INT, comm);
  const std::vector<int> node_sdisp = displacements(node_count), node_rdisp = displacements(node_recv);
  const std::vector<int> particle_sdisp = displacements(particle_count), particle_rdisp = displacements(particle_recv);

  MPI_Datatype node_type, particle_type;
  MPI_Type_contiguous(static_cast<int>(sizeof(TreeNode)), MPI_BYTE, &node_type);
  MPI_Type_commit(&node_type);
  MPI_Type_contiguous(static_cast<int>(sizeof(ParticleRecord) / sizeof(double)), MPI_DOUBLE, &particle_type);
  MPI_Type_commit(&particle_type);
  ImportedTree imported;
  imported.nodes.resize(static_cast<std::size_t>(node_rdisp.back() + node_recv.back()));
  std::vector<ParticleRecord> recv_particles(static_cast<std::size_t>(particle_rdisp.back() + particle_recv.back()));
  MPI_Alltoallv(send_nodes.data(), node_count.data(), node_sdisp.data(), node_type, imported.nodes.data(),
                node_recv.data(), node_rdisp.data(), node_type, comm);
  MPI_Alltoallv(send_particles.data(), particle_count.data(), particle_sdisp.data(), particle_type,
                recv_particles.data(), particle_recv.data(), particle_rdisp.data(), particle_type, comm);
  MPI_Type_free(&node_type);
  MPI_Type_free(&particle_type);

  // Indices of each message are local to it: shift them into the concatenated arrays.
  for (int s = 0; s < ranks; ++s) {
    if (node_recv[s] == 0) continue;
    const auto nb = static_cast<std::uint32_t>(node_rdisp[s]), pb = static_cast<std::uint32_t>(particle_rdisp[s]);
    imported.roots.push_back(nb);
    for (int k = 0; k < node_recv[s]; ++k) {
      TreeNode& node = imported.nodes[nb + static_cast<std::uint32_t>(k)];
      if (node.is_leaf()) node.first += pb;
      else node.child += nb;
    }
  }
  imported.position.resize(recv_particles.size());
  imported.mass.resize(recv_particles.size());
  imported.softening.resize(recv_particles.size());
  for (std::size_t k = 0; k < recv_particles.size(); ++k) {
    const ParticleRecord& p = recv_particles[k];
    imported.position[k] = {p.x, p.y, p.z};
    imported.mass[k] = p.mass;
    imported.softening[k] = p.h;
  }
  const double t2 = MPI_Wtime();

  GravityField field = tree_gravity(tree, old_acceleration_magnitude, G, options, stats, active);
  add_imported_gravity(tree, imported, old_acceleration_magnitude, G, options, field, stats, active);
  local.gravity_acceleration = std::move(field.acceleration);
  local.potential = std::move(field.potential);
  if (exchange) {
    exchange->nodes_sent += send_nodes.size();
    exchange->particles_sent += send_particles.size();
    exchange->nodes_received += imported.nodes.size();
    exchange->particles_received += recv_particles.size();
    exchange->build_seconds += t1 - t0;
    exchange->exchange_seconds += t2 - t1;
    exchange->walk_seconds += MPI_Wtime() - t2;
  }
  return field.interactions;
}

}  // namespace gcturb::gravity
