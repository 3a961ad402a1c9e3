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

bool GhostExchange::within(const Vec3& x, int rank, double reach) const {
  const auto& b = boxes_[static_cast<std::size_t>(rank)];
  if (b[0] > b[3]) return false;  // that rank holds no gas
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double lo = b[k], hi = b[3 + k];
    double d = std::max({0.0, lo - x[k], x[k] - hi});
    if (box_.periodic) {
      const double l = box_.length[k];
      for (const double image : {x[k] - l, x[k] + l}) d = std::min(d, std::max({0.0, lo - image, image - hi}));
    }
    d2 += d * d;
  }
  // A little beyond the reach: the finder computes r_ij with other roundings.
  const double r = reach * (1 + 1e-9);
  return d2 < r * r;
}

void GhostExchange::import(GasSet& gas, double margin) {
  gas.resize(gas.n_local);
  imported_ = 0;
  send_.assign(static_cast<std::size_t>(ranks_), {});
  if (ranks_ == 1) return;
  std::array<double, 7> mine{};
  for (int k = 0; k < 3; ++k) {
    mine[k] = std::numeric_limits<double>::max();
    mine[3 + k] = std::numeric_limits<double>::lowest();
  }
  for (std::size_t i = 0; i < gas.n_local; ++i)
    for (int k = 0; k < 3; ++k) {
      mine[k] = std::min(mine[k], gas.position[i][k]);
      mine[3 + k] = std::max(mine[3 + k], gas.position[i][k]);
    }
  mine[6] = margin;
  std::vector<double> all(7 * static_cast<std::size_t>(ranks_));
  MPI_Allgather(mine.data(), 7, MPI_DOUBLE, all.data(), 7, MPI_DOUBLE, comm_);
  boxes_.resize(static_cast<std::size_t>(ranks_));
  margins_.resize(static_cast<std::size_t>(ranks_));
  for (int r = 0; r < ranks_; ++r) {
    for (int k = 0; k < 6; ++k) boxes_[static_cast<std::size_t>(r)][static_cast<std::size_t>(k)] = all[7 * r + k];
    margins_[static_cast<std::size_t>(r)] = all[7 * r + 6];
  }
  for (int r = 0; r < ranks_; ++r) {
    if (r == rank_) continue;
    auto& list = send_[static_cast<std::size_t>(r)];
    for (std::size_t i = 0; i < gas.n_local; ++i)
      if (within(gas.position[i], r, margins_[static_cast<std::size_t>(r)]))
        list.push_back(static_cast<std::uint32_t>(i));
  }
  exchange(gas, false);
}

bool GhostExchange::margin_sufficient(const GasSet& gas) const {
  int ok = 1;
  if (ranks_ > 1) {
    double h_max = 0;
    for (std::size_t i = 0; i < gas.n_local; ++i) h_max = std::max(h_max, gas.smoothing_length[i]);
    ok = h_max <= margins_[static_cast<std::size_t>(rank_)] ? 1 : 0;
    MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, comm_);
  }
  return ok != 0;
}

double GhostExchange::wider_margin(const GasSet& gas) const {
  double h_max = 0;
  for (std::size_t i = 0; i < gas.n_local; ++i) h_max = std::max(h_max, gas.smoothing_length[i]);
  return std::max(1.25 * h_max, margins_.empty() ? 0.0 : margins_[static_cast<std::size_t>(rank_)]);
}

void GhostExchange::refresh(GasSet& gas, NeighbourLists& lists) {
  if (ranks_ == 1) return;
  // The same particles first (their indices on the receiver do not change), then those whose
  // support reaches the receiver's box although the margin did not.
  for (int r = 0; r < ranks_; ++r) {
    if (r == rank_) continue;
    auto& list = send_[static_cast<std::size_t>(r)];
    const double margin = margins_[static_cast<std::size_t>(r)];
    for (std::size_t i = 0; i < gas.n_local; ++i) {
      const double h = gas.smoothing_length[i];
      if (h > margin && !within(gas.position[i], r, margin) && within(gas.position[i], r, h))
        list.push_back(static_cast<std::uint32_t>(i));
    }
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

}  // namespace gcturb::sph
