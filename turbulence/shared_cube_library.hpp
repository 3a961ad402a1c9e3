// The cube library held once per node (turbulence/README.md, "Memory"): 10 cubes of 128^3 x 3
// floats are 252 MB, and a 64-rank node would otherwise hold 16 GB of copies (the thesis code
// held 515 MB per rank). The first rank of each node allocates an MPI-3 shared-memory window
// (MPI_Comm_split_type SHARED + MPI_Win_allocate_shared); the others map it. From a file: rank
// 0 of the communicator reads it into its node's window and the values are broadcast to the
// first rank of every other node, so one rank touches the file system and nodes need not share
// one. Generated: every node fills its own window, its ranks generating one cube each in turn
// (the generation is deterministic, so every node holds the same bits).
//
// Construction and destruction are collective over the communicator; destroy the object
// before MPI_Finalize. The values are read-only once constructed.
#pragma once

#include <mpi.h>

#include <string>

#include "turbulence/cube_library.hpp"

namespace gcturb::turbulence {

class SharedCubeLibrary {
 public:
  // Read from an HDF5 library file (cube_library_file.hpp).
  SharedCubeLibrary(MPI_Comm comm, const std::string& file);
  // Generate at start-up with the same code as gcturb-cubes (`threads` threads per
  // generating rank).
  SharedCubeLibrary(MPI_Comm comm, const CubeLibraryParams& generate, int threads = 1);
  ~SharedCubeLibrary();
  SharedCubeLibrary(const SharedCubeLibrary&) = delete;
  SharedCubeLibrary& operator=(const SharedCubeLibrary&) = delete;

  CubeLibraryView view() const { return {data_, params_.points_per_side, params_.cube_count}; }
  const CubeLibraryParams& params() const { return params_; }
  // Ranks sharing this node's copy.
  int ranks_on_node() const { return node_size_; }

 private:
  void build(MPI_Comm comm, const std::string* file, const CubeLibraryParams* generate, int threads);

  CubeLibraryParams params_;
  MPI_Comm node_ = MPI_COMM_NULL;
  MPI_Win window_ = MPI_WIN_NULL;
  const float* data_ = nullptr;
  int node_size_ = 0;
};

}  // namespace gcturb::turbulence
