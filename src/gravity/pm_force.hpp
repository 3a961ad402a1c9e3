// The particle-mesh long-range force of TreePM (Springel 2005 §2.2; Gadget-2's pm_periodic.c
// and pm_nonperiodic.c; Hockney & Eastwood 1988). The potential is split in Fourier space,
//   phi_k = phi_k^long + phi_k^short,  phi_k^long = phi_k exp(-k^2 r_s^2)     (eq. 20),
// with r_s = ASMTH mesh cells; the mesh carries the long-range part, the tree the rest
// (short_range.hpp, TreeGravityOptions::split).
//
// Steps: TSC (default) or cloud-in-cell (CIC, Gadget-2's) mass assignment to the mesh; FFT;
// multiplication by the Green's function -4 pi G exp(-k^2 r_s^2) / k^2 and by the window's
// deconvolution [sinc(pi n_d / M)]^-2p per dimension (assignment and interpolation each
// smooth by sinc^p, p = 3 TSC, 2 CIC); inverse FFT; the
// acceleration from the potential mesh by four-point finite differences (Gadget-2's choice:
// one inverse FFT instead of three for a spectral gradient, which is an option; the two
// differ by less than the window's error, measured in test_pm.cpp);
// interpolation to the particles with the assignment's window.
//
// Periodic (PmOptions::period > 0, BoxSize one or three values): the mesh is the box,
// `grid` cells per side (cells anisotropic for a non-cubic box; r_s = ASMTH x the largest
// cell side). Isolated (period 0): the mesh is a cube of grid^3 cells over the extent of all
// particles, zero-padded to (2 grid)^3 (Hockney & Eastwood's doubling), with the Green's
// function the sampled long-range kernel -erf(r / 2 r_s) / r in real space. The region is
// kept while the particles stay inside it (and fill at least 40% of its side), so r_s and
// the kernel's FFT change only when the system outgrows or shrinks well below the mesh.
//
// MPI: every rank assigns its particles to the whole grid^3 mesh, the mesh is summed with one
// MPI_Allreduce, and every rank does the FFTs (the same result everywhere). For the meshes
// gcturb runs (<= 256^3 on a few ranks of one node), that costs one mesh of communication
// per step, where fftw3-mpi slabs would need two transposes of the (padded) mesh; the FFT
// is done redundantly, which is cheap beside the tree (bench/gravity: pm_seconds).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <mpi.h>

#include "core/vec3.hpp"
#include "gravity/short_range.hpp"

namespace gcturb::gravity {

struct PmOptions {
  int grid = 0;          // PMGRID: mesh cells per side (the unpadded mesh)
  double asmth = 1.25;   // ASMTH: r_s in mesh cells
  double rcut = 4.5;     // RCUT: the tree's short-range cut in units of r_s
  Vec3 period{};         // periodic box sides (all > 0), or zeros: isolated
  // true: the acceleration mesh from -i k phi_k (three more inverse FFTs and meshes);
  // false: Gadget-2's four-point differences of the potential mesh. Measured with CIC
  // (test_pm, PMGRID 32, ASMTH 1.25): p99 1.38% (differences) vs 1.29% (spectral) on the
  // clustered periodic set, 1.7% vs 1.9% for probes at 1-3 r_s: the window dominates, so
  // the cheaper differences are the default.
  bool spectral_gradient = false;
  // true: triangular-shaped-cloud assignment and interpolation (27 nodes, window sinc^3);
  // false: Gadget-2's cloud-in-cell (8 nodes, sinc^2). Measured (test_pm, PMGRID 32):
  // TreePM vs Ewald p99 0.52% (TSC) vs 1.03% (CIC) on the clustered periodic set, 0.54% vs
  // 1.7% for probes at 1-4.5 r_s: only TSC meets the 1% at the 99th percentile, for ~3x the
  // (small) cost of assignment and interpolation.
  bool tsc = true;
  bool periodic() const { return period.x > 0; }
};

struct PmStats {
  double assign_seconds = 0, fft_seconds = 0, reduce_seconds = 0, interpolate_seconds = 0;
  int kernel_setups = 0;  // isolated: times the region (and r_s) changed
};

class PmLongRange {
 public:
  // Throws gcturb::Error for grid < 8 (the stencils need 4 cells), ASMTH or RCUT <= 0, a
  // partly periodic box, or (periodic) a cut RCUT x r_s not below half the box side.
  explicit PmLongRange(const PmOptions& options);
  ~PmLongRange();
  PmLongRange(const PmLongRange&) = delete;
  PmLongRange& operator=(const PmLongRange&) = delete;

  // Fixes the mesh for this force computation: for an isolated mesh, the region over all
  // ranks' particles (collective). Returns the split the tree must use with this mesh.
  ForceSplit prepare(std::span<const Vec3> position, MPI_Comm comm);

  // Adds to acceleration and potential of the local particles the long-range field of all
  // ranks' particles (potential: own long-range self term removed; periodic: the zero of
  // the Ewald potential, Hernquist et al. 1991). Positions: periodic ones in [0, side).
  // Call prepare() first. A particle outside the mesh (the periodic box, or the isolated
  // region less its 3-cell margin) makes every rank throw the same gcturb::Error, naming the
  // first such particle of the lowest rank by `id` (if given: one per particle) and position.
  // Collective.
  void add_long_range(std::span<const Vec3> position, std::span<const double> mass, double G,
                      std::span<Vec3> acceleration, std::span<double> potential, MPI_Comm comm,
                      std::span<const std::uint64_t> id = {});

  ForceSplit split() const { return {scale_, options_.rcut * scale_}; }
  const PmOptions& options() const { return options_; }
  PmStats stats;

 private:
  void setup_isolated_kernel();
  std::size_t real_index(int i, int j, int k) const {
    return (static_cast<std::size_t>(i) * fft_n_ + static_cast<std::size_t>(j)) * padded_ + static_cast<std::size_t>(k);
  }

  PmOptions options_;
  int n_ = 0;              // grid
  int fft_n_ = 0;          // grid (periodic) or 2 grid (isolated)
  std::size_t padded_ = 0; // 2 (fft_n / 2 + 1): last dimension of the in-place real array
  Vec3 cell_{};            // cell sides
  Vec3 origin_{};          // position of mesh node (0, 0, 0)
  double scale_ = 0;       // r_s
  bool have_region_ = false;
  double* mesh_ = nullptr;           // in-place r2c / c2r array (fftw_malloc)
  std::vector<double> kernel_;       // isolated: real FFT of the kernel x deconvolution / M^3
  std::vector<double> density_;      // grid^3 masses, summed over ranks
  std::vector<double> phi_k_;        // spectral gradient: the potential's transform
  std::vector<double> force_[3];     // spectral gradient: acceleration meshes (real layout)
  void* forward_ = nullptr;          // fftw_plan
  void* backward_ = nullptr;
};

}  // namespace gcturb::gravity
