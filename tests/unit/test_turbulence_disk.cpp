// The rotating-disk experiment as a test: 200 injections into a rotating disk with every
// other force off (bench/turbulence/rotating_disk.hpp, the injector the time loop runs). The
// unbiased mode's mean dL_z per injection is consistent with zero (within 3 standard errors
// over the injections); the exact mode, which adds exactly dE_in each time, drags the disk (its
// mean is more than 3 standard errors below zero: measured -6 at 1.3 to 6.5 particles per cube,
// bench/turbulence/disk_angular_momentum), the reason the unbiased mode exists.
#include <gtest/gtest.h>

#include "bench/turbulence/rotating_disk.hpp"

using namespace gcturb::turbulence;
using namespace gcturb::turbulence::disk_experiment;

namespace {

const CubeLibrary& library() {
  static const CubeLibrary lib = [] {
    CubeLibraryParams p;
    p.points_per_side = 32;
    p.cube_count = 10;
    p.seed = 99;
    return generate_cube_library(p, 2);
  }();
  return lib;
}

constexpr std::size_t kParticles = 5000;  // 1.3 per occupied 8-pc cube
constexpr int kInjections = 200;

}  // namespace

TEST(TurbulenceDisk, UnbiasedModeAddsNoMeanAngularMomentum) {
  const Result r = run(library(), kParticles, AmplitudeMode::Unbiased, false, DensityFactor::One, kInjections);
  EXPECT_LT(std::abs(r.mean), 3 * r.standard_error) << "mean " << r.mean << ", standard error " << r.standard_error;
}

TEST(TurbulenceDisk, ExactModeDragsTheDiskAndAddsExactlyDeltaE) {
  const Result r = run(library(), kParticles, AmplitudeMode::Exact, false, DensityFactor::One, kInjections);
  EXPECT_LT(r.mean, -3 * r.standard_error) << "mean " << r.mean << ", standard error " << r.standard_error;
  // Compensated sums (kick_injector.cpp): 1e-9 even where the larger root is ~1000x nominal.
  EXPECT_LT(r.max_energy_error, 1e-9);
}
