// The library of turbulent velocity cubes (thesis §2.3): N_lib independent realisations of a
// random 3-component velocity field on n^3 points with a power-law spectrum, each normalised
// so that the sum over its points of 1/2 |v|^2 is 1 (the kick amplitude A absorbs the scale,
// thesis eq. 2.11).
//
// Conventions (turbulence/README.md; state them wherever a user sees a cube):
// - Spectrum: the shell-integrated power E(k) = sum over modes with |k| in a shell of
//   |v(k)|^2 goes as k^n_s, i.e. each Fourier mode carries |v(k)|^2 ~ k^(n_s - 2). This is the
//   thesis generator's convention (amplitude sqrt(k^n / 4 pi k^2)): its "P(k) ~ k^-4" is
//   shell-integrated. k is in units of the cube's fundamental mode 2 pi / L_cube.
// - Modes: every lattice mode with k_min <= |k| <= k_max whose components all lie in
//   [-(n/2 - 1), n/2 - 1]. The Nyquist planes |k_i| = n/2 are left empty because a real field
//   cannot carry an arbitrary phase there. So the grid's largest |k| is sqrt(3) (n/2 - 1)
//   (109.7 for n = 128); the thesis default k_max = 128 therefore means "every mode up to the
//   corners of the grid's k-cube", and k_max is allowed to exceed the grid's limit.
// - Amplitudes: `fixed` (the thesis generator: |v(k)| exactly on the power law, random phase)
//   or `rayleigh` (a Gaussian random field: |v(k)| Rayleigh-distributed with the power law as
//   its mean square, random phase, as in Mac Low 1999 and TurbGen). Default fixed.
// - Each velocity component is drawn independently (the thesis's fields are neither
//   solenoidal nor compressive); optionally a Helmholtz projection with weight zeta
//   (Federrath et al. 2010 eq. 6: P_ij = zeta P_perp + (1 - zeta) P_par) sets the mix:
//   zeta = 1 purely solenoidal, 0 purely compressive; negative: no projection (default).
// - Real fields: v(-k) = conj v(k) exactly, so the inverse FFT is real; the k = 0 mode is
//   empty, so every cube has zero mean velocity.
// - Deterministic: a cube is a pure function of (parameters, cube index), drawn from the
//   counter-based stream (philox.hpp) keyed by the seed, whatever rank or thread computes it.
// - Layout: point-major, value ((ix * n + iy) * n + iz) * 3 + component; point (ix, iy, iz)
//   sits at the fractional position (ix, iy, iz) / n of the cube; the field is periodic over
//   the cube (cube_tiling.hpp interpolates with that periodic wrap).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gcturb::turbulence {

enum class ModeAmplitudes { Fixed, Rayleigh };

const char* to_string(ModeAmplitudes a);
ModeAmplitudes mode_amplitudes_from_string(const std::string& s);  // throws Error

struct CubeLibraryParams {
  int cube_count = 10;           // N_lib
  int points_per_side = 128;     // n (even)
  double spectral_index = -4.0;  // n_s of the shell-integrated E(k)
  double k_min = 2.0;            // in units of the cube's fundamental mode
  double k_max = 128.0;
  std::uint64_t seed = 1;
  ModeAmplitudes amplitudes = ModeAmplitudes::Fixed;
  double solenoidal_weight = -1.0;  // zeta in [0, 1]; negative: no Helmholtz projection

  // Throws gcturb::Error naming the bad field.
  void check() const;
  bool projected() const { return solenoidal_weight >= 0; }
  std::size_t floats_per_cube() const {
    const auto n = static_cast<std::size_t>(points_per_side);
    return n * n * n * 3;
  }
  std::size_t float_count() const { return floats_per_cube() * static_cast<std::size_t>(cube_count); }
  friend bool operator==(const CubeLibraryParams&, const CubeLibraryParams&) = default;
};

// One cube in double precision, normalised to sum_points 1/2 |v|^2 = 1 to round-off.
std::vector<double> generate_cube(const CubeLibraryParams& p, int cube_index);

// The library in float32 (the storage precision; the normalisation then holds to float
// rounding, ~1e-7 at worst, which does not matter: the amplitude solve absorbs any scale)
// into dst[0 .. p.float_count()): the cubes first, first + stride, ... (all by default), so
// several processes can fill one shared library. `threads` > 1 generates cubes
// concurrently. The bits depend on none of first, stride or threads. A 128^3 cube needs
// about 60 MB of working memory per thread.
void generate_cube_library_into(const CubeLibraryParams& p, float* dst, int threads = 1, int first = 0,
                                int stride = 1);

// A read-only view of a library held elsewhere (an owning CubeLibrary or the node-shared
// window of shared_cube_library.hpp).
struct CubeLibraryView {
  const float* data = nullptr;
  int points_per_side = 0;
  int cube_count = 0;

  std::size_t floats_per_cube() const {
    const auto n = static_cast<std::size_t>(points_per_side);
    return n * n * n * 3;
  }
  const float* cube(int member) const { return data + floats_per_cube() * static_cast<std::size_t>(member); }
};

// An owning library, for tests, the gcturb-cubes tool and single-process use.
struct CubeLibrary {
  CubeLibraryParams params;
  std::vector<float> values;

  CubeLibraryView view() const { return {values.data(), params.points_per_side, params.cube_count}; }
};

CubeLibrary generate_cube_library(const CubeLibraryParams& p, int threads = 1);

}  // namespace gcturb::turbulence
