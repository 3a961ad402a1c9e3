// Cutting the Peano-Hilbert curve into one segment per rank (Springel 2005, §5.1) and moving
// particles to the rank that owns their segment.
//
// The cut is found by a parallel 16-way search on the 63-bit key space: every rank sorts its
// keys once, then each round evaluates, for every rank boundary at once, the work below 15
// trial keys with binary searches in its sorted keys and one MPI_Allreduce over ranks. A
// boundary needs at most 16 rounds, all boundaries share them: 16 allreduces of
// 15 (ranks - 1) integers, independent of N (a bisection's 64 allreduces were most of the
// domain update's latency on many ranks: docs/architecture.md, "Communication per step").
// Work is summed as integers, so the cut does not depend on the order of the sum, i.e. on how
// particles were spread over the ranks.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>

#include "domain/collective_error.hpp"
#include "domain/decomposition.hpp"

namespace gcturb::domain {
namespace {

using Work = std::int64_t;
// Exact products of a work sum with the rank count (GCC/Clang extension; __extension__
// keeps -Wpedantic quiet about it).
__extension__ using WideWork = __int128;

// Sort key of a particle inside a rank: gas first (Gadget-2 keeps gas at the start of P[]),
// then along the curve, then by ID; `index` (position before sorting) makes the order total.
struct CurvePlace {
  std::uint64_t not_gas;  // 0 or 1 (64 bits: the struct packs into 32 bytes either way)
  std::uint64_t key;
  std::uint64_t id;
  std::size_t index;
  friend bool operator<(const CurvePlace& a, const CurvePlace& b) {
    if (a.not_gas != b.not_gas) return a.not_gas < b.not_gas;
    if (a.key != b.key) return a.key < b.key;
    if (a.id != b.id) return a.id < b.id;
    return a.index < b.index;
  }
};

std::vector<std::uint64_t> keys_of(const ParticleStore& local, const BoundingBox& box) {
  std::vector<std::uint64_t> key(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) key[i] = position_key(box, local.position[i]);
  return key;
}

// Sorts a range that is nearly in order already: between two exchanges the particles drift
// a little, so most keep their place along the curve and the rest move a few places. An
// insertion sort then costs O(n + moves); past a budget of moves it hands over to std::sort.
// The order is total (CurvePlace compares the index last), so either way the result is the
// same permutation.
template <class It>
void sort_nearly_sorted(It first, It last) {
  const auto n = static_cast<std::size_t>(last - first);
  std::size_t moves = 0;
  const std::size_t budget = 8 * n + 64;
  for (It i = first + (n > 0 ? 1 : 0); i < last; ++i) {
    if (!(*i < *(i - 1))) continue;
    auto x = std::move(*i);
    It hole = i;
    do {
      *hole = std::move(*(hole - 1));
      --hole;
      if (++moves > budget) {
        *hole = std::move(x);
        std::sort(first, last);
        return;
      }
    } while (hole != first && x < *(hole - 1));
    *hole = std::move(x);
  }
}

// The local particles sorted by (key, ID, index), all types together (the order of sending).
// The store holds its gas first and each type run in the order of the last exchange, so the
// two runs are sorted apart (each nearly in order) and merged.
std::vector<CurvePlace> curve_order(const std::vector<std::uint64_t>& key, const std::vector<std::uint64_t>& id,
                                    std::size_t n_gas) {
  std::vector<CurvePlace> order(key.size());
  for (std::size_t i = 0; i < key.size(); ++i) order[i] = {0, key[i], id[i], i};
  const auto middle = order.begin() + static_cast<std::ptrdiff_t>(std::min(n_gas, order.size()));
  sort_nearly_sorted(order.begin(), middle);
  sort_nearly_sorted(middle, order.end());
  std::inplace_merge(order.begin(), middle, order.end());
  return order;
}

// Where each field of the store sits in a packed particle record (the layout of
// ParticleStore::pack), followed by the particle's 8-byte key.
struct RecordLayout {
  std::vector<std::size_t> offset;  // per field, in for_each_field order
  std::size_t type_offset = 0, id_offset = 0, key_offset = 0, bytes = 0;
};
RecordLayout record_layout(const ParticleStore& store) {
  RecordLayout layout;
  store.for_each_field([&](const auto& v) {
    if (static_cast<const void*>(&v) == &store.type) layout.type_offset = layout.bytes;
    if (static_cast<const void*>(&v) == &store.id) layout.id_offset = layout.bytes;
    layout.offset.push_back(layout.bytes);
    layout.bytes += sizeof(v[0]);
  });
  layout.key_offset = layout.bytes;
  layout.bytes += sizeof(std::uint64_t);
  return layout;
}

// Integer work per local particle: 1 each for equal work, else work / max(work) in units of
// 2^-32 (fewer bits above 2^29 particles, so that twice the total fits in 63 bits).
// Returns all-ones also when every work value is zero.
std::vector<Work> integer_work(const std::vector<double>& work, std::size_t n, MPI_Comm comm) {
  std::string problem;
  if (!work.empty() && work.size() != n)
    problem = "domain decomposition: " + std::to_string(work.size()) + " work values for " +
              std::to_string(n) + " local particles";
  double local_max = 0;
  for (std::size_t i = 0; problem.empty() && i < work.size(); ++i) {
    if (!(work[i] >= 0) || !std::isfinite(work[i]))
      problem = "domain decomposition: work value " + std::to_string(work[i]) + " of local particle " +
                std::to_string(i) + " is negative or not finite";
    local_max = std::max(local_max, work[i]);
  }
  throw_if_any_rank(problem, comm);

  // [any rank gave work, largest work]; a rank without particles gives no work either way.
  double local_flags[2] = {work.empty() ? 0.0 : 1.0, local_max}, flags[2];
  MPI_Allreduce(local_flags, flags, 2, MPI_DOUBLE, MPI_MAX, comm);
  long long local_n = static_cast<long long>(n), total_n = 0;
  MPI_Allreduce(&local_n, &total_n, 1, MPI_LONG_LONG, MPI_SUM, comm);
  if (flags[0] > 0 && work.empty() && n > 0)
    problem = "domain decomposition: no work values given on this rank while other ranks gave them";
  throw_if_any_rank(problem, comm);

  std::vector<Work> w(n, 1);
  if (flags[0] > 0 && flags[1] > 0) {
    const double scale = std::ldexp(1.0, 61) / static_cast<double>(std::max(total_n, 1ll << 29));
    for (std::size_t i = 0; i < n; ++i) w[i] = std::llround(work[i] / flags[1] * scale);
  }
  return w;
}

// first_key of the cut with equal work per rank. `sorted_key` are the local keys in
// ascending order, `below[k]` the work of the first k of them.
//
// Boundary r (1 <= r < ranks) is the smallest key k whose cell's work midpoint,
// (W(k) + W(k+1)) / 2 with W(k) the global work of keys < k, reaches r W_total / ranks:
// a cell goes to the earlier rank if more than half its work lies below the target, so every
// boundary is within half a cell's work of its target. W is non-decreasing, hence so is the
// midpoint, and the boundaries are non-decreasing in r.
std::vector<std::uint64_t> find_cut(const std::vector<std::uint64_t>& sorted_key,
                                    const std::vector<Work>& below, MPI_Comm comm) {
  int ranks = 1;
  MPI_Comm_size(comm, &ranks);
  Work total = below.back();
  MPI_Allreduce(MPI_IN_PLACE, &total, 1, MPI_INT64_T, MPI_SUM, comm);

  auto work_below = [&](std::uint64_t k) {
    return below[static_cast<std::size_t>(std::lower_bound(sorted_key.begin(), sorted_key.end(), k) -
                                          sorted_key.begin())];
  };
  // Each round splits every open [lo, hi] into kWays parts at kWays - 1 trial keys, all
  // boundaries' trials in one allreduce; the answer stays in [lo, hi] (the predicate is
  // monotone), so the cut is the same as a bisection's, in 16 rounds instead of 64.
  constexpr int kWays = 16, kTrials = kWays - 1;
  const int boundaries = ranks - 1;
  std::vector<std::uint64_t> lo(boundaries, 0), hi(boundaries, kKeyEnd), trial(boundaries * kTrials);
  std::vector<Work> midpoint_sum(boundaries * kTrials);
  for (int round = 0; round < 20; ++round) {  // 16 rounds always suffice (16^16 = 2^64); 20 is a guard
    bool open = false;
    for (int b = 0; b < boundaries; ++b) {
      open = open || lo[b] < hi[b];
      for (int j = 0; j < kTrials; ++j) {
        const std::size_t t = static_cast<std::size_t>(b * kTrials + j);
        trial[t] = lo[b] + static_cast<std::uint64_t>(static_cast<WideWork>(hi[b] - lo[b]) * (j + 1) / kWays);
        midpoint_sum[t] = work_below(trial[t]) + work_below(trial[t] + 1);
      }
    }
    if (!open) break;  // the same on every rank: lo and hi only change through reduced sums
    MPI_Allreduce(MPI_IN_PLACE, midpoint_sum.data(), boundaries * kTrials, MPI_INT64_T, MPI_SUM, comm);
    for (int b = 0; b < boundaries; ++b) {
      if (lo[b] == hi[b]) continue;
      // the first trial k with (W(k) + W(k+1)) / 2 >= (b+1) total / ranks, exactly
      const WideWork rhs = static_cast<WideWork>(2) * (b + 1) * total;
      int j = 0;
      while (j < kTrials && static_cast<WideWork>(ranks) * midpoint_sum[static_cast<std::size_t>(b * kTrials + j)] < rhs)
        ++j;
      if (j > 0) lo[b] = trial[static_cast<std::size_t>(b * kTrials + j - 1)] + 1;
      if (j < kTrials) hi[b] = trial[static_cast<std::size_t>(b * kTrials + j)];
    }
  }
  std::vector<std::uint64_t> first_key(ranks + 1);
  first_key[0] = 0;
  for (int b = 0; b < boundaries; ++b) first_key[b + 1] = lo[b];
  first_key[ranks] = kKeyEnd;
  return first_key;
}

// Send every particle to the owner of its key under first_key, receive this rank's, and
// order them gas first, then by (key, ID). `key` holds the local particles' keys on entry
// and the new local particles' keys on return; `order` is curve_order(key, local.id, gas).
// Leaving particles are packed field by field into records of one particle each (with the
// key, so the receiver need not recompute it); particles that stay are not packed at all
// (usually most of them, when re-decomposing every few steps). Both are then copied straight
// into their final places.
void route(ParticleStore& local, std::vector<std::uint64_t>& key, const std::vector<CurvePlace>& order,
           const std::vector<std::uint64_t>& first_key, MPI_Comm comm) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  const std::size_t n = order.size();

  // Along the curve, each rank's particles form one contiguous run of `order`.
  std::vector<int> send_count(ranks, 0), recv_count(ranks, 0), send_offset(ranks, 0), recv_offset(ranks, 0);
  {
    int owner = 0;
    for (const CurvePlace& place : order) {
      while (place.key >= first_key[owner + 1]) ++owner;
      ++send_count[owner];
    }
  }
  std::size_t stay_begin = 0;
  for (int r = 0; r < rank; ++r) stay_begin += static_cast<std::size_t>(send_count[r]);
  const std::size_t stay_count = static_cast<std::size_t>(send_count[rank]);
  send_count[rank] = 0;  // staying particles do not go through MPI
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm);
  std::size_t received = 0;
  for (int r = 0; r < ranks; ++r) {
    if (r > 0) {
      send_offset[r] = send_offset[r - 1] + send_count[r - 1];
      recv_offset[r] = recv_offset[r - 1] + recv_count[r - 1];
    }
    received += static_cast<std::size_t>(recv_count[r]);
  }

  const RecordLayout layout = record_layout(local);
  const std::size_t bytes = layout.bytes;
  const std::size_t leaving = n - stay_count;
  std::unique_ptr<char[]> send_buffer(new char[leaving * bytes + 1]);  // uninitialised on purpose
  {
    // Send slot s of the buffer holds order[s] for s before the staying run, order[s + stay]
    // after it.
    auto sent = [&](std::size_t s) -> const CurvePlace& { return order[s < stay_begin ? s : s + stay_count]; };
    std::size_t f = 0;
    local.for_each_field([&](const auto& v) {
      const std::size_t off = layout.offset[f++];
      for (std::size_t s = 0; s < leaving; ++s)
        std::memcpy(send_buffer.get() + s * bytes + off, &v[sent(s).index], sizeof(v[0]));
    });
    for (std::size_t s = 0; s < leaving; ++s)
      std::memcpy(send_buffer.get() + s * bytes + layout.key_offset, &sent(s).key, sizeof(std::uint64_t));
  }
  std::unique_ptr<char[]> recv_buffer(new char[received * bytes + 1]);

  // Counts are in particles (a contiguous type of one record), so the exchange works for up
  // to 2^31 particles per pair of ranks, not 2^31 bytes.
  MPI_Datatype record_type;
  MPI_Type_contiguous(static_cast<int>(bytes), MPI_BYTE, &record_type);
  MPI_Type_commit(&record_type);
  MPI_Alltoallv(send_buffer.get(), send_count.data(), send_offset.data(), record_type,
                recv_buffer.get(), recv_count.data(), recv_offset.data(), record_type, comm);
  MPI_Type_free(&record_type);
  send_buffer.reset();

  // The new local set: staying particles (index into `local`) and received ones (index into
  // the buffer, marked by the top bit), sorted into their final order.
  constexpr std::size_t kFromBuffer = std::size_t{1} << 63;
  // The staying particles are in curve order already: split into gas and the rest (stably),
  // they are in final order, and the received ones are sorted apart and merged in.
  std::vector<CurvePlace> places(stay_count + received);
  for (std::size_t i = 0; i < stay_count; ++i) {
    places[i] = order[stay_begin + i];
    places[i].not_gas = local.type[places[i].index] != kGasType;
  }
  std::stable_partition(places.begin(), places.begin() + static_cast<std::ptrdiff_t>(stay_count),
                        [](const CurvePlace& p) { return p.not_gas == 0; });
  for (std::size_t i = 0; i < received; ++i) {
    const char* record = recv_buffer.get() + i * bytes;
    CurvePlace& place = places[stay_count + i];
    std::uint8_t type;
    std::memcpy(&type, record + layout.type_offset, sizeof type);
    place.not_gas = type != kGasType;
    std::memcpy(&place.key, record + layout.key_offset, sizeof(std::uint64_t));
    std::memcpy(&place.id, record + layout.id_offset, sizeof(std::uint64_t));
    place.index = i | kFromBuffer;
  }
  const auto first_received = places.begin() + static_cast<std::ptrdiff_t>(stay_count);
  std::sort(first_received, places.end());
  std::inplace_merge(places.begin(), first_received, places.end());

  // Field by field through one scratch buffer (allocating a whole new store would touch
  // ~120 bytes per particle of fresh memory, which costs more than the copying itself).
  const std::size_t total = places.size();
  std::size_t largest_field = 0;
  local.for_each_field([&](const auto& v) { largest_field = std::max(largest_field, sizeof(v[0])); });
  std::unique_ptr<char[]> scratch(new char[total * largest_field + 1]);
  std::size_t f = 0;
  local.for_each_field([&](auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    const std::size_t off = layout.offset[f++];
    char* out = scratch.get();
    for (std::size_t i = 0; i < total; ++i) {
      const std::size_t index = places[i].index;
      const char* from = (index & kFromBuffer) ? recv_buffer.get() + (index & ~kFromBuffer) * bytes + off
                                               : reinterpret_cast<const char*>(&v[index]);
      std::memcpy(out + i * sizeof(T), from, sizeof(T));
    }
    v.resize(total);
    if (total > 0) std::memcpy(v.data(), out, total * sizeof(T));  // data() may be null at 0
  });
  key.resize(places.size());
  for (std::size_t i = 0; i < places.size(); ++i) key[i] = places[i].key;
}

}  // namespace

Decomposition decompose(ParticleStore& local, const std::vector<double>& work, MPI_Comm comm) {
  const std::vector<Work> w = integer_work(work, local.size(), comm);
  Decomposition d;
  d.box = global_bounding_box(local, comm);
  d.key = keys_of(local, d.box);

  const std::vector<CurvePlace> order = curve_order(d.key, local.id, local.count_gas());
  std::vector<std::uint64_t> sorted_key(order.size());
  std::vector<Work> below(order.size() + 1, 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    sorted_key[k] = order[k].key;
    below[k + 1] = below[k] + w[order[k].index];
  }
  d.first_key = find_cut(sorted_key, below, comm);
  route(local, d.key, order, d.first_key, comm);
  return d;
}

int owner_of_key(const Decomposition& d, std::uint64_t key) {
  const auto it = std::upper_bound(d.first_key.begin(), d.first_key.end(), key);
  return static_cast<int>(it - d.first_key.begin()) - 1;
}

void exchange(ParticleStore& local, Decomposition& d, MPI_Comm comm) {
  d.key = keys_of(local, d.box);
  route(local, d.key, curve_order(d.key, local.id, local.count_gas()), d.first_key, comm);
}

}  // namespace gcturb::domain
