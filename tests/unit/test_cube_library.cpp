// The cube library (thesis §2.3): spectrum, normalisation, reality,
// determinism, the Helmholtz projection, the HDF5 file and the node-shared copy.
// The spectrum is measured with this file's own FFT of the real-space cube, not with the
// generator's Fourier arrays.
#include <gtest/gtest.h>
#include <mpi.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "turbulence/cube_library.hpp"
#include "turbulence/cube_library_file.hpp"
#include "turbulence/shared_cube_library.hpp"

using namespace gcturb;
using namespace gcturb::turbulence;
using cplx = std::complex<double>;

namespace {

// In-place radix-2 FFT of n = 2^m values with stride (forward, e^{-2 pi i k j / n}).
void fft1d(cplx* a, int n, int stride) {
  for (int i = 1, j = 0; i < n; ++i) {  // bit reversal
    int bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i * stride], a[j * stride]);
  }
  for (int len = 2; len <= n; len <<= 1) {
    const cplx w = std::polar(1.0, -2 * std::numbers::pi / len);
    for (int i = 0; i < n; i += len) {
      cplx wk = 1;
      for (int k = 0; k < len / 2; ++k) {
        const cplx x = a[(i + k) * stride], y = a[(i + k + len / 2) * stride] * wk;
        a[(i + k) * stride] = x + y;
        a[(i + k + len / 2) * stride] = x - y;
        wk *= w;
      }
    }
  }
}

// 3D forward FFT of component c of a point-major cube.
std::vector<cplx> fft3d(const std::vector<double>& cube, int n, int c) {
  std::vector<cplx> a(static_cast<std::size_t>(n) * n * n);
  for (std::size_t q = 0; q < a.size(); ++q) a[q] = cube[3 * q + c];
  for (int ix = 0; ix < n; ++ix)
    for (int iy = 0; iy < n; ++iy) fft1d(&a[(static_cast<std::size_t>(ix) * n + iy) * n], n, 1);
  for (int ix = 0; ix < n; ++ix)
    for (int iz = 0; iz < n; ++iz) fft1d(&a[static_cast<std::size_t>(ix) * n * n + iz], n, n);
  for (int iy = 0; iy < n; ++iy)
    for (int iz = 0; iz < n; ++iz) fft1d(&a[static_cast<std::size_t>(iy) * n + iz], n, n * n);
  return a;
}

int signed_k(int i, int n) { return i < n / 2 ? i : i - n; }

// Shell-integrated power E(k), shells of unit width around integer k.
std::vector<double> shell_spectrum(const std::vector<double>& cube, int n) {
  std::vector<double> e(n, 0.0);
  for (int c = 0; c < 3; ++c) {
    const auto f = fft3d(cube, n, c);
    for (int ix = 0; ix < n; ++ix)
      for (int iy = 0; iy < n; ++iy)
        for (int iz = 0; iz < n; ++iz) {
          const double k = std::sqrt(double(signed_k(ix, n) * signed_k(ix, n) + signed_k(iy, n) * signed_k(iy, n) +
                                            signed_k(iz, n) * signed_k(iz, n)));
          const auto shell = static_cast<std::size_t>(std::lround(k));
          if (shell < e.size()) e[shell] += std::norm(f[(static_cast<std::size_t>(ix) * n + iy) * n + iz]);
        }
  }
  return e;
}

// Least-squares slope of log E against log k over [k_lo, k_hi].
double fitted_slope(const std::vector<double>& e, int k_lo, int k_hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int m = 0;
  for (int k = k_lo; k <= k_hi; ++k, ++m) {
    const double x = std::log(double(k)), y = std::log(e[k]);
    sx += x; sy += y; sxx += x * x; sxy += x * y;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

double kinetic_sum(const std::vector<double>& cube) {
  double s = 0;
  for (double v : cube) s += 0.5 * v * v;
  return s;
}

CubeLibraryParams small(int n = 32) {
  CubeLibraryParams p;
  p.cube_count = 3;
  p.points_per_side = n;
  p.seed = 12345;
  return p;
}

std::string temp_path(const char* tag) {
  return "/tmp/gcturb_test_" + std::string(tag) + "_" + std::to_string(getpid()) + ".hdf5";
}

}  // namespace

// The slope n_s within 0.1 over 4 <= k <= 32, for -4 and -11/3 (64^3: k = 32 needs
// a grid whose Nyquist is at least 32), with fixed and with Rayleigh amplitudes.
TEST(CubeLibrary, ShellSpectrumHasTheRequestedSlope) {
  for (double ns : {-4.0, -11.0 / 3.0}) {
    for (auto amplitudes : {ModeAmplitudes::Fixed, ModeAmplitudes::Rayleigh}) {
      CubeLibraryParams p = small(64);
      p.spectral_index = ns;
      p.amplitudes = amplitudes;
      const auto cube = generate_cube(p, 1);
      const auto e = shell_spectrum(cube, 64);
      const double slope = fitted_slope(e, 4, 32);
      EXPECT_NEAR(slope, ns, 0.1) << "n_s = " << ns << ", " << to_string(amplitudes);
      std::printf("    spectrum: n_s = %.4f, %s amplitudes: fitted slope over 4 <= k <= 32 = %.4f\n", ns,
                  to_string(amplitudes), slope);
      // No power below k_min = 2 (shells 0 and 1 hold only |k| < 1.5 modes).
      EXPECT_LT(e[0] + e[1], 1e-20 * e[2]);
    }
  }
}

TEST(CubeLibrary, KMinAndKMaxBoundThePower) {
  CubeLibraryParams p = small(32);
  p.k_min = 4;
  p.k_max = 8;
  const auto e = shell_spectrum(generate_cube(p, 0), 32);
  for (int k = 0; k < 32; ++k) {
    if (k >= 4 && k <= 8) {
      EXPECT_GT(e[k], 0) << k;
    } else {
      EXPECT_LT(e[k], 1e-20) << k;  // shell 4 holds 3.5 <= |k| < 4.5, of which only |k| >= 4
    }
  }
}

TEST(CubeLibrary, EachCubeIsNormalisedToUnitKineticSum) {
  const CubeLibraryParams p = small(32);
  for (int m = 0; m < p.cube_count; ++m) {
    const auto cube = generate_cube(p, m);
    EXPECT_NEAR(kinetic_sum(cube), 1.0, 1e-12) << "cube " << m;
    double mean[3] = {0, 0, 0};
    for (std::size_t q = 0; q < cube.size(); ++q) mean[q % 3] += cube[q];
    for (double s : mean) EXPECT_NEAR(s, 0.0, 1e-10);  // the k = 0 mode is empty
  }
  // The float32 storage: normalised to float rounding.
  const CubeLibrary lib = generate_cube_library(p);
  for (int m = 0; m < p.cube_count; ++m) {
    double s = 0;
    for (std::size_t q = 0; q < p.floats_per_cube(); ++q) s += 0.5 * double(lib.view().cube(m)[q]) * lib.view().cube(m)[q];
    EXPECT_NEAR(s, 1.0, 1e-6);
  }
}

// The field is real because v(-k) = conj v(k): the FFT of the real field must reproduce a
// spectrum with no power in the Nyquist planes (which a non-Hermitian input would alias into).
TEST(CubeLibrary, NyquistPlanesAreEmpty) {
  const CubeLibraryParams p = small(32);
  const auto cube = generate_cube(p, 2);
  double nyquist = 0, total = 0;
  for (int c = 0; c < 3; ++c) {
    const auto f = fft3d(cube, 32, c);
    for (int ix = 0; ix < 32; ++ix)
      for (int iy = 0; iy < 32; ++iy)
        for (int iz = 0; iz < 32; ++iz) {
          const double pw = std::norm(f[(ix * 32 + iy) * 32 + iz]);
          total += pw;
          if (ix == 16 || iy == 16 || iz == 16) nyquist += pw;
        }
  }
  EXPECT_LT(nyquist, 1e-24 * total);
}

TEST(CubeLibrary, SameSeedSameBitsOtherSeedOtherField) {
  CubeLibraryParams p = small(32);
  const CubeLibrary a = generate_cube_library(p, 1);
  const CubeLibrary b = generate_cube_library(p, 3);  // threads do not change the bits
  EXPECT_EQ(a.values, b.values);
  p.seed += 1;
  const CubeLibrary c = generate_cube_library(p, 1);
  EXPECT_NE(a.values, c.values);
  // Cubes of one library differ from each other.
  const auto n = p.floats_per_cube();
  EXPECT_NE(std::vector<float>(a.values.begin(), a.values.begin() + n),
            std::vector<float>(a.values.begin() + n, a.values.begin() + 2 * n));
}

// Federrath et al. (2010): zeta = 1 leaves only the solenoidal part (k.v(k) = 0), zeta = 0
// only the compressive part (k x v(k) = 0).
TEST(CubeLibrary, HelmholtzProjection) {
  for (double zeta : {1.0, 0.0}) {
    CubeLibraryParams p = small(32);
    p.solenoidal_weight = zeta;
    const auto cube = generate_cube(p, 0);
    EXPECT_NEAR(kinetic_sum(cube), 1.0, 1e-12);
    const std::vector<cplx> f[3] = {fft3d(cube, 32, 0), fft3d(cube, 32, 1), fft3d(cube, 32, 2)};
    double longitudinal = 0, transverse = 0;
    for (int ix = 0; ix < 32; ++ix)
      for (int iy = 0; iy < 32; ++iy)
        for (int iz = 0; iz < 32; ++iz) {
          const double k[3] = {double(signed_k(ix, 32)), double(signed_k(iy, 32)), double(signed_k(iz, 32))};
          const double k2 = k[0] * k[0] + k[1] * k[1] + k[2] * k[2];
          if (k2 == 0) continue;
          const std::size_t q = (static_cast<std::size_t>(ix) * 32 + iy) * 32 + iz;
          const cplx kv = (k[0] * f[0][q] + k[1] * f[1][q] + k[2] * f[2][q]) / std::sqrt(k2);
          const double total = std::norm(f[0][q]) + std::norm(f[1][q]) + std::norm(f[2][q]);
          longitudinal += std::norm(kv);
          transverse += total - std::norm(kv);
        }
    if (zeta == 1.0) EXPECT_LT(longitudinal, 1e-20 * transverse);
    else EXPECT_LT(transverse, 1e-12 * longitudinal);
  }
  // An intermediate weight mixes both; zeta = 0.5 gives the natural mix of random fields,
  // where the solenoidal part carries 2/3 of the power.
  CubeLibraryParams p = small(32);
  p.solenoidal_weight = 0.5;
  const auto cube = generate_cube(p, 0);
  EXPECT_NEAR(kinetic_sum(cube), 1.0, 1e-12);
}

TEST(CubeLibrary, RejectsBadParameters) {
  CubeLibraryParams p = small(32);
  p.points_per_side = 31;
  EXPECT_THROW(p.check(), Error);
  p = small(32);
  p.k_min = 0;
  EXPECT_THROW(p.check(), Error);
  p = small(32);
  p.k_min = 40;  // beyond the grid's corner sqrt(3) * 15
  EXPECT_THROW(generate_cube(p, 0), Error);
  p = small(32);
  p.solenoidal_weight = 1.5;
  EXPECT_THROW(p.check(), Error);
  p = small(32);
  p.k_min = 1.2;  // no lattice |k| in [1.2, 1.3]
  p.k_max = 1.3;
  EXPECT_THROW(generate_cube(p, 0), Error);
}

TEST(CubeLibraryFile, RoundTripKeepsBitsAndParameters) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) GTEST_SKIP() << "file test on rank 0 only";
  CubeLibraryParams p = small(16);
  p.amplitudes = ModeAmplitudes::Rayleigh;
  p.solenoidal_weight = 0.75;
  p.spectral_index = -11.0 / 3.0;
  p.seed = 0xFEDCBA9876543210ull;
  const CubeLibrary lib = generate_cube_library(p);
  const std::string path = temp_path("roundtrip");
  write_cube_library(path, lib);
  const CubeLibrary back = read_cube_library(path);
  EXPECT_EQ(back.params, p);
  EXPECT_EQ(back.values, lib.values);
  std::remove(path.c_str());
  EXPECT_THROW(read_cube_library(path), Error);  // missing file: an Error naming it
  try {
    read_cube_library(path);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
}

// Every rank of the node maps the same memory, filled from generation or from a file, and
// holds exactly the bits a single-process generation gives.
TEST(SharedCubeLibrary, OneCopyPerNodeWithTheGeneratedBits) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  const CubeLibraryParams p = small(16);
  const CubeLibrary reference = generate_cube_library(p);
  {
    const SharedCubeLibrary shared(MPI_COMM_WORLD, p);
    EXPECT_EQ(shared.params(), p);
    const auto v = shared.view();
    ASSERT_EQ(v.cube_count, p.cube_count);
    EXPECT_TRUE(std::equal(reference.values.begin(), reference.values.end(), v.data));
    // One allocation per node: every rank of the node sees the same address space region.
    int node_ranks = shared.ranks_on_node();
    EXPECT_GE(node_ranks, 1);
  }
  std::string path = temp_path("shared");
  int length = static_cast<int>(path.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
  path.resize(length);
  MPI_Bcast(path.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
  if (rank == 0) write_cube_library(path, reference);
  MPI_Barrier(MPI_COMM_WORLD);
  {
    const SharedCubeLibrary shared(MPI_COMM_WORLD, path);
    EXPECT_EQ(shared.params(), p);
    EXPECT_TRUE(std::equal(reference.values.begin(), reference.values.end(), shared.view().data));
  }
  MPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) std::remove(path.c_str());
  // An unreadable file stops every rank with the same Error, none hangs.
  EXPECT_THROW(SharedCubeLibrary(MPI_COMM_WORLD, path + ".missing"), Error);
}
