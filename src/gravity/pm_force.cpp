// The PM mesh (pm_force.hpp): TSC or CIC assignment, FFTW3 r2c / c2r in place, Green's function
// with the Gaussian filter and the window's deconvolution, four-point differences, interpolation.
#include "gravity/pm_force.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fftw3.h>

#include "core/error.hpp"
#include "core/number_text.hpp"
#include "domain/collective_error.hpp"

namespace gcturb::gravity {
namespace {

inline int wrap(int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); }

// The window's inverse, sinc(pi n / M)^-(2 p) per dimension with p = 2 (CIC) or 3 (TSC):
// the window once for assignment and once for interpolation (Hockney & Eastwood §7-8).
inline double deconvolution(int nx, int ny, int nz, int m, int p) {
  double w = 1.0;
  for (int n : {nx, ny, nz}) {
    if (n == 0) continue;
    const double x = M_PI * n / m;
    w *= std::sin(x) / x;
  }
  return 1.0 / std::pow(w, 2 * p);
}

// The nodes i0 .. i0 + count - 1 of coordinate u (in cells from node 0) along one dimension
// and their weights: CIC (2 nodes, linear) or TSC (3 nodes, quadratic; Hockney & Eastwood
// §5-3).
struct Window {
  int i0;
  int count;
  double w[3];
};
inline Window window(double u, bool tsc) {
  if (!tsc) {
    const double f = std::floor(u);
    return {static_cast<int>(f), 2, {1 - (u - f), u - f, 0}};
  }
  const double c = std::floor(u + 0.5), d = u - c;
  return {static_cast<int>(c) - 1, 3, {0.5 * (0.5 - d) * (0.5 - d), 0.75 - d * d, 0.5 * (0.5 + d) * (0.5 + d)}};
}

double wall() { return MPI_Wtime(); }

std::string fmt(double x) { return number_text(x); }  // %.10g, as the log's (core/number_text.hpp)

// Every stored mode of an r2c transform of m^3 points (k_z = 0 ... m/2), over threads: f(nx,
// ny, k, c) with the signed mode numbers of x and y (i >= m/2 is i - m), k_z >= 0 and the complex
// index c for a row length `row` (padded / 2).
template <class F>
void for_each_mode(int m, std::size_t row, F&& f) {
  const int half = m / 2;
#pragma omp parallel for
  for (int i = 0; i < m; ++i) {
    const int nx = i < half ? i : i - m;
    for (int j = 0; j < m; ++j) {
      const int ny = j < half ? j : j - m;
      for (int k = 0; k <= half; ++k) f(nx, ny, k, (static_cast<std::size_t>(i) * m + j) * row + k);
    }
  }
}

}  // namespace

PmLongRange::PmLongRange(const PmOptions& options) : options_(options), n_(options.grid) {
  if (n_ < 8) throw Error("PM: PMGRID = " + std::to_string(n_) + ": the mesh needs at least 8 cells per side");
  if (!(options_.asmth > 0)) throw Error("PM: ASMTH must be > 0");
  if (!(options_.rcut > 0)) throw Error("PM: RCUT must be > 0");
  const bool any = options_.period.x > 0 || options_.period.y > 0 || options_.period.z > 0;
  const bool all = options_.period.x > 0 && options_.period.y > 0 && options_.period.z > 0;
  if (any && !all) throw Error("PM: a periodic box needs three sides > 0");
  fft_n_ = options_.periodic() ? n_ : 2 * n_;
  padded_ = 2 * (static_cast<std::size_t>(fft_n_) / 2 + 1);
  const std::size_t m = static_cast<std::size_t>(fft_n_);
  mesh_ = static_cast<double*>(fftw_malloc(sizeof(double) * m * m * padded_));
  if (!mesh_) throw Error("PM: cannot allocate the " + std::to_string(fft_n_) + "^3 mesh");
  auto* complex_mesh = reinterpret_cast<fftw_complex*>(mesh_);
  forward_ = fftw_plan_dft_r2c_3d(fft_n_, fft_n_, fft_n_, mesh_, complex_mesh, FFTW_ESTIMATE);
  backward_ = fftw_plan_dft_c2r_3d(fft_n_, fft_n_, fft_n_, complex_mesh, mesh_, FFTW_ESTIMATE);
  density_.assign(static_cast<std::size_t>(n_) * n_ * n_, 0.0);
  kernel_.assign(m * m * (padded_ / 2), 0.0);
  if (options_.periodic()) {
    const Vec3& L = options_.period;
    cell_ = {L.x / n_, L.y / n_, L.z / n_};
    scale_ = options_.asmth * std::max({cell_.x, cell_.y, cell_.z});
    const double cut = options_.rcut * scale_;
    if (!(2 * cut < std::min({L.x, L.y, L.z})))
      throw Error("PM: the short-range cut RCUT x ASMTH x cell = " + std::to_string(cut) +
                  " is not below half the box side; use a larger PMGRID");
    // phi_k = -4 pi G rho_k exp(-k^2 r_s^2) / k^2 (Springel 2005 eq. 20), with rho_k the
    // DFT of the cell masses over the volume V; the c2r sum then gives phi at the nodes.
    const double volume = L.x * L.y * L.z, rs2 = scale_ * scale_;
    const int order = options_.tsc ? 3 : 2;
    for_each_mode(fft_n_, padded_ / 2, [&](int nx, int ny, int k, std::size_t c) {
      const double kx = 2 * M_PI * nx / L.x, ky = 2 * M_PI * ny / L.y, kz = 2 * M_PI * k / L.z;
      const double k2 = kx * kx + ky * ky + kz * kz;
      kernel_[c] = k2 > 0 ? -4 * M_PI * std::exp(-k2 * rs2) / k2 * deconvolution(nx, ny, k, fft_n_, order) / volume
                          : 0.0;
    });
  }
}

PmLongRange::~PmLongRange() {
  if (forward_) fftw_destroy_plan(static_cast<fftw_plan>(forward_));
  if (backward_) fftw_destroy_plan(static_cast<fftw_plan>(backward_));
  fftw_free(mesh_);
}

// The sampled long-range kernel -erf(r / 2 r_s) / r on the doubled mesh (nearest image of
// the doubling, Hockney & Eastwood §6-5), transformed: every pair within the grid^3 region
// is then convolved exactly.
void PmLongRange::setup_isolated_kernel() {
  const double t0 = wall();
  const double h = cell_.x, rs = scale_;
  const int order = options_.tsc ? 3 : 2;
  const int m = fft_n_, half = m / 2;
#pragma omp parallel for
  for (int i = 0; i < m; ++i) {
    const int di = i < half ? i : i - m;
    for (int j = 0; j < m; ++j) {
      const int dj = j < half ? j : j - m;
      for (int k = 0; k < m; ++k) {
        const int dk = k < half ? k : k - m;
        const double r = h * std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk));
        mesh_[real_index(i, j, k)] = r > 0 ? -std::erf(0.5 * r / rs) / r : -1.0 / (std::sqrt(M_PI) * rs);
      }
    }
  }
  fftw_execute(static_cast<fftw_plan>(forward_));
  const auto* K = reinterpret_cast<const fftw_complex*>(mesh_);
  const double norm = 1.0 / (static_cast<double>(m) * m * m);
  for_each_mode(m, padded_ / 2, [&](int nx, int ny, int k, std::size_t c) {
    kernel_[c] = K[c][0] * norm * deconvolution(nx, ny, k, m, order);  // the kernel is even: K is real
  });
  ++stats.kernel_setups;
  stats.fft_seconds += wall() - t0;
}

ForceSplit PmLongRange::prepare(std::span<const Vec3> position, MPI_Comm comm) {
  if (options_.periodic()) return split();
  double ext[6];  // -lower, upper
  for (double& e : ext) e = -std::numeric_limits<double>::infinity();
  for (const Vec3& x : position)
    for (int k = 0; k < 3; ++k) {
      ext[k] = std::max(ext[k], -x[k]);
      ext[3 + k] = std::max(ext[3 + k], x[k]);
    }
  MPI_Allreduce(MPI_IN_PLACE, ext, 6, MPI_DOUBLE, MPI_MAX, comm);
  const Vec3 lo{-ext[0], -ext[1], -ext[2]}, hi{ext[3], ext[4], ext[5]};
  if (!(lo.x <= hi.x)) return split();  // no particles anywhere
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(lo[k]) || !std::isfinite(hi[k])) throw Error("PM: a particle has a non-finite position");
  const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
  // Particles must lie within [3, grid - 4) cells of node 0: the window reaches nodes
  // u - 1 .. u + 1 (TSC), the stencil 2 more, and the doubled mesh is exact for nodes
  // [0, grid).
  const double usable = (n_ - 7) * cell_.x;
  bool keep = have_region_ && extent >= 0.4 * usable;
  for (int k = 0; k < 3 && keep; ++k)
    keep = lo[k] >= origin_[k] + 3 * cell_.x && hi[k] < origin_[k] + (n_ - 4) * cell_.x;
  if (!keep) {
    const double h = 1.25 * (extent > 0 ? extent : 1.0) / (n_ - 7);  // 25% room to grow
    cell_ = {h, h, h};
    const Vec3 centre = 0.5 * (lo + hi);
    origin_ = centre - Vec3{1, 1, 1} * (0.5 * (n_ - 1) * h);
    scale_ = options_.asmth * h;
    have_region_ = true;
    setup_isolated_kernel();
  }
  return split();
}

void PmLongRange::add_long_range(std::span<const Vec3> position, std::span<const double> mass, double G,
                                 std::span<Vec3> acceleration, std::span<double> potential, MPI_Comm comm,
                                 std::span<const std::uint64_t> id) {
  const std::size_t np = position.size();
  if (mass.size() != np || acceleration.size() != np || potential.size() != np || (!id.empty() && id.size() != np))
    throw Error("PM: particle arrays of different sizes");
  if (!options_.periodic() && !have_region_) {
    long long any = static_cast<long long>(np);
    MPI_Allreduce(MPI_IN_PLACE, &any, 1, MPI_LONG_LONG, MPI_SUM, comm);
    if (any == 0) return;
    throw Error("PM: add_long_range before prepare()");
  }
  const bool periodic = options_.periodic();
  const int n = n_, m = fft_n_;
  const Vec3 inv_cell{1 / cell_.x, 1 / cell_.y, 1 / cell_.z};
  const bool tsc = options_.tsc;
  auto node = [&](const Vec3& x, int k) { return window((x[k] - origin_[k]) * inv_cell[k], tsc); };

  // CIC / TSC assignment (Hockney & Eastwood §5-3) to the grid^3 masses.
  double t0 = wall();
  std::fill(density_.begin(), density_.end(), 0.0);
  auto off_mesh_message = [&](std::size_t p) {
    const Vec3& x = position[p];
    const Vec3 hi = origin_ + Vec3{1, 1, 1} * ((n - 1) * cell_.x);
    return "PM: particle " + (id.empty() ? "index " + std::to_string(p) : "ID " + std::to_string(id[p])) +
           " at (" + fmt(x.x) + ", " + fmt(x.y) + ", " + fmt(x.z) + ") lies outside " +
           (periodic ? "the periodic box [0, " + fmt(options_.period.x) + ") x [0, " + fmt(options_.period.y) +
                           ") x [0, " + fmt(options_.period.z) + ")"
                     : "the mesh region (" + fmt(origin_.x) + ", " + fmt(origin_.y) + ", " + fmt(origin_.z) +
                           ") - (" + fmt(hi.x) + ", " + fmt(hi.y) + ", " + fmt(hi.z) +
                           ") less 3 cells (prepare() was not called for these positions)");
  };
  // A particle off the mesh is reported by every rank (the first one found on the lowest
  // rank), after the loop: throwing here on one rank would leave the others in the Allreduce.
  std::string problem;
  for (std::size_t p = 0; p < np; ++p) {
    const Window c[3] = {node(position[p], 0), node(position[p], 1), node(position[p], 2)};
    int i[3][3];
    bool off_mesh = false;
    for (int k = 0; k < 3; ++k) {
      for (int q = 0; q < c[k].count; ++q) i[k][q] = periodic ? wrap(c[k].i0 + q, n) : c[k].i0 + q;
      off_mesh = off_mesh || (periodic ? !(position[p][k] >= 0 && position[p][k] < options_.period[k])
                                       : (c[k].i0 < 2 || c[k].i0 + c[k].count - 1 > n - 3));
    }
    if (off_mesh) {
      if (problem.empty()) problem = off_mesh_message(p);
      continue;
    }
    for (int a = 0; a < c[0].count; ++a)
      for (int b = 0; b < c[1].count; ++b)
        for (int d = 0; d < c[2].count; ++d)
          density_[(static_cast<std::size_t>(i[0][a]) * n + i[1][b]) * n + i[2][d]] +=
              c[0].w[a] * c[1].w[b] * c[2].w[d] * mass[p];
  }
  domain::throw_if_any_rank(problem, comm);
  double t1 = wall();
  stats.assign_seconds += t1 - t0;
  MPI_Allreduce(MPI_IN_PLACE, density_.data(), static_cast<int>(density_.size()), MPI_DOUBLE, MPI_SUM, comm);
  double t2 = wall();
  stats.reduce_seconds += t2 - t1;

  // Potential mesh: FFT, Green's function, inverse FFT.
  const std::size_t total = static_cast<std::size_t>(m) * m * padded_;
  std::fill(mesh_, mesh_ + total, 0.0);
  double total_mass = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const double v = density_[(static_cast<std::size_t>(i) * n + j) * n + k];
        mesh_[real_index(i, j, k)] = v;
        total_mass += v;
      }
  fftw_execute(static_cast<fftw_plan>(forward_));
  auto* C = reinterpret_cast<fftw_complex*>(mesh_);
  const std::size_t ncomplex = kernel_.size();
#pragma omp parallel for
  for (std::size_t c = 0; c < ncomplex; ++c) {
    C[c][0] *= kernel_[c];
    C[c][1] *= kernel_[c];
  }
  const int half = m / 2;
  if (options_.spectral_gradient) {
    // a_k = -i k phi_k per dimension (the Nyquist planes have no derivative: 0)
    phi_k_.assign(mesh_, mesh_ + total);
    const Vec3 dk{2 * M_PI / (m * cell_.x), 2 * M_PI / (m * cell_.y), 2 * M_PI / (m * cell_.z)};
    for (int d = 0; d < 3; ++d) {
      for_each_mode(m, padded_ / 2, [&](int nx, int ny, int k, std::size_t c) {
        const int nd = d == 0 ? nx : (d == 1 ? ny : k);
        const double kd = (nd == half || nd == -half) ? 0.0 : nd * dk[d];
        const double re = phi_k_[2 * c], im = phi_k_[2 * c + 1];
        C[c][0] = kd * im;  // -i kd (re + i im) = kd im - i kd re
        C[c][1] = -kd * re;
      });
      fftw_execute(static_cast<fftw_plan>(backward_));
      force_[d].assign(mesh_, mesh_ + total);
    }
    std::copy(phi_k_.begin(), phi_k_.end(), mesh_);
  }
  fftw_execute(static_cast<fftw_plan>(backward_));
  double t3 = wall();
  stats.fft_seconds += t3 - t2;

  // Four-point differences at the window's nodes of each particle, interpolated with the
  // assignment's weights (the same window: no self-force, Hockney & Eastwood §5-4).
  auto phi = [&](int i, int j, int k) {
    if (periodic) { i = wrap(i, m); j = wrap(j, m); k = wrap(k, m); }
    return mesh_[real_index(i, j, k)];
  };
  const double fd[3] = {1 / (2 * cell_.x), 1 / (2 * cell_.y), 1 / (2 * cell_.z)};
  // periodic: the zero of the Ewald potential, +G M pi / (alpha^2 V), alpha = 1 / (2 r_s)
  const double ewald_zero =
      periodic ? G * total_mass * 4 * M_PI * scale_ * scale_ / (options_.period.x * options_.period.y * options_.period.z)
               : 0.0;
  const double self = G / (std::sqrt(M_PI) * scale_);  // -G m erf(r / 2 r_s) / r at r -> 0
  const auto count = static_cast<std::int64_t>(np);
#pragma omp parallel for
  for (std::int64_t p = 0; p < count; ++p) {
    const Window c[3] = {node(position[p], 0), node(position[p], 1), node(position[p], 2)};
    Vec3 a{};
    double pot = 0;
    for (int da = 0; da < c[0].count; ++da)
      for (int db = 0; db < c[1].count; ++db)
        for (int dd = 0; dd < c[2].count; ++dd) {
          const double w = c[0].w[da] * c[1].w[db] * c[2].w[dd];
          const int i = c[0].i0 + da, j = c[1].i0 + db, k = c[2].i0 + dd;
          pot += w * phi(i, j, k);
          if (options_.spectral_gradient) {
            const std::size_t at = periodic ? real_index(wrap(i, m), wrap(j, m), wrap(k, m)) : real_index(i, j, k);
            a += w * Vec3{force_[0][at], force_[1][at], force_[2][at]};
            continue;
          }
          // -dphi/dx ~ -[4/3 (phi(+1) - phi(-1)) - 1/6 (phi(+2) - phi(-2))] / (2h)
          const double gx = (4.0 / 3.0) * (phi(i + 1, j, k) - phi(i - 1, j, k)) - (1.0 / 6.0) * (phi(i + 2, j, k) - phi(i - 2, j, k));
          const double gy = (4.0 / 3.0) * (phi(i, j + 1, k) - phi(i, j - 1, k)) - (1.0 / 6.0) * (phi(i, j + 2, k) - phi(i, j - 2, k));
          const double gz = (4.0 / 3.0) * (phi(i, j, k + 1) - phi(i, j, k - 1)) - (1.0 / 6.0) * (phi(i, j, k + 2) - phi(i, j, k - 2));
          a -= w * Vec3{gx * fd[0], gy * fd[1], gz * fd[2]};
        }
    acceleration[p] += G * a;
    potential[p] += G * pot + self * mass[p] + ewald_zero;
  }
  stats.interpolate_seconds += wall() - t3;
}

}  // namespace gcturb::gravity
