// Generation of the cube library with FFTW (conventions in cube_library.hpp).
#include "turbulence/cube_library.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <exception>
#include <memory>
#include <numbers>
#include <string>

#include "core/error.hpp"
#include "turbulence/philox.hpp"

namespace gcturb::turbulence {

const char* to_string(ModeAmplitudes a) { return a == ModeAmplitudes::Fixed ? "fixed" : "rayleigh"; }

ModeAmplitudes mode_amplitudes_from_string(const std::string& s) {
  if (s == "fixed") return ModeAmplitudes::Fixed;
  if (s == "rayleigh") return ModeAmplitudes::Rayleigh;
  throw Error("cube library: mode amplitudes '" + s + "': expected 'fixed' or 'rayleigh'");
}

void CubeLibraryParams::check() const {
  auto fail = [](const std::string& what) { throw Error("cube library: " + what); };
  if (cube_count < 1) fail("cube count " + std::to_string(cube_count) + ": must be at least 1");
  if (points_per_side < 4 || points_per_side % 2 != 0 || points_per_side > 4096)
    fail("points per side " + std::to_string(points_per_side) + ": must be even, in [4, 4096]");
  if (!std::isfinite(spectral_index)) fail("spectral index must be finite");
  if (!(k_min > 0) || !std::isfinite(k_min))
    fail("k_min " + std::to_string(k_min) + ": must be positive (the k = 0 mode is a bulk motion)");
  if (!(k_max >= k_min) || !std::isfinite(k_max))
    fail("k_max " + std::to_string(k_max) + ": must be finite and at least k_min");
  const double half = points_per_side / 2 - 1;  // the largest |k_i| a cube carries
  if (k_max < 1.0 || k_min > std::sqrt(3.0) * half)
    fail("k range [" + std::to_string(k_min) + ", " + std::to_string(k_max) + "] holds no mode of a " +
         std::to_string(points_per_side) + "^3 grid (|k| from 1 to " + std::to_string(std::sqrt(3.0) * half) + ")");
  if (projected() && !(solenoidal_weight <= 1))
    fail("solenoidal weight " + std::to_string(solenoidal_weight) + ": must be in [0, 1], or negative for none");
}

namespace {

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};
template <class T>
using FftwBuffer = std::unique_ptr<T[], FftwFree>;
template <class T>
FftwBuffer<T> fftw_buffer(std::size_t count) {
  auto* p = static_cast<T*>(fftw_malloc(sizeof(T) * count));
  if (!p) throw Error("cube library: out of memory allocating an FFT buffer");
  return FftwBuffer<T>(p);
}

// Signed wavenumber of FFT index i on an n-point axis.
inline int signed_k(int i, int n) { return i < n / 2 ? i : i - n; }

// Holds what all cubes of one library share: the power-law envelope |v(k)| and the c2r
// plan. The constructor uses FFTW's planner and is not thread-safe; generate() is (FFTW's
// new-array execute on buffers of the planned alignment).
class CubeGenerator {
 public:
  explicit CubeGenerator(const CubeLibraryParams& p) : p_(p), n_(p.points_per_side), nzc_(n_ / 2 + 1) {
    p_.check();
    const std::size_t modes = static_cast<std::size_t>(n_) * n_ * nzc_;
    envelope_.assign(modes, 0.0);
    const double k2_min = p_.k_min * p_.k_min, k2_max = p_.k_max * p_.k_max;
    const double exponent = 0.5 * (p_.spectral_index - 2.0);  // |v(k)| ~ k^((n_s - 2) / 2)
    for (int ix = 0; ix < n_; ++ix)
      for (int iy = 0; iy < n_; ++iy)
        for (int iz = 0; iz < nzc_; ++iz) {
          if (ix == n_ / 2 || iy == n_ / 2 || iz == n_ / 2) continue;  // Nyquist planes stay empty
          const double kx = signed_k(ix, n_), ky = signed_k(iy, n_), kz = iz;
          const double k2 = kx * kx + ky * ky + kz * kz;
          if (k2 < k2_min || k2 > k2_max) continue;
          envelope_[index(ix, iy, iz)] = std::pow(k2, 0.5 * exponent);
        }
    // In place: each component's real field overwrites its spectrum (padded rows of
    // 2 (n/2 + 1) doubles), so a cube needs three spectra and nothing more.
    auto in = fftw_buffer<fftw_complex>(modes);
    plan_ = fftw_plan_dft_c2r_3d(n_, n_, n_, in.get(), reinterpret_cast<double*>(in.get()), FFTW_ESTIMATE);
    if (!plan_) throw Error("cube library: FFTW could not plan a " + std::to_string(n_) + "^3 c2r transform");
  }
  ~CubeGenerator() { fftw_destroy_plan(plan_); }
  CubeGenerator(const CubeGenerator&) = delete;
  CubeGenerator& operator=(const CubeGenerator&) = delete;

  // Cube `cube_index` into out[0 .. 3 n^3), point-major, normalised in double precision.
  template <class Out>
  void generate(int cube_index, Out* out) const {
    const std::size_t modes = envelope_.size();
    FftwBuffer<fftw_complex> spectrum[3] = {fftw_buffer<fftw_complex>(modes), fftw_buffer<fftw_complex>(modes),
                                            fftw_buffer<fftw_complex>(modes)};
    fill_spectrum(cube_index, spectrum);
    const double* field[3];
    for (int c = 0; c < 3; ++c) {
      fftw_execute_dft_c2r(plan_, spectrum[c].get(), reinterpret_cast<double*>(spectrum[c].get()));
      field[c] = reinterpret_cast<const double*>(spectrum[c].get());
    }
    const std::size_t padded = 2 * static_cast<std::size_t>(nzc_);  // doubles per (ix, iy) row
    const std::size_t rows = static_cast<std::size_t>(n_) * n_;
    double kinetic = 0;  // sum over points of 1/2 |v|^2
    for (int c = 0; c < 3; ++c)
      for (std::size_t r = 0; r < rows; ++r)
        for (int iz = 0; iz < n_; ++iz) kinetic += 0.5 * field[c][r * padded + iz] * field[c][r * padded + iz];
    if (!(kinetic > 0)) throw Error("cube library: the k range holds no Fourier mode; every cube would be zero");
    const double scale = 1.0 / std::sqrt(kinetic);
    for (std::size_t r = 0; r < rows; ++r)
      for (int iz = 0; iz < n_; ++iz) {
        const std::size_t q = r * static_cast<std::size_t>(n_) + static_cast<std::size_t>(iz);
        for (int c = 0; c < 3; ++c) out[3 * q + c] = static_cast<Out>(field[c][r * padded + iz] * scale);
      }
  }

 private:
  std::size_t index(int ix, int iy, int iz) const {
    return (static_cast<std::size_t>(ix) * n_ + iy) * nzc_ + iz;
  }

  // The three components' Fourier amplitudes. Each mode's random numbers are keyed by its
  // signed wavevector; on the kz = 0 plane only one of k, -k is drawn and the other is its
  // complex conjugate, so the field is exactly real.
  void fill_spectrum(int cube_index, FftwBuffer<fftw_complex> (&spectrum)[3]) const {
    const CounterRandom random(p_.seed);
    const int h = n_ / 2;
    const double zeta = p_.solenoidal_weight;
    for (int ix = 0; ix < n_; ++ix)
      for (int iy = 0; iy < n_; ++iy)
        for (int iz = 0; iz < nzc_; ++iz) {
          const std::size_t m = index(ix, iy, iz);
          const double env = envelope_[m];
          std::complex<double> v[3] = {0.0, 0.0, 0.0};
          if (env != 0) {
            int kx = signed_k(ix, n_), ky = signed_k(iy, n_);
            const int kz = iz;
            // On kz = 0 the canonical member of {k, -k} has kx > 0, or kx = 0 and ky > 0.
            const bool conjugate = kz == 0 && (kx < 0 || (kx == 0 && ky < 0));
            if (conjugate) { kx = -kx; ky = -ky; }
            const auto key_xy = static_cast<std::uint32_t>((kx + h) | ((ky + h) << 16));
            for (int c = 0; c < 3; ++c) {
              const auto w = random.words(RandomStream::CubeMode, static_cast<std::uint32_t>(c),
                                          static_cast<std::uint32_t>(cube_index), key_xy,
                                          static_cast<std::uint32_t>(kz + h));
              const double phase = 2.0 * std::numbers::pi * CounterRandom::uniform_open0(CounterRandom::bits64(w, 0));
              double magnitude = env;
              if (p_.amplitudes == ModeAmplitudes::Rayleigh)  // <magnitude^2> = env^2
                magnitude *= std::sqrt(-std::log(CounterRandom::uniform_open0(CounterRandom::bits64(w, 1))));
              v[c] = std::polar(magnitude, phase);
            }
            if (p_.projected()) {
              // Federrath et al. (2010) eq. 6: v -> zeta v + (1 - 2 zeta) k (k.v) / k^2. The
              // projector is even in k, so the conjugate pair stays conjugate.
              const double k[3] = {double(kx), double(ky), double(kz)};
              const double k2 = k[0] * k[0] + k[1] * k[1] + k[2] * k[2];
              const std::complex<double> kv = (k[0] * v[0] + k[1] * v[1] + k[2] * v[2]) / k2;
              for (int c = 0; c < 3; ++c) v[c] = zeta * v[c] + (1.0 - 2.0 * zeta) * k[c] * kv;
            }
            if (conjugate)
              for (auto& vc : v) vc = std::conj(vc);
          }
          for (int c = 0; c < 3; ++c) {
            spectrum[c][m][0] = v[c].real();
            spectrum[c][m][1] = v[c].imag();
          }
        }
  }

  CubeLibraryParams p_;
  int n_, nzc_;
  std::vector<double> envelope_;
  fftw_plan plan_ = nullptr;
};

}  // namespace

std::vector<double> generate_cube(const CubeLibraryParams& p, int cube_index) {
  const CubeGenerator generator(p);
  std::vector<double> out(p.floats_per_cube());
  generator.generate(cube_index, out.data());
  return out;
}

void generate_cube_library_into(const CubeLibraryParams& p, float* dst, int threads, int first, int stride) {
  const CubeGenerator generator(p);
  stride = std::max(1, stride);
  std::vector<int> mine;  // the cubes this call generates
  for (int m = std::max(0, first); m < p.cube_count; m += stride) mine.push_back(m);
  threads = std::max(1, std::min<int>(threads, static_cast<int>(mine.size())));
  auto work = [&](int t) {
    for (std::size_t j = static_cast<std::size_t>(t); j < mine.size(); j += static_cast<std::size_t>(threads))
      generator.generate(mine[j], dst + p.floats_per_cube() * static_cast<std::size_t>(mine[j]));
  };
  if (threads == 1) {
    work(0);
    return;
  }
  // On OpenMP's threads, as the rest of the code. Exceptions cannot leave a parallel region
  // (generate() throws for a k range with no lattice mode, or out of memory): keep each
  // thread's and rethrow the first here.
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (int t = 0; t < threads; ++t) {
    try {
      work(t);
    } catch (...) {
      errors[static_cast<std::size_t>(t)] = std::current_exception();
    }
  }
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

CubeLibrary generate_cube_library(const CubeLibraryParams& p, int threads) {
  p.check();
  CubeLibrary lib{p, std::vector<float>(p.float_count())};
  generate_cube_library_into(p, lib.values.data(), threads);
  return lib;
}

}  // namespace gcturb::turbulence
