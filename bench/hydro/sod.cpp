// The Sod shock tube (bench/hydro/sod_problem.hpp): per-particle L1
// errors of density, velocity and pressure over 0.6 < x < 1.4 at t = 0.2 against the exact
// Riemann solution, shock and contact positions, and the run time, at the resolutions given.
//   sod [cells_per_unit ...] [--kernel cubic|wendland_c2|wendland_c4] [--ngb N] [--profile file]
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "sod_problem.hpp"
#include "sph/kernel.hpp"

namespace {

template <class K>
sod::Result run_one(const sod::Settings& s) { return sod::run<K>(s); }

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> resolutions;
  std::string kernel = "cubic", profile;
  sod::Settings s;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--kernel" && a + 1 < argc) kernel = argv[++a];
    else if (arg == "--ngb" && a + 1 < argc) s.des_num_ngb = std::atof(argv[++a]);
    else if (arg == "--profile" && a + 1 < argc) profile = argv[++a];
    else if (arg == "--no-limiter") s.viscosity_limiter = false;
    else resolutions.push_back(std::atoi(argv[a]));
  }
  if (resolutions.empty()) resolutions = {32, 64};
  const sod::ExactRiemann& ex = sod::exact();
  std::printf("Sod, gamma 5/3: p* = %.6f, u* = %.6f, rho*L = %.6f, rho*R = %.6f, shock speed %.6f\n", ex.p_star(),
              ex.u_star(), ex.rho_star_left(), ex.rho_star_right(), ex.right_shock_speed());
  std::printf("%-12s %5s %7s %8s %9s %9s %9s %8s %8s %8s %8s %9s %6s %9s\n", "kernel", "1/d", "N", "ngb", "L1 rho",
              "L1 v", "L1 P", "shock", "(exact)", "contact", "(exact)", "plateau", "steps", "cpu s");
  for (int res : resolutions) {
    s.cells_per_unit = res;
    sod::Result r;
    if (kernel == "cubic") r = run_one<gcturb::sph::CubicSpline>(s);
    else if (kernel == "wendland_c2") r = run_one<gcturb::sph::WendlandC2>(s);
    else if (kernel == "wendland_c4") r = run_one<gcturb::sph::WendlandC4>(s);
    else { std::fprintf(stderr, "unknown kernel %s\n", kernel.c_str()); return 2; }
    std::printf("%-12s %5d %7zu %8g %9.5f %9.5f %9.5f %8.4f %8.4f %8.4f %8.4f %9.4f %6d %9.2f\n", kernel.c_str(), res,
                r.particles, s.des_num_ngb, r.l1_rho, r.l1_v, r.l1_p, r.shock_x, r.shock_exact, r.contact_x,
                r.contact_exact, r.plateau_rho, r.steps, r.cpu_seconds);
    std::printf("BENCH sod kernel=%s cells_per_unit=%d N=%zu ngb=%g l1_rho=%.5f l1_v=%.5f l1_p=%.5f "
                "shock_offset_h=%.3f contact_offset_h=%.3f steps=%d cpu_s=%.3f\n",
                kernel.c_str(), res, r.particles, s.des_num_ngb, r.l1_rho, r.l1_v, r.l1_p,
                (r.shock_x - r.shock_exact) / r.h_at_shock, (r.contact_x - r.contact_exact) / r.h_at_contact, r.steps,
                r.cpu_seconds);
    if (!profile.empty()) {
      const std::string name = profile + "_" + kernel + "_" + std::to_string(res) + ".txt";
      if (FILE* f = std::fopen(name.c_str(), "w")) {
        std::fprintf(f, "# x rho vx P h rho_exact vx_exact P_exact\n");
        for (std::size_t i = 0; i < r.x.size(); ++i) {
          const sod::State e = ex.sample((r.x[i] - 1.0) / s.t_end);
          std::fprintf(f, "%.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f\n", r.x[i], r.rho[i], r.vx[i], r.p[i], r.h[i], e.rho,
                       e.u, e.p);
        }
        std::fclose(f);
      }
    }
  }
}
