// Test helpers for MPI unit tests: this rank and the rank count (of a communicator), a temporary directory that
// every rank sees (made by rank 0, removed at the end of the test), point masses as a
// particle store, a store sorted by ID, and every rank's particles gathered on every rank.
#pragma once

#include <mpi.h>
#include <stdlib.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace gcturb::testing {

inline int comm_rank(MPI_Comm comm = MPI_COMM_WORLD) {
  int r = 0;
  MPI_Comm_rank(comm, &r);
  return r;
}
inline int comm_size(MPI_Comm comm = MPI_COMM_WORLD) {
  int s = 1;
  MPI_Comm_size(comm, &s);
  return s;
}

class SharedTempDir {
 public:
  explicit SharedTempDir(const std::string& prefix = "gcturb_test") {
    std::string name;
    if (comm_rank() == 0) {
      std::string templ = (std::filesystem::temp_directory_path() / (prefix + "_XXXXXX")).string();
      name = mkdtemp(templ.data());
    }
    int n = static_cast<int>(name.size());
    MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD);
    name.resize(static_cast<std::size_t>(n));
    MPI_Bcast(name.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD);
    path_ = name;
  }
  ~SharedTempDir() {
    MPI_Barrier(MPI_COMM_WORLD);
    if (comm_rank() == 0) std::filesystem::remove_all(path_);
  }
  SharedTempDir(const SharedTempDir&) = delete;
  SharedTempDir& operator=(const SharedTempDir&) = delete;

  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  std::filesystem::path path_;
};

// Point masses (type 1, IDs 1..N) at `x` with masses `m`.
inline ParticleStore point_masses(const std::vector<Vec3>& x, const std::vector<double>& m) {
  ParticleStore p;
  p.resize(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    p.position[i] = x[i];
    p.mass[i] = m[i];
    p.id[i] = i + 1;
    p.type[i] = 1;
  }
  return p;
}

inline ParticleStore sorted_by_id(ParticleStore p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  p.permute(order);
  return p;
}

// Every particle of every rank, on every rank, sorted by ID. Collective.
inline ParticleStore gather_sorted(const ParticleStore& local) {
  std::vector<char> mine;
  for (std::size_t i = 0; i < local.size(); ++i) local.pack(i, mine);
  int n = static_cast<int>(mine.size());
  std::vector<int> counts(static_cast<std::size_t>(comm_size())), displs(counts.size());
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::exclusive_scan(counts.begin(), counts.end(), displs.begin(), 0);
  std::vector<char> all(static_cast<std::size_t>(displs.back() + counts.back()));
  MPI_Allgatherv(mine.data(), n, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, MPI_COMM_WORLD);
  ParticleStore out;
  for (const char* p = all.data(); p < all.data() + all.size();) p = out.unpack_append(p);
  return sorted_by_id(std::move(out));
}

}  // namespace gcturb::testing
