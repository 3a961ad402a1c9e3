// One copy of the cube library per node in an MPI-3 shared-memory window.
#include "turbulence/shared_cube_library.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>

#include "core/error.hpp"
#include "core/memory_budget.hpp"
#include "turbulence/cube_library_file.hpp"

namespace gcturb::turbulence {

namespace {

// Rank 0 ran `work`; every rank learns whether it threw, and throws the same message, so an
// unreadable file stops all ranks instead of leaving them waiting in the next collective.
template <class Work>
void on_rank0_then_agree(MPI_Comm comm, int rank, Work&& work) {
  std::string message;
  int failed = 0;
  if (rank == 0) {
    try {
      work();
    } catch (const std::exception& e) {
      message = e.what();
      failed = 1;
    }
  }
  MPI_Bcast(&failed, 1, MPI_INT, 0, comm);
  if (!failed) return;
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, comm);
  message.resize(static_cast<std::size_t>(length));
  MPI_Bcast(message.data(), length, MPI_CHAR, 0, comm);
  throw Error(message);
}

}  // namespace

SharedCubeLibrary::SharedCubeLibrary(MPI_Comm comm, const std::string& file) { build(comm, &file, nullptr, 1); }

SharedCubeLibrary::SharedCubeLibrary(MPI_Comm comm, const CubeLibraryParams& generate, int threads) {
  build(comm, nullptr, &generate, threads);
}

void SharedCubeLibrary::build(MPI_Comm comm, const std::string* file, const CubeLibraryParams* generate,
                              int threads) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);

  // The parameters, decided on rank 0 and sent to all (a trivially copyable struct).
  static_assert(std::is_trivially_copyable_v<CubeLibraryParams>);
  on_rank0_then_agree(comm, rank, [&] {
    if (file) {
      params_ = read_cube_library_params(*file);
    } else {
      params_ = *generate;
      params_.check();
    }
    // One copy per node, in the memory of its first rank: refused here, naming the keys,
    // rather than by MPI_Win_allocate_shared below.
    require_memory(static_cast<double>(params_.float_count()) * sizeof(float),
                   file ? "the cube library " + *file : std::string("the cube library (TurbLibraryPoints, TurbLibraryCubes)"),
                   std::to_string(params_.cube_count) + " cubes of " + std::to_string(params_.points_per_side) +
                       "^3 points x 3 velocity components x 4 bytes");
  });
  MPI_Bcast(&params_, sizeof(params_), MPI_BYTE, 0, comm);

  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node_);
  int node_rank = 0;
  MPI_Comm_rank(node_, &node_rank);
  MPI_Comm_size(node_, &node_size_);
  MPI_Comm leaders = MPI_COMM_NULL;  // the first rank of every node
  MPI_Comm_split(comm, node_rank == 0 ? 0 : MPI_UNDEFINED, rank, &leaders);

  const std::size_t count = params_.float_count();
  const MPI_Aint bytes = node_rank == 0 ? static_cast<MPI_Aint>(count * sizeof(float)) : 0;
  float* base = nullptr;
  MPI_Win_allocate_shared(bytes, sizeof(float), MPI_INFO_NULL, node_, &base, &window_);
  MPI_Aint size = 0;
  int disp_unit = 0;
  float* shared = nullptr;
  MPI_Win_shared_query(window_, 0, &size, &disp_unit, &shared);
  data_ = shared;

  MPI_Win_lock_all(MPI_MODE_NOCHECK, window_);
  try {
    if (file) {
      on_rank0_then_agree(comm, rank, [&] { read_cube_library_values(*file, params_, shared); });
    } else {
      // Every node generates its own copy, its ranks sharing the cubes (up to one cube per
      // rank): deterministic, so all nodes hold the same bits, and nothing is broadcast.
      const int generators = std::min(node_size_, params_.cube_count);
      std::string message;
      int failed = 0;
      if (node_rank < generators) {
        try {
          generate_cube_library_into(params_, shared, threads, node_rank, generators);
        } catch (const std::exception& e) {
          message = e.what();
          failed = 1;
        }
      }
      int any = 0;
      MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, comm);
      if (any) throw Error(failed ? message : "cube library generation failed on another rank");
    }
  } catch (...) {  // every rank is here: release what the collective calls made, then stop
    MPI_Win_unlock_all(window_);
    MPI_Win_free(&window_);
    MPI_Comm_free(&node_);
    if (leaders != MPI_COMM_NULL) MPI_Comm_free(&leaders);
    throw;
  }
  if (file && leaders != MPI_COMM_NULL) {
    // Rank 0 is the first rank of its node (split_type keys by rank), so it is leader 0.
    constexpr std::size_t chunk = std::size_t{1} << 26;  // floats per broadcast, under INT_MAX
    for (std::size_t first = 0; first < count; first += chunk) {
      const int n = static_cast<int>(std::min(chunk, count - first));
      MPI_Bcast(shared + first, n, MPI_FLOAT, 0, leaders);
    }
  }
  if (leaders != MPI_COMM_NULL) MPI_Comm_free(&leaders);
  // Make the writers' stores visible to the node's other ranks (MPI-3 unified model).
  MPI_Win_sync(window_);
  MPI_Barrier(node_);
  MPI_Win_sync(window_);
  MPI_Win_unlock_all(window_);

  // Read one value per page now, on every rank: the first read of each page of the shared
  // window is slow (measured here: 4.6 us per page with no page fault counted, 0.28 s for
  // 252 MB), and would otherwise land in the first few injections (185, 74, 31, 15 ms at
  // 20k particles instead of 2 ms).
  volatile float sink = 0;
  const std::size_t step = 4096 / sizeof(float);
  for (std::size_t i = 0; i < count; i += step) sink = sink + data_[i];
}

SharedCubeLibrary::~SharedCubeLibrary() {
  if (window_ != MPI_WIN_NULL) MPI_Win_free(&window_);
  if (node_ != MPI_COMM_NULL) MPI_Comm_free(&node_);
}

}  // namespace gcturb::turbulence
