// The clumpy CMZ-like set of the gravity benchmarks (bench/gravity/distributions.hpp: 100
// clouds of 1000 particles, radius 4 pc, in the annulus 30-200 pc, scale height 30 pc; pc and
// Msun) for the SPH speed run (bench/hydro/sph_speed.py):
//   cmz_set FILE    writes x y z of every particle as raw little-endian doubles to FILE
//   cmz_set         prints the set's size and extent (what `make bench` runs)
#include <cstdio>
#include <fstream>

#include "../gravity/distributions.hpp"

int main(int argc, char** argv) {
  const gcturb::bench::ParticleSet s = gcturb::bench::clumpy_galactic_centre();
  if (argc > 1) {
    std::ofstream out(argv[1], std::ios::binary);
    for (const gcturb::Vec3& x : s.position) {
      const double xyz[3] = {x.x, x.y, x.z};
      out.write(reinterpret_cast<const char*>(xyz), sizeof xyz);
    }
    if (!out) {
      std::fprintf(stderr, "cmz_set: cannot write %s\n", argv[1]);
      return 1;
    }
    return 0;
  }
  gcturb::Vec3 lo = s.position[0], hi = s.position[0];
  for (const gcturb::Vec3& x : s.position) {
    lo = {std::min(lo.x, x.x), std::min(lo.y, x.y), std::min(lo.z, x.z)};
    hi = {std::max(hi.x, x.x), std::max(hi.y, x.y), std::max(hi.z, x.z)};
  }
  std::printf("clumpy CMZ set: %zu particles of %g Msun in [%.1f, %.1f] x [%.1f, %.1f] x [%.1f, %.1f] pc\n",
              s.position.size(), s.mass[0], lo.x, hi.x, lo.y, hi.y, lo.z, hi.z);
  std::printf("BENCH cmz_set N=%zu\n", s.position.size());
}
