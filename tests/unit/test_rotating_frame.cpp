// The rotating frame's kick (potentials/rotating_frame.hpp), driven exactly as the engine's
// KDK leapfrog will drive it: kick(dt/2) at x_n, x += v dt, kick(dt/2) at x_{n+1}.
// Checks: the kick's algebra, time reversibility, the symplectic condition (up to the stated
// change of variables) against two schemes that fail it, circular orbits in the
// axisymmetric bar with and without rotation, and the Jacobi integral in the rotating bar.
#include <gtest/gtest.h>
#include <mpi.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "core/vec3.hpp"
#include "potentials/inertial_frame.hpp"
#include "potentials/rotating_frame.hpp"
#include "potentials/zhao_bar.hpp"

using gcturb::Vec3;
using gcturb::potentials::Inertial;
using gcturb::potentials::Rotating;
using gcturb::potentials::ZhaoBar;
using gcturb::potentials::ZhaoBarParameters;

namespace {

constexpr double kPi = std::numbers::pi;

gcturb::Units pc_units() {  // pc, Msun, km/s
  return gcturb::Units::from_cgs(gcturb::cgs::parsec, gcturb::cgs::solar_mass, gcturb::cgs::km, 2.35);
}

const gcturb::Units kUnits = pc_units();
const double kYear = kUnits.from_yr(1.0);
const double kSlowBar = kUnits.from_km_per_s_per_kpc(40.0);  // thesis §2.2.3, §3.2

ZhaoBar bar(double b22) {
  ZhaoBarParameters p = ZhaoBar::thesis_parameters(kUnits);
  p.b22 = b22;
  return ZhaoBar(p);
}

// The engine's step, per particle (rotating_frame.hpp, "How the engine must call it").
template <class Frame, class Potential>
void kdk_step(const Frame& frame, const Potential& potential, Vec3& x, Vec3& v, double dt) {
  frame.kick(v, x, potential.acceleration(x), 0.5 * dt);
  x += v * dt;
  frame.kick(v, x, potential.acceleration(x), 0.5 * dt);
}

// Two kicks that are NOT the module's, to show that the symplectic and Jacobi tests can fail.
// Naive: the Coriolis force as an explicit force at the start of each half-kick.
struct NaiveCoriolis {
  double omega;
  void kick(Vec3& v, const Vec3& x, const Vec3& a, double dt) const {
    const Vec3 f{a.x + omega * omega * x.x + 2 * omega * v.y, a.y + omega * omega * x.y - 2 * omega * v.x, a.z};
    v += f * dt;
  }
};
// Exact rotation: v + (h/2) F, rotate by exactly -2 Omega h, + (h/2) F.
struct ExactRotation {
  double omega;
  void kick(Vec3& v, const Vec3& x, const Vec3& a, double dt) const {
    const Vec3 f{a.x + omega * omega * x.x, a.y + omega * omega * x.y, a.z};
    Vec3 w = v + f * (0.5 * dt);
    const double c = std::cos(-2 * omega * dt), s = std::sin(-2 * omega * dt);
    w = {c * w.x - s * w.y, s * w.x + c * w.y, w.z};
    v = w + f * (0.5 * dt);
  }
};

// The change of variables (docs/physics.md) that maps the synchronised velocity of the
// module's scheme to the velocity of the generalised Stormer-Verlet method, tau = dt/2:
//   v_sv = v + tau^2 Omega^2 (v_x, v_y, 0) + tau^2 Omega x F(x),   p = v_sv + Omega x x.
struct Canonical {
  const ZhaoBar& potential;
  double omega, dt;
  Vec3 force(const Vec3& x) const {
    const Vec3 a = potential.acceleration(x);
    return {a.x + omega * omega * x.x, a.y + omega * omega * x.y, a.z};
  }
  static Vec3 cross_z(double w, const Vec3& u) { return {-w * u.y, w * u.x, 0.0}; }
  Vec3 to_p(const Vec3& x, const Vec3& v) const {
    const double t2 = 0.25 * dt * dt;
    const Vec3 v_sv = v + Vec3{v.x, v.y, 0.0} * (t2 * omega * omega) + cross_z(omega, force(x)) * t2;
    return v_sv + cross_z(omega, x);
  }
  Vec3 to_v(const Vec3& x, const Vec3& p) const {
    const double t2 = 0.25 * dt * dt;
    const Vec3 w = p - cross_z(omega, x) - cross_z(omega, force(x)) * t2;
    const double d = 1.0 + t2 * omega * omega;
    return {w.x / d, w.y / d, w.z};
  }
};

// max |M^T W M - W| of one step in canonical variables, M by central differences in
// dimensionless coordinates (x / L, p / V: the symplectic condition is scale-invariant).
template <class Frame>
double symplectic_defect(const Frame& frame, const ZhaoBar& potential, double omega, double dt, const Vec3& x0,
                         const Vec3& v0, bool conjugate) {
  const Canonical c{potential, omega, dt};
  const double L = norm(x0), V = norm(v0);
  const auto map = [&](const std::array<double, 6>& z) {
    Vec3 x{z[0] * L, z[1] * L, z[2] * L};
    const Vec3 p{z[3] * V, z[4] * V, z[5] * V};
    Vec3 v = conjugate ? c.to_v(x, p) : p - Canonical::cross_z(omega, x);
    kdk_step(frame, potential, x, v, dt);
    const Vec3 q = conjugate ? c.to_p(x, v) : v + Canonical::cross_z(omega, x);
    return std::array<double, 6>{x.x / L, x.y / L, x.z / L, q.x / V, q.y / V, q.z / V};
  };
  const Vec3 p0 = conjugate ? c.to_p(x0, v0) : v0 + Canonical::cross_z(omega, x0);
  const std::array<double, 6> z0{x0.x / L, x0.y / L, x0.z / L, p0.x / V, p0.y / V, p0.z / V};
  double M[6][6];
  const double eps = 1e-5;
  for (int j = 0; j < 6; ++j) {
    auto zp = z0, zm = z0, zp2 = z0, zm2 = z0;
    zp[j] += eps; zm[j] -= eps; zp2[j] += 2 * eps; zm2[j] -= 2 * eps;
    const auto fp = map(zp), fm = map(zm), fp2 = map(zp2), fm2 = map(zm2);
    for (int i = 0; i < 6; ++i) M[i][j] = (8 * (fp[i] - fm[i]) - (fp2[i] - fm2[i])) / (12 * eps);
  }
  // W = [[0, I], [-I, 0]]
  const auto W = [](int i, int j) { return (j == i + 3) ? 1.0 : (i == j + 3 ? -1.0 : 0.0); };
  double defect = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double s = 0;
      for (int k = 0; k < 6; ++k)
        for (int l = 0; l < 6; ++l) s += M[k][i] * W(k, l) * M[l][j];
      defect = std::max(defect, std::abs(s - W(i, j)));
    }
  return defect;
}

// Circular speed of the axisymmetric part in the plane: average of the radial pull on the x
// and y axes (the b22 term cancels).
double circular_speed(const ZhaoBar& potential, double R) {
  const double ax = -potential.acceleration({R, 0, 0}).x, ay = -potential.acceleration({0, R, 0}).y;
  return std::sqrt(0.5 * (ax + ay) * R);
}

struct JacobiResult {
  double worst_relative = 0;    // max |E_J(t) - E_J(0)| / |E_J(0)|
  double worst_per_v2 = 0;      // same, divided by v_circ^2 (independent of Phi's zero point)
  double worst_drift = 0;       // |mean E_J over the last rotation - over the first| / |E_J|
  double closest_approach = 1e300;  // min r over all orbits
};

// Launched on the minor axis at (0, y0, 0) with velocity (-vx, 0, 0) (prograde), a member of
// a periodic-orbit family crosses the major axis perpendicularly a quarter period later.
struct QuarterOrbit {
  double vx_at_crossing = NAN;  // x-velocity where the orbit crosses y = 0
  double x_at_crossing = NAN;
};
QuarterOrbit quarter_orbit(const ZhaoBar& potential, const Rotating& frame, double y0, double vx, double dt) {
  Vec3 x{0, y0, 0}, v{-vx, 0, 0};
  for (long k = 0; k < 1000000; ++k) {
    const Vec3 x_old = x, v_old = v;
    kdk_step(frame, potential, x, v, dt);
    if (x.y <= 0) {
      const double f = x_old.y / (x_old.y - x.y);
      return {v_old.x + f * (v.x - v_old.x), x_old.x + f * (x.x - x_old.x)};
    }
  }
  return {};
}

// The launch speed vx of the family member through (0, y0): x1 (elongated along the bar,
// |x_crossing| > y0) or x2 (elongated across it), by a scan of vx in [lo, hi] times the
// rotating-frame circular speed and bisection on the crossing's x-velocity.
double periodic_orbit_speed(const ZhaoBar& potential, const Rotating& frame, double y0, double dt, bool x1) {
  const double v_rot = circular_speed(potential, y0) - frame.omega() * y0;
  const double lo = x1 ? 1.0 : 0.5, hi = x1 ? 2.2 : 1.0;
  const int n = 24;
  double v_prev = NAN, q_prev = NAN;
  for (int i = 0; i <= n; ++i) {
    const double vx = v_rot * (lo + (hi - lo) * i / n);
    const double q = quarter_orbit(potential, frame, y0, vx, dt).vx_at_crossing;
    if (std::isfinite(q) && std::isfinite(q_prev) && (q > 0) != (q_prev > 0)) {
      double a = v_prev, b = vx, qa = q_prev;
      for (int it = 0; it < 30; ++it) {
        const double m = 0.5 * (a + b), qm = quarter_orbit(potential, frame, y0, m, dt).vx_at_crossing;
        if ((qm > 0) == (qa > 0)) { a = m; qa = qm; } else { b = m; }
      }
      const double root = 0.5 * (a + b);
      const double xc = quarter_orbit(potential, frame, y0, root, dt).x_at_crossing;
      if (xc < 0 && (std::abs(xc) > y0) == x1) return root;
    }
    v_prev = vx;
    q_prev = q;
  }
  return NAN;
}

// A family's launch speed at a few y0, linearly interpolated in between.
struct Family {
  std::vector<double> y0, vx;
  double speed(double y) const {
    std::size_t k = 0;
    while (k + 2 < y0.size() && y > y0[k + 1]) ++k;
    return vx[k] + (y - y0[k]) / (y0[k + 1] - y0[k]) * (vx[k + 1] - vx[k]);
  }
};
Family family(const ZhaoBar& potential, const Rotating& frame, double dt, bool x1, std::vector<double> radii) {
  Family f;
  for (double y : radii) {
    const double v = periodic_orbit_speed(potential, frame, y, dt, x1);
    EXPECT_TRUE(std::isfinite(v)) << (x1 ? "no x1" : "no x2") << " orbit through y0 = " << y;
    f.y0.push_back(y);
    f.vx.push_back(v);
  }
  return f;
}

// n particles on x1-like and x2-like orbits (alternately): launched on the minor axis with
// the family's speed perturbed by up to +-0.5%, a quarter of them 1% of y0 off the plane;
// x1 through y0 in [400, 2000] pc (apocentres 1.7-3 kpc), x2 in [50, 300] pc (near-circular,
// axis ratio ~0.85). E_J is checked at every step.
template <class Kick>
JacobiResult jacobi_run(const Kick& kick, const ZhaoBar& potential, const Rotating& frame, const Family& x1,
                        const Family& x2, int n, double rotations, double dt, unsigned seed, int check_every = 1) {
  int rank = 0, ranks = 1;  // particles are shared out over MPI ranks (mpirun -np N)
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double period = 2.0 * kPi / std::abs(frame.omega());
  const long steps = std::lround(rotations * period / dt), per_rotation = std::lround(period / dt);
  JacobiResult result;
  for (int i = 0; i < n; ++i) {
    const bool on_x1 = i % 2 == 0;
    const double y0 = on_x1 ? 400.0 + 1600.0 * u01(rng) : 50.0 + 250.0 * u01(rng);
    const double vx = (on_x1 ? x1.speed(y0) : x2.speed(y0)) * (1.0 + 0.01 * (u01(rng) - 0.5));
    const double z0 = (i % 4 < 2) ? 0.0 : 0.01 * y0 * (u01(rng) - 0.5);
    if (i % ranks != rank) continue;
    Vec3 x{0.0, y0, z0}, v{-vx, 0.0, 0.0};
    const auto EJ = [&] { return 0.5 * norm2(v) + potential.potential(x) + frame.potential(x); };
    const double E0 = EJ(), v2 = circular_speed(potential, y0) * circular_speed(potential, y0);
    double worst = 0, first = 0, last = 0;
    for (long k = 1; k <= steps; ++k) {
      kdk_step(kick, potential, x, v, dt);
      if (k % check_every != 0) continue;
      const double e = EJ() - E0;
      worst = std::max(worst, std::abs(e));
      if (k <= per_rotation) first += e;
      if (k > steps - per_rotation) last += e;
      result.closest_approach = std::min(result.closest_approach, norm(x));
    }
    first *= check_every;
    last *= check_every;
    result.worst_relative = std::max(result.worst_relative, worst / std::abs(E0));
    result.worst_per_v2 = std::max(result.worst_per_v2, worst / v2);
    result.worst_drift = std::max(result.worst_drift, std::abs(last - first) / per_rotation / std::abs(E0));
  }
  double local[3] = {result.worst_relative, result.worst_per_v2, result.worst_drift}, global[3];
  MPI_Allreduce(local, global, 3, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  double closest = result.closest_approach;
  MPI_Allreduce(MPI_IN_PLACE, &closest, 1, MPI_DOUBLE, MPI_MIN, MPI_COMM_WORLD);
  return {global[0], global[1], global[2], closest};
}

struct FakeParameters {
  std::map<std::string, double, std::less<>> values;
  double real(std::string_view key) const { return values.at(std::string(key)); }
  std::string where(std::string_view) const { return "test.param:3"; }
};

}  // namespace

TEST(RotatingFrame, ZeroRotationIsThePlainKick) {
  const Rotating still(0.0);
  const Inertial inertial;
  Vec3 v1{1.5, -2.0, 0.25}, v2 = v1;
  const Vec3 x{3, 4, 5}, a{-0.1, 0.2, 0.3};
  still.kick(v1, x, a, 0.7);
  inertial.kick(v2, x, a, 0.7);
  EXPECT_EQ(v1, v2);
  EXPECT_EQ(still.potential(x), 0.0);
}

TEST(RotatingFrame, KickAlgebra) {
  const double omega = 0.3;
  const Rotating frame(omega);
  // With no force at the origin, a kick is the Cayley rotation by -2 atan(Omega h): the speed
  // is kept to round-off.
  Vec3 v{1.0, 0.5, -0.2};
  const double h = 0.4;
  frame.kick(v, {}, {}, h);
  const double angle = std::atan2(v.y, v.x) - std::atan2(0.5, 1.0);
  EXPECT_NEAR(angle, -2.0 * std::atan(omega * h), 1e-15);
  EXPECT_NEAR(norm(v), std::sqrt(1.25 + 0.04), 1e-15);
  EXPECT_EQ(v.z, -0.2);
  // Self-adjoint: kick(-h) undoes kick(h).
  const Vec3 x{2.0, -1.0, 0.5}, a{0.3, 0.1, -0.7}, v0{0.2, 0.9, 0.1};
  Vec3 w = v0;
  frame.kick(w, x, a, h);
  frame.kick(w, x, a, -h);
  EXPECT_LT(norm(w - v0), 1e-15);
  // It solves v' = v + h F - h Omega x (v + v') (implicit midpoint for the Coriolis term).
  Vec3 u = v0;
  frame.kick(u, x, a, h);
  const Vec3 F = a + frame.centrifugal_acceleration(x);
  const Vec3 mid = (u + v0) * 0.5;
  const Vec3 residual = u - v0 - (F + frame.coriolis_acceleration(mid)) * h;
  EXPECT_LT(norm(residual), 1e-15);
  // and matches the exact solution of dv/dt = F - 2 Omega x v at fixed x to O(h^3):
  const auto exact = [&](double t) {  // rotate v0 - F_perp... solved in closed form
    const double c = std::cos(2 * omega * t), s = std::sin(2 * omega * t);
    // planar: v(t) = R(-2wt)(v0 - vd) + vd, vd = F x z / (2w) (drift velocity), z: v0z + F_z t
    const Vec3 vd{F.y / (2 * omega), -F.x / (2 * omega), 0.0};
    const Vec3 d = v0 - vd;
    return Vec3{c * d.x + s * d.y + vd.x, -s * d.x + c * d.y + vd.y, v0.z + F.z * t};
  };
  double previous = 0;
  for (double step : {0.1, 0.05, 0.025}) {
    Vec3 k = v0;
    frame.kick(k, x, a, step);
    const double err = norm(k - exact(step));
    if (previous > 0) {
      EXPECT_NEAR(previous / err, 8.0, 0.5) << "local error must be O(h^3)";
    }
    previous = err;
  }
}

TEST(RotatingFrame, StepIsTimeReversible) {
  const ZhaoBar potential = bar(0.1);
  const Rotating frame(kSlowBar);
  const double dt = 1000 * kYear;
  const Vec3 x0{300.0, 40.0, 10.0}, v0{-20.0, 150.0, 5.0};
  Vec3 x = x0, v = v0;
  for (int k = 0; k < 20000; ++k) kdk_step(frame, potential, x, v, dt);
  EXPECT_GT(norm(x - x0), 100.0);
  for (int k = 0; k < 20000; ++k) kdk_step(frame, potential, x, v, -dt);
  std::printf("[RotatingFrame] 20000 steps forward and back: |dx| = %.2e pc, |dv| = %.2e km/s\n", norm(x - x0),
              norm(v - v0));
  EXPECT_LT(norm(x - x0) / norm(x0), 1e-9);
  EXPECT_LT(norm(v - v0) / norm(v0), 1e-9);
}

// The module's step, seen through the change of variables of docs/physics.md, satisfies the
// symplectic condition M^T W M = W of the canonical rotating-frame Hamiltonian; the naive
// explicit Coriolis kick and the exact-angle rotation do not.
TEST(RotatingFrame, StepIsSymplecticUpToAChangeOfVariables) {
  const ZhaoBar potential = bar(0.1);
  // A large Omega dt (0.2) and a coarse step, so that the defects of the others are visible.
  const double omega = kUnits.from_km_per_s_per_kpc(400.0);
  const double dt = 0.2 / omega;
  const Vec3 x0{120.0, 35.0, 8.0}, v0{-30.0, 90.0, 4.0};
  const double ours = symplectic_defect(Rotating(omega), potential, omega, dt, x0, v0, true);
  const double ours_raw = symplectic_defect(Rotating(omega), potential, omega, dt, x0, v0, false);
  const double naive = symplectic_defect(NaiveCoriolis{omega}, potential, omega, dt, x0, v0, true);
  const double exact_angle = symplectic_defect(ExactRotation{omega}, potential, omega, dt, x0, v0, true);
  std::printf("[RotatingFrame] max |M^T W M - W| at Omega dt = 0.2: this kick %.1e (without the change of "
              "variables %.1e), naive Coriolis %.1e, exact-angle rotation %.1e\n",
              ours, ours_raw, naive, exact_angle);
  EXPECT_LT(ours, 1e-9);
  EXPECT_GT(naive, 1e-3);
  EXPECT_GT(exact_angle, 1e-5);
}

// b22 = 0, Omega = 0: a circular orbit at 100 pc keeps its radius to 1e-4 for
// 100 orbits with fixed 1000-yr steps (in the inertial frame and in a "rotating" one at rest).
TEST(RotatingFrame, CircularOrbitInAxisymmetricBar) {
  const ZhaoBar potential = bar(0.0);
  const double R = 100.0, vc = circular_speed(potential, R), period = 2 * kPi * R / vc, dt = 1000 * kYear;
  const long steps = std::lround(100 * period / dt);
  const auto run = [&](const auto& frame) {
    Vec3 x{R, 0, 0}, v{0, vc, 0};
    double worst = 0;
    for (long k = 0; k < steps; ++k) {
      kdk_step(frame, potential, x, v, dt);
      worst = std::max(worst, std::abs(norm(x) / R - 1.0));
    }
    return worst;
  };
  const double inertial = run(Inertial{}), still = run(Rotating(0.0));
  std::printf("[RotatingFrame] circular orbit at 100 pc (v_c = %.3f km/s, period %.3f Myr), %ld steps of "
              "1000 yr: max |r/R - 1| = %.2e (inertial), %.2e (rotating, Omega = 0)\n",
              vc, period * kUnits.time_s / (1e6 * gcturb::cgs::year), steps, inertial, still);
  EXPECT_LT(inertial, 1e-4);
  EXPECT_LT(still, 1e-4);
}

// b22 = 0 seen from a frame rotating at 40 km/s/kpc: the same circle, whose azimuth advances
// at Omega_c - Omega_bar.
TEST(RotatingFrame, CircularOrbitSeenFromRotatingFrame) {
  const ZhaoBar potential = bar(0.0);
  const Rotating frame(kSlowBar);
  const double R = 100.0, vc = circular_speed(potential, R), dt = 1000 * kYear;
  const double rate = vc / R - kSlowBar;  // apparent angular speed
  const long steps = std::lround(100 * 2 * kPi * R / vc / dt);
  Vec3 x{R, 0, 0}, v{0, rate * R, 0};
  double worst = 0, angle = 0, previous = 0;
  for (long k = 0; k < steps; ++k) {
    kdk_step(frame, potential, x, v, dt);
    worst = std::max(worst, std::abs(norm(x) / R - 1.0));
    const double a = std::atan2(x.y, x.x);
    double d = a - previous;
    if (d > kPi) d -= 2 * kPi;
    if (d < -kPi) d += 2 * kPi;
    angle += d;
    previous = a;
  }
  const double expected = rate * steps * dt;
  std::printf("[RotatingFrame] same orbit from the 40 km/s/kpc frame: max |r/R - 1| = %.2e, azimuth %.4f rad "
              "(expected %.4f, error %.1e rad)\n",
              worst, angle, expected, angle - expected);
  EXPECT_LT(worst, 1e-4);
  EXPECT_NEAR(angle, expected, 1e-3);
}

// Unit-test size: particles on x1-like orbits (and x2-like ones inside the
// ILR) in the rotating bar (b22 = 0.1, Omega = 40 km/s/kpc) keep E_J to 1e-5 over 5 bar
// rotations (768 Myr) with 1000-yr steps. The 1000-particle check is
// DISABLED_JacobiIntegralThousandParticles below.
TEST(RotatingFrame, JacobiIntegralInRotatingBar) {
  const ZhaoBar potential = bar(0.1);
  const Rotating frame(kSlowBar);
  const double dt = 1000 * kYear;
  const auto t0 = std::chrono::steady_clock::now();
  const Family x1 = family(potential, frame, dt, true, {400, 600, 800, 1000, 1200, 1400, 1600, 1800, 2000});
  const Family x2 = family(potential, frame, dt, false, {50, 100, 150, 200, 250, 300});
  const JacobiResult r = jacobi_run(frame, potential, frame, x1, x2, 8, 5.0, dt, 42);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[RotatingFrame] 8 particles (x1/x2-like), 5 rotations, 1000-yr steps: max |dE_J/E_J| = %.2e, "
              "max |dE_J|/v_c^2 = %.2e, drift first->last rotation %.1e, closest approach %.0f pc (%.2f s)\n",
              r.worst_relative, r.worst_per_v2, r.worst_drift, r.closest_approach, seconds);
  EXPECT_LT(r.worst_relative, 1e-5);
  // The same orbits with the Coriolis force as an explicit force drift out of tolerance.
  const JacobiResult naive = jacobi_run(NaiveCoriolis{kSlowBar}, potential, frame, x1, x2, 2, 5.0, dt, 42);
  std::printf("[RotatingFrame] the same with an explicit Coriolis kick: max |dE_J/E_J| = %.2e, drift %.1e\n",
              naive.worst_relative, naive.worst_drift);
  EXPECT_GT(naive.worst_relative, 1e-5);
}

// The same in full: 1000 particles, E_J checked every 4th step (its error oscillates on
// orbital times of >= 1000 steps); about 90 s on one core, shared out under mpirun. Run with
//   build/generic/tests/test_rotating_frame --gtest_also_run_disabled_tests --gtest_filter='*Thousand*'
TEST(RotatingFrame, DISABLED_JacobiIntegralThousandParticles) {
  const ZhaoBar potential = bar(0.1);
  const Rotating frame(kSlowBar);
  const double dt = 1000 * kYear;
  const auto t0 = std::chrono::steady_clock::now();
  const Family x1 = family(potential, frame, dt, true, {400, 500, 600, 700, 800, 900, 1000, 1100, 1200, 1300, 1400,
                                                        1500, 1600, 1700, 1800, 1900, 2000});
  const Family x2 = family(potential, frame, dt, false, {50, 75, 100, 125, 150, 175, 200, 225, 250, 275, 300});
  const JacobiResult r = jacobi_run(frame, potential, frame, x1, x2, 1000, 5.0, dt, 1000, 4);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[RotatingFrame] 1000 particles (x1/x2-like), 5 rotations, 1000-yr steps: max |dE_J/E_J| = %.2e, "
              "max |dE_J|/v_c^2 = %.2e, drift first->last rotation %.1e, closest approach %.0f pc (%.1f s)\n",
              r.worst_relative, r.worst_per_v2, r.worst_drift, r.closest_approach, seconds);
  EXPECT_LT(r.worst_relative, 1e-5);
}

TEST(RotatingFrame, FromParams) {
  const FakeParameters keys{{{"OmegaBar", 63.0}}};
  const Rotating fast = Rotating::from_params(keys, kUnits);
  // 63 km/s/kpc = 0.063 km/s/pc in pc, km/s units
  EXPECT_NEAR(fast.omega(), 0.063, 1e-15);
  FakeParameters bad{{{"OmegaBar", std::nan("")}}};
  try {
    (void)Rotating::from_params(bad, kUnits);
    ADD_FAILURE() << "a NaN OmegaBar was accepted";
  } catch (const gcturb::Error& e) {
    EXPECT_NE(std::string(e.what()).find("test.param:3: OmegaBar"), std::string::npos) << e.what();
  }
}
