// The cube library file (HDF5): one float32 dataset /Velocity of shape
// (N_lib, n, n, n, 3) in the layout of cube_library.hpp, and the generation parameters as
// attributes of the root group, so a file says how it was made:
//   cube_count, points_per_side (int), spectral_index, k_min, k_max, solenoidal_weight
//   (double), seed (uint64), amplitudes ("fixed" | "rayleigh"), format_version (int, 1), and
//   the descriptive strings spectrum, normalisation, layout, generator.
// 10 x 128^3 x 3 float32 is 252 MB. A file is written under a temporary name and renamed
// when complete (docs/formats.md, "Temporary names"), so a crash never leaves a truncated library.
#pragma once

#include <string>

#include "turbulence/cube_library.hpp"

namespace gcturb::turbulence {

void write_cube_library(const std::string& path, const CubeLibraryParams& p, const float* values);
inline void write_cube_library(const std::string& path, const CubeLibrary& lib) {
  write_cube_library(path, lib.params, lib.values.data());
}

// The generation parameters stored in a library file; throws gcturb::Error naming the file
// and what is missing or malformed.
CubeLibraryParams read_cube_library_params(const std::string& path);

// The values into dst[0 .. p.float_count()), where p = read_cube_library_params(path).
void read_cube_library_values(const std::string& path, const CubeLibraryParams& p, float* dst);

CubeLibrary read_cube_library(const std::string& path);

}  // namespace gcturb::turbulence
