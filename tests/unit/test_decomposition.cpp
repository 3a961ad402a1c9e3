// Domain decomposition along the Peano-Hilbert curve. Run on 1 rank and under
// `mpirun -np 2|3|4`: no particle is lost or changed, each rank's keys lie in its segment, the
// global order (gas and non-gas separately) is the same for every rank count, work is
// balanced, equal keys stay together, empty ranks work, and a second pass moves nothing.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <random>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "domain/decomposition.hpp"
#include "mpi_test_support.hpp"

using gcturb::ParticleStore;
using gcturb::Vec3;
namespace domain = gcturb::domain;

namespace {

using gcturb::testing::comm_rank;
using gcturb::testing::comm_size;

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

// A global particle set, identical on every rank: a dense clump (radius ~1) in a sparse
// uniform background (side 20), one particle in `gas_every` is gas, IDs unique and
// scrambled, every field filled so that the exchange of each one is checked.
// `copies` > 1 puts that many particles at each position (equal keys).
ParticleStore make_particles(std::size_t n, std::uint64_t seed, int copies = 1, int gas_every = 3) {
  std::mt19937_64 rng(seed);
  ParticleStore p;
  p.resize(n);
  Vec3 x{};
  for (std::size_t i = 0; i < n; ++i) {
    if (i % copies == 0) {
      if (uniform(rng) < 0.7) {
        const double r = std::pow(uniform(rng), 2.0), mu = 2 * uniform(rng) - 1, phi = 6.283185307179586 * uniform(rng);
        const double s = std::sqrt(1 - mu * mu);
        x = {r * s * std::cos(phi) + 3, r * s * std::sin(phi) - 2, r * mu + 1};
      } else {
        x = {20 * uniform(rng) - 10, 20 * uniform(rng) - 10, 20 * uniform(rng) - 10};
      }
    }
    p.position[i] = x;
    p.velocity[i] = {uniform(rng), uniform(rng), uniform(rng)};
    p.gravity_acceleration[i] = {uniform(rng), uniform(rng), uniform(rng)};
    p.mass[i] = 0.5 + uniform(rng);
    p.potential[i] = -uniform(rng);
    p.id[i] = (static_cast<std::uint64_t>(i) * 2654435761u) % 4294967296u + 7;  // a bijection of i
    p.type[i] = static_cast<std::uint8_t>(i % gas_every == 0 ? 0 : 1 + (i / gas_every) % 5);
    p.internal_energy[i] = uniform(rng);
    p.density[i] = uniform(rng);
    p.smoothing_length[i] = uniform(rng);
  }
  return p;
}

ParticleStore subset(const ParticleStore& all, const std::vector<std::size_t>& which) {
  ParticleStore part = all;
  part.permute(which);
  return part;
}

// This rank's share of `all` at input: a scrambled assignment, with `empty_rank` given none.
ParticleStore initial_share(const ParticleStore& all, MPI_Comm comm, int empty_rank = -1) {
  const int ranks = comm_size(comm), rank = comm_rank(comm);
  std::vector<std::size_t> mine;
  for (std::size_t i = 0; i < all.size(); ++i) {
    int owner = static_cast<int>((i * 7919 + 13) % 101) % ranks;
    if (owner == empty_rank) owner = (owner + 1) % ranks;
    if (owner == rank) mine.push_back(i);
  }
  return subset(all, mine);
}

// Every rank's particles, concatenated in rank order, on every rank.
ParticleStore gather(const ParticleStore& local, MPI_Comm comm) {
  const int ranks = comm_size(comm);
  const std::size_t bytes = local.bytes_per_particle();
  std::vector<char> mine;
  for (std::size_t i = 0; i < local.size(); ++i) local.pack(i, mine);
  const int my_count = static_cast<int>(mine.size());
  std::vector<int> counts(ranks), offsets(ranks, 0);
  MPI_Allgather(&my_count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 1; r < ranks; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  std::vector<char> all(static_cast<std::size_t>(offsets[ranks - 1] + counts[ranks - 1]));
  MPI_Allgatherv(mine.data(), my_count, MPI_BYTE, all.data(), counts.data(), offsets.data(), MPI_BYTE, comm);
  ParticleStore out;
  for (const char* p = all.data(); p < all.data() + all.size();) p = out.unpack_append(p);
  EXPECT_EQ(out.size() * bytes, all.size());
  return out;
}

ParticleStore sorted_by_id(const ParticleStore& p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  return subset(p, order);
}

// Byte-for-byte equality of every field.
bool same_particles(const ParticleStore& a, const ParticleStore& b) {
  if (a.size() != b.size()) return false;
  bool same = true;
  std::vector<const void*> fields_b;
  b.for_each_field([&](const auto& v) { fields_b.push_back(v.data()); });
  std::size_t f = 0;
  a.for_each_field([&](const auto& v) {
    same = same && (v.empty() || std::memcmp(v.data(), fields_b[f], v.size() * sizeof(v[0])) == 0);
    ++f;
  });
  return same;
}

// The checks every decomposition must pass, whatever the input. (Collectives first: an
// ASSERT that fails on one rank only must not skip a collective the others enter.)
void expect_consistent(const ParticleStore& local, const domain::Decomposition& d, MPI_Comm comm) {
  const int ranks = comm_size(comm), rank = comm_rank(comm);
  ASSERT_EQ(d.first_key.size(), static_cast<std::size_t>(ranks + 1));
  EXPECT_EQ(d.first_key.front(), 0u);
  EXPECT_EQ(d.first_key.back(), domain::kKeyEnd);
  for (int r = 0; r < ranks; ++r) EXPECT_LE(d.first_key[r], d.first_key[r + 1]) << "segments out of order";
  // Every rank has the same cut and box.
  std::vector<std::uint64_t> cut0 = d.first_key;
  MPI_Bcast(cut0.data(), ranks + 1, MPI_UINT64_T, 0, comm);
  EXPECT_EQ(cut0, d.first_key);
  double box0[6] = {d.box.lower.x, d.box.lower.y, d.box.lower.z, d.box.upper.x, d.box.upper.y, d.box.upper.z};
  double box[6];
  std::memcpy(box, box0, sizeof box);
  MPI_Bcast(box0, 6, MPI_DOUBLE, 0, comm);
  EXPECT_EQ(std::memcmp(box, box0, sizeof box), 0);

  ASSERT_EQ(d.key.size(), local.size());  // after the last collective of this helper
  const std::size_t n_gas = local.count_gas();
  for (std::size_t i = 0; i < local.size(); ++i) {
    EXPECT_EQ(d.key[i], domain::position_key(d.box, local.position[i]));
    EXPECT_GE(d.key[i], d.first_key[rank]) << "particle ID " << local.id[i] << " below this rank's segment";
    EXPECT_LT(d.key[i], d.first_key[rank + 1]) << "particle ID " << local.id[i] << " above this rank's segment";
    EXPECT_EQ(local.type[i] == gcturb::kGasType, i < n_gas) << "gas is not first";
    if (i > 0 && i != n_gas) {
      const bool ordered = d.key[i - 1] < d.key[i] || (d.key[i - 1] == d.key[i] && local.id[i - 1] < local.id[i]);
      EXPECT_TRUE(ordered) << "particles " << i - 1 << " and " << i << " not in (key, ID) order";
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(local.position[i][k], d.box.lower[k]);
      EXPECT_LT(local.position[i][k], d.box.upper[k]);
    }
  }
}

// IDs of gas / non-gas particles in global (key, ID) order, computed serially.
void reference_order(const ParticleStore& all, std::vector<std::uint64_t>& gas, std::vector<std::uint64_t>& other) {
  const domain::BoundingBox box = domain::global_bounding_box(all, MPI_COMM_SELF);
  std::vector<std::size_t> order(all.size());
  std::vector<std::uint64_t> key(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) key[i] = domain::position_key(box, all.position[i]);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return key[a] != key[b] ? key[a] < key[b] : all.id[a] < all.id[b];
  });
  gas.clear();
  other.clear();
  for (std::size_t i : order) (all.type[i] == gcturb::kGasType ? gas : other).push_back(all.id[i]);
}

}  // namespace

TEST(Decomposition, NoParticleLostDuplicatedOrChanged) {
  const ParticleStore all = make_particles(5000, 1);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD);
  const domain::Decomposition d = domain::decompose(local, {}, MPI_COMM_WORLD);
  expect_consistent(local, d, MPI_COMM_WORLD);
  EXPECT_TRUE(same_particles(sorted_by_id(gather(local, MPI_COMM_WORLD)), sorted_by_id(all)))
      << "the particles after the decomposition differ from those before";
}

// For each rank count k <= the ranks of this run, on a sub-communicator of k ranks: the
// concatenation over ranks of the gas particles, and of the others, is the global (key, ID)
// order, which does not depend on k.
TEST(Decomposition, GlobalOrderIsTheSameForEveryRankCount) {
  const ParticleStore all = make_particles(3001, 2);
  std::vector<std::uint64_t> gas_ref, other_ref;
  reference_order(all, gas_ref, other_ref);
  ASSERT_GT(gas_ref.size(), 500u);
  ASSERT_GT(other_ref.size(), 500u);
  const int world = comm_size(MPI_COMM_WORLD), me = comm_rank(MPI_COMM_WORLD);
  for (int k = 1; k <= world; ++k) {
    MPI_Comm sub;
    MPI_Comm_split(MPI_COMM_WORLD, me < k ? 0 : MPI_UNDEFINED, me, &sub);
    if (sub == MPI_COMM_NULL) continue;
    ParticleStore local = initial_share(all, sub);
    const domain::Decomposition d = domain::decompose(local, {}, sub);
    expect_consistent(local, d, sub);
    const ParticleStore together = gather(local, sub);
    std::vector<std::uint64_t> gas, other;
    for (std::size_t i = 0; i < together.size(); ++i)
      (together.type[i] == gcturb::kGasType ? gas : other).push_back(together.id[i]);
    EXPECT_EQ(gas, gas_ref) << "gas order differs on " << k << " ranks";
    EXPECT_EQ(other, other_ref) << "non-gas order differs on " << k << " ranks";
    MPI_Comm_free(&sub);
  }
}

TEST(Decomposition, EqualWorkGivesCountsWithinOne) {
  for (std::size_t n : {std::size_t{4000}, std::size_t{4003}, std::size_t{7}}) {
    const ParticleStore all = make_particles(n, 3);
    ParticleStore local = initial_share(all, MPI_COMM_WORLD);
    const domain::Decomposition d = domain::decompose(local, {}, MPI_COMM_WORLD);
    expect_consistent(local, d, MPI_COMM_WORLD);
    const double share = static_cast<double>(n) / comm_size(MPI_COMM_WORLD);
    EXPECT_LT(std::abs(static_cast<double>(local.size()) - share), 1.0)
        << "N = " << n << ": this rank holds " << local.size() << " particles, the share is " << share;
  }
}

TEST(Decomposition, UnevenWorkIsBalancedByWork) {
  const ParticleStore all = make_particles(6000, 4);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD);
  // Work grows towards the clump (as tree-walk cost does): 1 outside, up to 20 in the centre.
  auto work_of = [](const Vec3& x) {
    const double r = gcturb::norm(x - Vec3{3, -2, 1});
    return 1.0 + 19.0 / (1.0 + 10.0 * r * r);
  };
  std::vector<double> work(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) work[i] = work_of(local.position[i]);
  double total = 0, largest = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    total += work_of(all.position[i]);
    largest = std::max(largest, work_of(all.position[i]));
  }
  const domain::Decomposition d = domain::decompose(local, work, MPI_COMM_WORLD);
  expect_consistent(local, d, MPI_COMM_WORLD);
  double mine = 0;
  for (std::size_t i = 0; i < local.size(); ++i) mine += work_of(local.position[i]);
  const double share = total / comm_size(MPI_COMM_WORLD);
  EXPECT_LE(std::abs(mine - share), largest * (1 + 1e-6)) << "work " << mine << ", share " << share;
  EXPECT_TRUE(same_particles(sorted_by_id(gather(local, MPI_COMM_WORLD)), sorted_by_id(all)));
  if (comm_size(MPI_COMM_WORLD) > 1) {
    // The work cut is not the count cut: the rank holding the clump's core holds fewer.
    long long n = static_cast<long long>(local.size()), n_min, n_max;
    MPI_Allreduce(&n, &n_min, 1, MPI_LONG_LONG, MPI_MIN, MPI_COMM_WORLD);
    MPI_Allreduce(&n, &n_max, 1, MPI_LONG_LONG, MPI_MAX, MPI_COMM_WORLD);
    EXPECT_GT(n_max - n_min, 100);
  }
}

// The cut by its definition (decomposition.cpp, find_cut): boundary r is the smallest key k
// with (W(k) + W(k+1)) / 2 >= r W / ranks, W(k) the work of the keys below k. Brute force over
// the step points of W (each particle's key and the key after it), with integer work that
// the decomposition's quantisation keeps exact (work / 16 in units of 2^-32), some keys
// shared by three particles.
TEST(Decomposition, EachBoundaryIsTheSmallestKeyReachingItsShare) {
  for (const int copies : {1, 3}) {
    const ParticleStore all = make_particles(3000, 11, copies);
    ParticleStore local = initial_share(all, MPI_COMM_WORLD);
    auto work_of = [](std::uint64_t id) { return static_cast<double>(1 + id % 16); };
    std::vector<double> work(local.size());
    for (std::size_t i = 0; i < local.size(); ++i) work[i] = work_of(local.id[i]);
    const domain::Decomposition d = domain::decompose(local, work, MPI_COMM_WORLD);
    std::vector<std::pair<std::uint64_t, long long>> keyed(all.size());
    long long total = 0;
    for (std::size_t i = 0; i < all.size(); ++i) {
      keyed[i] = {domain::position_key(d.box, all.position[i]), static_cast<long long>(work_of(all.id[i]))};
      total += keyed[i].second;
    }
    std::sort(keyed.begin(), keyed.end());
    auto below = [&](std::uint64_t k) {  // W(k)
      long long w = 0;
      for (const auto& [key, wk] : keyed)
        if (key < k) w += wk;
      return w;
    };
    std::vector<std::uint64_t> steps{0};
    for (const auto& [key, wk] : keyed) {
      steps.push_back(key);
      steps.push_back(key + 1);
    }
    std::sort(steps.begin(), steps.end());
    steps.erase(std::unique(steps.begin(), steps.end()), steps.end());
    std::vector<long long> s(steps.size());  // W(k) + W(k+1) at each step point
    for (std::size_t t = 0; t < steps.size(); ++t) s[t] = below(steps[t]) + below(steps[t] + 1);
    const int ranks = comm_size(MPI_COMM_WORLD);
    ASSERT_EQ(d.first_key.size(), static_cast<std::size_t>(ranks + 1));
    for (int r = 1; r < ranks; ++r) {
      std::uint64_t want = domain::kKeyEnd;
      for (std::size_t t = 0; t < steps.size(); ++t)
        if (static_cast<long long>(ranks) * s[t] >= 2LL * r * total) {
          want = steps[t];
          break;
        }
      EXPECT_EQ(d.first_key[static_cast<std::size_t>(r)], want) << "boundary " << r << ", copies " << copies;
    }
  }
}

TEST(Decomposition, ParticlesWithEqualKeysStayTogether) {
  const int copies = 10;
  const ParticleStore all = make_particles(2000, 5, copies);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD);
  const domain::Decomposition d = domain::decompose(local, {}, MPI_COMM_WORLD);
  expect_consistent(local, d, MPI_COMM_WORLD);
  // Each key lies in exactly one segment; so all copies are on this rank or none is.
  std::vector<std::uint64_t> keys = d.key;
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys.size() % copies, 0u);
  for (std::size_t i = 0; i + copies <= keys.size(); i += copies) {
    EXPECT_EQ(keys[i], keys[i + copies - 1]) << "a group of equal keys was split";
  }
  const double share = 2000.0 / comm_size(MPI_COMM_WORLD);
  EXPECT_LE(std::abs(static_cast<double>(local.size()) - share), copies);
  EXPECT_TRUE(same_particles(sorted_by_id(gather(local, MPI_COMM_WORLD)), sorted_by_id(all)));
}

TEST(Decomposition, RankWithoutParticlesAtInput) {
  const ParticleStore all = make_particles(1000, 6);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD, /*empty_rank=*/0);
  if (comm_size(MPI_COMM_WORLD) > 1 && comm_rank(MPI_COMM_WORLD) == 0) {
    EXPECT_EQ(local.size(), 0u);  // not ASSERT: returning early would leave the others waiting
  }
  const domain::Decomposition d = domain::decompose(local, {}, MPI_COMM_WORLD);
  expect_consistent(local, d, MPI_COMM_WORLD);
  EXPECT_GT(local.size(), 0u);
  EXPECT_TRUE(same_particles(sorted_by_id(gather(local, MPI_COMM_WORLD)), sorted_by_id(all)));
}

TEST(Decomposition, NoParticlesAnywhereAndOneParticle) {
  ParticleStore none;
  const domain::Decomposition d = domain::decompose(none, {}, MPI_COMM_WORLD);
  expect_consistent(none, d, MPI_COMM_WORLD);
  EXPECT_EQ(none.size(), 0u);

  const ParticleStore one_particle = make_particles(1, 7);
  ParticleStore local = initial_share(one_particle, MPI_COMM_WORLD);
  const domain::Decomposition d1 = domain::decompose(local, {}, MPI_COMM_WORLD);
  expect_consistent(local, d1, MPI_COMM_WORLD);
  EXPECT_TRUE(same_particles(gather(local, MPI_COMM_WORLD), one_particle));
}

TEST(Decomposition, SecondDecompositionMovesNothing) {
  const ParticleStore all = make_particles(4000, 8);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD);
  std::vector<double> work(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) work[i] = 1 + (local.id[i] % 7);
  const domain::Decomposition first = domain::decompose(local, work, MPI_COMM_WORLD);
  const ParticleStore after_first = local;
  std::vector<double> work_again(local.size());
  for (std::size_t i = 0; i < local.size(); ++i) work_again[i] = 1 + (local.id[i] % 7);
  const domain::Decomposition second = domain::decompose(local, work_again, MPI_COMM_WORLD);
  EXPECT_TRUE(same_particles(local, after_first)) << "the second decomposition changed this rank's particles";
  EXPECT_EQ(second.first_key, first.first_key);
  EXPECT_EQ(second.key, first.key);
}

TEST(Decomposition, ExchangeAfterDriftKeepsTheCut) {
  const ParticleStore all = make_particles(3000, 9);
  ParticleStore local = initial_share(all, MPI_COMM_WORLD);
  domain::Decomposition d = domain::decompose(local, {}, MPI_COMM_WORLD);
  const std::vector<std::uint64_t> cut = d.first_key;
  // Drift: everything moves by a small amount, a few particles leave the box.
  for (std::size_t i = 0; i < local.size(); ++i) local.position[i] += 0.05 * local.velocity[i];
  if (local.size() > 0) local.position[0] = {100, 100, 100};
  ParticleStore drifted = gather(local, MPI_COMM_WORLD);
  domain::exchange(local, d, MPI_COMM_WORLD);
  EXPECT_EQ(d.first_key, cut);
  const int rank = comm_rank(MPI_COMM_WORLD);
  EXPECT_EQ(d.key.size(), local.size());
  for (std::size_t i = 0; i < std::min(local.size(), d.key.size()); ++i) {
    EXPECT_EQ(d.key[i], domain::position_key(d.box, local.position[i]));
    EXPECT_EQ(domain::owner_of_key(d, d.key[i]), rank);
  }
  EXPECT_TRUE(same_particles(sorted_by_id(gather(local, MPI_COMM_WORLD)), sorted_by_id(drifted)));
}

TEST(Decomposition, BadInputIsRefusedOnEveryRank) {
  const ParticleStore all = make_particles(500, 10);
  {
    ParticleStore local = initial_share(all, MPI_COMM_WORLD);
    std::vector<double> work(local.size(), 1.0);
    if (comm_rank(MPI_COMM_WORLD) == comm_size(MPI_COMM_WORLD) - 1) work.push_back(1.0);
    EXPECT_THROW(domain::decompose(local, work, MPI_COMM_WORLD), gcturb::Error);
  }
  {
    ParticleStore local = initial_share(all, MPI_COMM_WORLD);
    std::vector<double> work(local.size(), 1.0);
    if (comm_rank(MPI_COMM_WORLD) == 0 && !work.empty()) work[0] = -1;
    EXPECT_THROW(domain::decompose(local, work, MPI_COMM_WORLD), gcturb::Error);
  }
  {
    ParticleStore local = initial_share(all, MPI_COMM_WORLD);
    if (comm_rank(MPI_COMM_WORLD) == 0 && local.size() > 0) local.position[0].y = std::nan("");
    try {
      domain::decompose(local, {}, MPI_COMM_WORLD);
      ADD_FAILURE() << "a NaN position was accepted";
    } catch (const gcturb::Error& e) {
      EXPECT_NE(std::string(e.what()).find("particle ID"), std::string::npos) << e.what();
    }
  }
}
