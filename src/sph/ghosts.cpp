#include "sph/ghosts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace gcturb::sph {

// What travels for one imported particle: the inputs of both passes and the density block.
struct GhostExchange::Record {
  std::uint64_t id;
  double x[3], v[3];
  double mass, smoothing_length, entropy;
  double density, grad_h_factor, div_v, curl_v, num_ngb;
};

GhostExchange::GhostExchange(const Box& box, MPI_Comm comm) : box_(box), comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
}

double GhostExchange::distance2(const double* a, const double* b) const {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    double d = std::max({0.0, b[k] - a[3 + k], a[k] - b[3 + k]});
    if (box_.periodic) {
      const double l = box_.length[static_cast<std::size_t>(k)];
      for (const double s : {-l, l}) d = std::min(d, std::max({0.0, b[k] - (a[3 + k] + s), (a[k] + s) - b[3 + k]}));
    }
    d2 += d * d;
  }
  return d2;
}

// A little beyond the reach: the finder computes r_ij with other roundings.
static double with_slack(double reach) { return reach * (1 + 1e-9); }

double GhostExchange::h_max(const GasSet& gas, const std::vector<std::uint32_t>& order, std::size_t first,
                            std::size_t last) const {
  double h_max = 0;
  for (std::size_t q = first; q < std::min(order.size(), last); ++q) h_max = std::max(h_max, h_of(gas, order[q]));
  return h_max;
}

double GhostExchange::h_of(const GasSet& gas, std::uint32_t i) const {
  const double h = gas.smoothing_length[i];
  return h > 0 ? h : fallback_h_;
}

double GhostExchange::asked_h_max(const GasSet& gas, std::size_t p) const {
  return h_max(gas, solved_order_, asked_begin_[p], asked_begin_[p + 1]);
}

template <class Reach>
std::vector<std::vector<std::uint32_t>> GhostExchange::near_patches(int rank, Reach&& reach) const {
  std::vector<std::vector<std::uint32_t>> out(mine_.size());
  const int first = patch_begin_[static_cast<std::size_t>(rank)], last = patch_begin_[static_cast<std::size_t>(rank) + 1];
  for (std::size_t q = 0; q < mine_.size(); ++q)
    for (int b = first; b < last; ++b) {
      const Patch& theirs = patches_[static_cast<std::size_t>(b)];
      const double r = with_slack(reach(q, theirs));
      if (distance2(mine_[q].data(), theirs.data()) < r * r) out[q].push_back(static_cast<std::uint32_t>(b));
    }
  return out;
}

bool GhostExchange::near(const Vec3& x, double radius, const std::vector<std::uint32_t>& candidates) const {
  const double point[6] = {x[0], x[1], x[2], x[0], x[1], x[2]};
  for (std::uint32_t b : candidates) {
    const Patch& theirs = patches_[b];
    const double r = with_slack(radius >= 0 ? radius : theirs[6]);
    if (distance2(point, theirs.data()) < r * r) return true;
  }
  return false;
}

void GhostExchange::import(GasSet& gas, double fallback_h, std::span<const std::uint8_t> solved) {
  gas.resize(gas.n_local);
  imported_ = 0;
  send_.assign(static_cast<std::size_t>(ranks_), {});
  if (ranks_ == 1) return;
  fallback_h_ = fallback_h;
  if (!solved.empty() && solved.size() < gas.n_local)
    throw Error("SPH ghost exchange: the solved flags cover fewer particles than the local gas");
  // Local particles in Morton order of their cell in the local box (10 bits per axis).
  const std::size_t n = gas.n_local;
  Vec3 lo{0, 0, 0}, hi{0, 0, 0};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = i == 0 ? gas.position[i][k] : std::min(lo[k], gas.position[i][k]);
      hi[k] = i == 0 ? gas.position[i][k] : std::max(hi[k], gas.position[i][k]);
    }
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t k3 = 0;
    for (int k = 0; k < 3; ++k) {
      const double extent = hi[k] - lo[k];
      const double u = extent > 0 ? (gas.position[i][k] - lo[k]) / extent : 0.0;
      // (a non-finite position gets cell 0 here; the neighbour tree reports it)
      const std::uint64_t c = static_cast<std::uint64_t>(std::min(1023.0, std::max(0.0, u * 1024.0)));
      for (int bit = 0; bit < 10; ++bit) k3 |= ((c >> bit) & 1u) << (3 * bit + k);
    }
    key[i] = (k3 << 32) | i;  // ties by index: the same order on every run
  }
  std::sort(key.begin(), key.end());
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) order_[i] = static_cast<std::uint32_t>(key[i] & 0xffffffffu);
  solved_order_.clear();
  for (std::uint32_t i : order_)
    if (solved.empty() || solved[i]) solved_order_.push_back(i);
  // The sent patches: runs of kPatchSize of order_, each its particles' tight box.
  const auto empty_box = [] {
    Patch box{};
    for (std::size_t k = 0; k < 3; ++k) {
      box[k] = std::numeric_limits<double>::max();
      box[3 + k] = std::numeric_limits<double>::lowest();
    }
    return box;
  };
  const auto grow = [&](Patch& box, std::uint32_t i) {
    for (std::size_t k = 0; k < 3; ++k) {
      box[k] = std::min(box[k], gas.position[i][static_cast<int>(k)]);
      box[3 + k] = std::max(box[3 + k], gas.position[i][static_cast<int>(k)]);
    }
  };
  mine_.assign((n + kPatchSize - 1) / kPatchSize, empty_box());
  for (std::size_t q = 0; q < n; ++q) grow(mine_[q / kPatchSize], order_[q]);
  // The asked-for patches: runs of solved_order_ of up to kPatchSize, each ended before a
  // particle that would stretch its box beyond kPatchStretch times the largest h in it (when
  // few particles are solved, consecutive ones along the curve can lie far apart, and one
  // box around them would ask for all the gas between them).
  asked_.clear();
  asked_begin_.assign(1, 0);
  double patch_h = 0;
  for (std::size_t q = 0; q < solved_order_.size(); ++q) {
    const std::uint32_t i = solved_order_[q];
    const double h = h_of(gas, i);
    bool fits = !asked_.empty() && q - asked_begin_.back() < kPatchSize;
    if (fits) {
      Patch box = asked_.back();
      grow(box, i);
      const double limit = kPatchStretch * std::max(patch_h, h);
      for (std::size_t k = 0; k < 3; ++k) fits = fits && box[3 + k] - box[k] <= limit;
    }
    if (!fits) {
      if (!asked_.empty()) asked_begin_.push_back(q);
      asked_.push_back(empty_box());
      patch_h = 0;
    }
    grow(asked_.back(), i);
    patch_h = std::max(patch_h, h);
    asked_.back()[6] = 1.3 * patch_h;  // the margin
  }
  if (!asked_.empty()) asked_begin_.push_back(solved_order_.size());
  reimport(gas);
}

void GhostExchange::reimport(GasSet& gas) {
  gas.resize(gas.n_local);
  imported_ = 0;
  send_.assign(static_cast<std::size_t>(ranks_), {});
  if (ranks_ == 1) return;
  // Every rank's asked-for patches (7 doubles each).
  const std::size_t n_ranks = static_cast<std::size_t>(ranks_);
  int my_count = static_cast<int>(asked_.size() * 7);
  std::vector<int> counts(n_ranks), offsets(n_ranks);
  MPI_Allgather(&my_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  patch_begin_.assign(n_ranks + 1, 0);
  for (std::size_t r = 0; r < n_ranks; ++r) {
    offsets[r] = 7 * patch_begin_[r];
    patch_begin_[r + 1] = patch_begin_[r] + counts[r] / 7;
  }
  patches_.resize(static_cast<std::size_t>(patch_begin_[n_ranks]));
  MPI_Allgatherv(asked_.data(), my_count, MPI_DOUBLE, patches_.data(), counts.data(), offsets.data(), MPI_DOUBLE,
                 comm_);
  for (int r = 0; r < ranks_; ++r) {
    if (r == rank_) continue;
    // j goes to r when within the margin of one of r's patches.
    const auto candidates = near_patches(r, [](std::size_t, const Patch& theirs) { return theirs[6]; });
    auto& list = send_[static_cast<std::size_t>(r)];
    for (std::size_t p = 0; p < mine_.size(); ++p) {
      if (candidates[p].empty()) continue;
      for (std::size_t q = p * kPatchSize; q < std::min(order_.size(), (p + 1) * kPatchSize); ++q)
        if (near(gas.position[order_[q]], -1, candidates[p])) list.push_back(order_[q]);
    }
    std::sort(list.begin(), list.end());
  }
  exchange(gas, false);
}

bool GhostExchange::margin_sufficient(const GasSet& gas) const {
  int ok = 1;
  if (ranks_ > 1) {
    for (std::size_t p = 0; p < asked_.size() && ok; ++p) ok = asked_h_max(gas, p) <= asked_[p][6] ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, comm_);
  }
  return ok != 0;
}

void GhostExchange::widen(const GasSet& gas) {
  for (std::size_t p = 0; p < asked_.size(); ++p)
    asked_[p][6] = std::max(1.25 * asked_h_max(gas, p), asked_[p][6]);
}

void GhostExchange::refresh(GasSet& gas, NeighbourLists& lists) {
  if (ranks_ == 1) return;
  // The same particles first (their indices on the receiver do not change), then those whose
  // support reaches a patch of the receiver although the margins did not.
  std::vector<std::uint8_t> sent(gas.n_local);
  std::vector<double> patch_h(mine_.size());
  for (std::size_t p = 0; p < mine_.size(); ++p) patch_h[p] = h_max(gas, order_, p * kPatchSize, (p + 1) * kPatchSize);
  for (int r = 0; r < ranks_; ++r) {
    if (r == rank_) continue;
    auto& list = send_[static_cast<std::size_t>(r)];
    std::fill(sent.begin(), sent.end(), 0);
    for (std::uint32_t i : list) sent[i] = 1;
    const auto candidates = near_patches(r, [&](std::size_t p, const Patch&) { return patch_h[p]; });
    const std::size_t before = list.size();
    for (std::size_t p = 0; p < mine_.size(); ++p) {
      if (candidates[p].empty()) continue;
      for (std::size_t q = p * kPatchSize; q < std::min(order_.size(), (p + 1) * kPatchSize); ++q) {
        const std::uint32_t i = order_[q];
        if (!sent[i] && near(gas.position[i], gas.smoothing_length[i], candidates[p])) list.push_back(i);
      }
    }
    std::sort(list.begin() + static_cast<std::ptrdiff_t>(before), list.end());
  }
  const std::size_t before = gas.size();
  exchange(gas, true);
  const std::size_t n_all = gas.size();
  if (n_all > before) {
    lists.begin.resize(n_all, 0);
    lists.count.resize(n_all, 0);
    lists.has_list.resize(n_all, 0);
  }
}

void GhostExchange::exchange(GasSet& gas, bool refresh) {
  const std::size_t n_ranks = static_cast<std::size_t>(ranks_);
  std::vector<int> send_counts(n_ranks), recv_counts(n_ranks), send_off(n_ranks), recv_off(n_ranks);
  std::size_t total_send = 0;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    send_counts[r] = static_cast<int>(send_[r].size() * sizeof(Record));
    send_off[r] = static_cast<int>(total_send * sizeof(Record));
    total_send += send_[r].size();
  }
  std::vector<Record> out(total_send);
  std::size_t k = 0;
  for (std::size_t r = 0; r < n_ranks; ++r)
    for (std::uint32_t i : send_[r]) {
      Record& rec = out[k++];
      rec.id = gas.id[i];
      for (int d = 0; d < 3; ++d) { rec.x[d] = gas.position[i][d]; rec.v[d] = gas.velocity[i][d]; }
      rec.mass = gas.mass[i];
      rec.smoothing_length = gas.smoothing_length[i];
      rec.entropy = gas.entropy[i];
      rec.density = gas.density[i];
      rec.grad_h_factor = gas.grad_h_factor[i];
      rec.div_v = gas.div_v[i];
      rec.curl_v = gas.curl_v[i];
      rec.num_ngb = gas.num_ngb[i];
    }
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_);
  std::size_t total_recv = 0;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    recv_off[r] = static_cast<int>(total_recv);
    total_recv += static_cast<std::size_t>(recv_counts[r]);
  }
  if (total_recv > static_cast<std::size_t>(std::numeric_limits<int>::max()) ||
      gas.n_local + total_recv / sizeof(Record) > kMaxIndex)
    throw Error("SPH ghost exchange: rank " + std::to_string(rank_) + " would import " +
                std::to_string(total_recv / sizeof(Record)) + " gas particles, more than one rank can index");
  std::vector<Record> in(total_recv / sizeof(Record));
  MPI_Alltoallv(out.data(), send_counts.data(), send_off.data(), MPI_BYTE, in.data(), recv_counts.data(),
                recv_off.data(), MPI_BYTE, comm_);
  if (refresh && gas.n_local + in.size() < gas.size())
    throw Error("SPH ghost exchange: the refresh returned fewer particles than the import (internal error)");
  // Records arrive by source rank, each rank's in its send order. A refresh resends the
  // import's particles first; its extras go after all of those, so imported indices keep.
  std::vector<std::size_t> slot(in.size());
  if (!refresh) imported_from_.assign(n_ranks, 0);
  std::size_t first = 0, extra = gas.size() - gas.n_local, p = 0;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    const std::size_t count = static_cast<std::size_t>(recv_counts[r]) / sizeof(Record);
    for (std::size_t q = 0; q < count; ++q) slot[p++] = refresh && q >= imported_from_[r] ? extra++ : first++;
    if (!refresh) imported_from_[r] = count;
  }
  received_from_.resize(n_ranks);
  for (std::size_t r = 0; r < n_ranks; ++r) received_from_[r] = recv_counts[r] / static_cast<int>(sizeof(Record));
  slot_ = slot;
  gas.resize(gas.n_local + in.size());
  for (std::size_t q = 0; q < in.size(); ++q) {
    const Record& rec = in[q];
    const std::size_t j = gas.n_local + slot[q];
    gas.id[j] = rec.id;
    gas.position[j] = {rec.x[0], rec.x[1], rec.x[2]};
    gas.velocity[j] = {rec.v[0], rec.v[1], rec.v[2]};
    gas.mass[j] = rec.mass;
    gas.smoothing_length[j] = rec.smoothing_length;
    gas.entropy[j] = rec.entropy;
    gas.density[j] = rec.density;
    gas.grad_h_factor[j] = rec.grad_h_factor;
    gas.div_v[j] = rec.div_v;
    gas.curl_v[j] = rec.curl_v;
    gas.num_ngb[j] = rec.num_ngb;
  }
  imported_ = in.size();
}

void GhostExchange::share(std::vector<std::uint8_t>& values, std::size_t n_local) const {
  if (ranks_ == 1) return;
  const std::size_t n_ranks = static_cast<std::size_t>(ranks_);
  std::vector<int> send_counts(n_ranks), send_off(n_ranks), recv_off(n_ranks);
  std::vector<std::uint8_t> out;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    send_off[r] = static_cast<int>(out.size());
    send_counts[r] = static_cast<int>(send_[r].size());
    for (std::uint32_t i : send_[r]) out.push_back(values[i]);
  }
  int total = 0;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    recv_off[r] = total;
    total += received_from_[r];
  }
  std::vector<std::uint8_t> in(static_cast<std::size_t>(total));
  MPI_Alltoallv(out.data(), send_counts.data(), send_off.data(), MPI_BYTE, in.data(), received_from_.data(),
                recv_off.data(), MPI_BYTE, comm_);
  for (std::size_t q = 0; q < in.size(); ++q) values[n_local + slot_[q]] = in[q];
}

void GhostExchange::return_max(std::vector<std::uint8_t>& values, std::size_t n_local) const {
  if (ranks_ == 1) return;
  const std::size_t n_ranks = static_cast<std::size_t>(ranks_);
  // The reverse of share(): the records go back in the order they came.
  std::vector<int> back_counts(n_ranks), back_off(n_ranks), recv_counts(n_ranks), recv_off(n_ranks);
  std::vector<std::uint8_t> out(slot_.size());
  for (std::size_t q = 0; q < slot_.size(); ++q) out[q] = values[n_local + slot_[q]];
  int total_out = 0, total_in = 0;
  for (std::size_t r = 0; r < n_ranks; ++r) {
    back_off[r] = total_out;
    back_counts[r] = received_from_[r];
    total_out += back_counts[r];
    recv_off[r] = total_in;
    recv_counts[r] = static_cast<int>(send_[r].size());
    total_in += recv_counts[r];
  }
  std::vector<std::uint8_t> in(static_cast<std::size_t>(total_in));
  MPI_Alltoallv(out.data(), back_counts.data(), back_off.data(), MPI_BYTE, in.data(), recv_counts.data(),
                recv_off.data(), MPI_BYTE, comm_);
  std::size_t k = 0;
  for (std::size_t r = 0; r < n_ranks; ++r)
    for (std::uint32_t i : send_[r]) {
      values[i] = std::max(values[i], in[k]);
      ++k;
    }
}

}  // namespace gcturb::sph
