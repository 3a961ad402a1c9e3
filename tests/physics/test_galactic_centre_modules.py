"""The galactic-centre modules through the whole program (the unit tests check the modules
alone): orbits in the Zhao bar and its rotating frame, around the SMBH + NSC, and the
artificial outflow's energy in the energy log.

Units: pc, Msun, km/s (time unit 0.978 Myr); steps of 1000 yr as in the thesis unless a test
says otherwise. The bar's orbits are compared with an independent model: the Zhao (1994) bar
written here from thesis eqs. 2.6-2.9 in spherical coordinates, integrated in the rotating frame
by scipy's DOP853. The SMBH + NSC circular speeds are checked against the analytic ones."""
import math
import os

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from support import run_gcturb, write_ics, write_parameters
from analysis import snapshot

PC_CM = 3.0856775814913673e18
MSUN_G = 1.98841e33
KM_S = 1e5
G_PC = 6.67430e-8 * MSUN_G / PC_CM / KM_S**2      # G in pc (km/s)^2 / Msun
MYR = 1e6 * 3.15576e7 / (PC_CM / KM_S)              # 1 Myr in code time
STEP = 1e-3 * MYR                                    # 1000 yr
UNITS = {"UnitLength_in_cm": PC_CM, "UnitMass_in_g": MSUN_G, "UnitVelocity_in_cm_per_s": KM_S,
         "GravityConstantInternal": 0}
OMEGA_BAR = 40.0 * 1e-3                              # 40 km/s/kpc in km/s/pc = 1 / code time
# Thesis §2.2.3 (alpha, b20, b22, rho0 in Msun/pc^3, r0 in pc) and the bar_orbits build's
# central point mass (BarBlackHoleMass, BarBlackHoleSoftening: 4e6 Msun, Plummer 0.05 pc).
# The runs set BarCoreRadius 0, so that the program's bar is eq. 2.7 itself.
ZHAO_BAR = dict(alpha=0.25, b20=0.3, b22=0.1, rho0=40.0, r0=100.0, m_bh=4e6, eps_bh=0.05)
# 250 test particles over 5 bar rotations in 2000-yr steps (384k steps, ~15 s); the orbits at
# 60-400 pc have periods of 2.5-16 Myr, so 1250 steps or more per orbit. GCTURB_JACOBI_PARTICLES
# overrides the count.
JACOBI_PARTICLES = int(os.environ.get("GCTURB_JACOBI_PARTICLES", "250"))
JACOBI_STEP = 2 * STEP


def accelerations(tmp_path, setup, pos, extra):
    """The program's acceleration and potential at `pos` (a run with TimeMax = TimeBegin)."""
    d = tmp_path / "probe"
    d.mkdir(exist_ok=True)
    n = len(pos)
    write_ics(d / "ics", pos, np.zeros((n, 3)), np.full(n, 1.0))
    params = write_parameters(d / "probe.param", {**UNITS, **extra, "InitCondFile": "ics.hdf5", "TimeMax": 0.0,
                                                  "OutputAcceleration": 1, "OutputPotential": 1})
    run_gcturb(params, setup=setup)
    with h5py.File(d / "out/snapshot_000.hdf5") as f:
        order = np.argsort(f["PartType1/ParticleIDs"][:])
        return f["PartType1/Acceleration"][:][order], f["PartType1/Potential"][:][order]


def run_orbits(d, setup, pos, vel, extra, t_max, snapshot_every, step=STEP):
    d.mkdir(exist_ok=True)
    write_ics(d / "ics", pos, vel, np.full(len(pos), 1.0))
    params = write_parameters(d / "orbits.param", {
        **UNITS, **extra, "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max),
        "MaxSizeTimestep": repr(step), "MinSizeTimestep": repr(step),
        "TimeBetSnapshot": repr(snapshot_every), "TimeOfFirstSnapshot": 0.0,
        "TimeBetStatistics": repr(snapshot_every), "OutputPotential": 1})
    run_gcturb(params, setup=setup, timeout=1800)
    snaps = []
    for path in sorted((d / "out").glob("snapshot_*.hdf5")):
        with h5py.File(path) as f:
            order = np.argsort(f["PartType1/ParticleIDs"][:])
            snaps.append((f["Header"].attrs["Time"], f["PartType1/Coordinates"][:][order],
                          f["PartType1/Velocities"][:][order], f["PartType1/Potential"][:][order]))
    return snaps


def zhao_bar_potential(pos, alpha, b20, b22, rho0, r0, m_bh, eps_bh):
    """Thesis eqs. 2.7-2.9, Phi = 4 pi G rho0 r0^2 (r/r0)^alpha P(theta, phi), in spherical
    coordinates on the bar (footnote 2: major axis x, z vertical), plus -G m_bh / sqrt(r^2 + eps^2)."""
    x, y, z = pos[..., 0], pos[..., 1], pos[..., 2]
    r = np.sqrt(x * x + y * y + z * z)
    cos_t, azimuth = z / r, np.arctan2(y, x)
    y_lm = -b20 * 0.5 * (3 * cos_t**2 - 1) + b22 * 3 * (1 - cos_t**2) * np.cos(2 * azimuth)   # eq. 2.9
    p_lm = 1 / (alpha * (1 + alpha)) - y_lm / ((2 - alpha) * (3 + alpha))                      # eq. 2.8
    return 4 * math.pi * G_PC * rho0 * r0**2 * (r / r0) ** alpha * p_lm - G_PC * m_bh / np.sqrt(r * r + eps_bh**2)


def zhao_bar_acceleration(pos, alpha, b20, b22, rho0, r0, m_bh, eps_bh):
    """-grad of zhao_bar_potential, from its derivatives in r, theta and phi:
    grad Phi = dPhi/dr e_r + (1/r) dPhi/dtheta e_theta + 1/(r sin theta) dPhi/dphi e_phi."""
    x, y, z = pos[..., 0], pos[..., 1], pos[..., 2]
    big_r = np.hypot(x, y)
    r = np.hypot(big_r, z)
    cos_t, sin_t = z / r, big_r / r
    azimuth = np.arctan2(y, x)
    cos_p, sin_p, cos_2p, sin_2p = np.cos(azimuth), np.sin(azimuth), np.cos(2 * azimuth), np.sin(2 * azimuth)
    y_lm = -b20 * 0.5 * (3 * cos_t**2 - 1) + b22 * 3 * sin_t**2 * cos_2p
    dy_dtheta = sin_t * cos_t * (3 * b20 + 6 * b22 * cos_2p)
    dy_dphi_over_sin_t = -6 * b22 * sin_t * sin_2p
    k = 1 / ((2 - alpha) * (3 + alpha))
    scale = 4 * math.pi * G_PC * rho0 * r0 ** (2 - alpha) * r ** (alpha - 1)   # Phi_bar / (r P)
    g_r = scale * alpha * (1 / (alpha * (1 + alpha)) - k * y_lm) + G_PC * m_bh * r / (r * r + eps_bh**2) ** 1.5
    g_theta = -scale * k * dy_dtheta
    g_phi = -scale * k * dy_dphi_over_sin_t
    acc = np.empty_like(pos)
    acc[..., 0] = -(g_r * sin_t * cos_p + g_theta * cos_t * cos_p - g_phi * sin_p)
    acc[..., 1] = -(g_r * sin_t * sin_p + g_theta * cos_t * sin_p + g_phi * cos_p)
    acc[..., 2] = -(g_r * cos_t - g_theta * sin_t)
    return acc


def rotating_bar_orbits(pos, vel, times, omega=OMEGA_BAR, bar=ZHAO_BAR):
    """Positions and velocities at `times` of dv/dt = -grad Phi + Omega^2 (x, y, 0) - 2 Omega x v
    (Omega along +z; thesis §2.2.3), by DOP853 at rtol 1e-10: its own error after one bar
    rotation is below 2e-5 of the radius (against rtol 1e-13), and below 1e-5 of the program's
    leapfrog error at the step of the test below, for every orbit."""
    n = len(pos)

    def rhs(_, w):
        x, v = w[: 3 * n].reshape(n, 3), w[3 * n:].reshape(n, 3)
        a = zhao_bar_acceleration(x, **bar)
        a[:, 0] += omega**2 * x[:, 0] + 2 * omega * v[:, 1]
        a[:, 1] += omega**2 * x[:, 1] - 2 * omega * v[:, 0]
        return np.concatenate([v.ravel(), a.ravel()])

    sol = solve_ivp(rhs, (times[0], times[-1]), np.concatenate([pos.ravel(), vel.ravel()]), method="DOP853",
                    t_eval=times, rtol=1e-10, atol=1e-8)
    assert sol.success, sol.message
    return sol.y[: 3 * n].T.reshape(-1, n, 3), sol.y[3 * n:].T.reshape(-1, n, 3)


def test_the_python_zhao_bar_reproduces_the_thesis_numbers():
    """The Python model itself, against what thesis §2.2.3 says of the bar: enclosed masses of
    1e9 and 7e9 Msun inside 200 and 1000 pc (by Gauss's law from the model's own acceleration,
    black hole excluded; the thesis gives one significant figure, so they must round to it),
    axis ratios 1 : 0.74 : 0.65 of the isodensity surface through (0, +-200 pc, 0) (density
    lap Phi / 4 pi G of the model's potential by finite differences; within 0.01, one unit of
    the thesis's last digit: the model gives 0.737 and 0.660), and the acceleration equal to
    -grad of the potential (central differences, 1e-7). A wrong sign in eq. 2.8 (thesis
    footnote 3) would put the long axis on y."""
    bar = {**ZHAO_BAR, "m_bh": 0.0}
    # Gauss: 4 pi G M(<r) = r^2 * (the inward pull integrated over the solid angle).
    nodes, weights = np.polynomial.legendre.leggauss(24)
    azimuths = np.linspace(0, 2 * math.pi, 48, endpoint=False)
    cos_t, phi = np.meshgrid(nodes, azimuths, indexing="ij")
    unit = np.stack([np.sqrt(1 - cos_t**2) * np.cos(phi), np.sqrt(1 - cos_t**2) * np.sin(phi), cos_t], axis=-1)
    masses = []
    for radius in (200.0, 1000.0):
        pull = -(zhao_bar_acceleration(radius * unit, **bar) * unit).sum(axis=-1)
        flux = (weights[:, None] * pull).sum() * (2 * math.pi / len(azimuths))
        masses.append(radius**2 * flux / (4 * math.pi * G_PC))
    print(f"M(<200 pc) = {masses[0]:.4g} Msun, M(<1 kpc) = {masses[1]:.4g} Msun")
    assert f"{masses[0]:.0e}" == "1e+09" and f"{masses[1]:.0e}" == "7e+09"

    def density(pos, h=0.5):
        lap = sum(zhao_bar_potential(pos + h * e, **bar) + zhao_bar_potential(pos - h * e, **bar) for e in np.eye(3))
        return (lap - 6 * zhao_bar_potential(pos, **bar)) / h**2 / (4 * math.pi * G_PC)

    level = density(np.array([0.0, 200.0, 0.0]))
    assert density(np.array([0.0, -200.0, 0.0])) == pytest.approx(level, rel=1e-9)
    extent = [brentq(lambda s: density(s * e) - level, 50.0, 800.0) for e in np.eye(3)]
    ratios = np.array(extent) / extent[0]
    print("isodensity axis ratios x : y : z through y = 200 pc:", ratios)
    assert extent[1] == pytest.approx(200.0, rel=1e-6)
    assert np.abs(ratios - [1.0, 0.74, 0.65]).max() < 0.01

    rng = np.random.default_rng(1)
    pos = rng.uniform(-400, 400, (20, 3))
    h = 1e-3
    grad = np.stack([zhao_bar_potential(pos + h * e, **ZHAO_BAR) - zhao_bar_potential(pos - h * e, **ZHAO_BAR)
                     for e in np.eye(3)], axis=-1) / (2 * h)
    acc = zhao_bar_acceleration(pos, **ZHAO_BAR)
    assert np.abs(acc + grad).max() < 1e-7 * np.abs(acc).max()


def test_circular_orbit_in_the_axisymmetric_bar_stays_circular(tmp_path):
    """Started at the circular speed of the Python model (b22 = 0, no rotation), the program's
    orbit must stay on its circle: a program whose monopole (rho0, r0, alpha, G, the point
    mass) differed from eqs. 2.7-2.8 by delta in force would swing in radius by about delta."""
    extra = {"BarB22": 0.0, "OmegaBar": 0.0, "BarCoreRadius": 0.0}
    pos = np.array([[100.0, 0.0, 0.0]])
    acc = zhao_bar_acceleration(pos, **{**ZHAO_BAR, "b22": 0.0})
    v_circ = math.sqrt(100.0 * -acc[0, 0])
    period = 2 * math.pi * 100.0 / v_circ
    snaps = run_orbits(tmp_path / "run", "bar_orbits", pos, np.array([[0.0, v_circ, 0.0]]), extra,
                       100 * period, period)
    radii = np.array([np.linalg.norm(p[0]) for _, p, _, _ in snaps])
    print(f"v_circ(100 pc) = {v_circ:.6f} km/s, period {period / MYR:.4f} Myr; "
          f"radius over 100 orbits within {np.abs(radii / 100 - 1).max():.3g}")
    assert len(snaps) == 101
    assert np.abs(radii / 100.0 - 1).max() < 1e-4


def bar_orbit_initial_conditions(n=32, seed=3):
    """Radii 30-500 pc (inner Lindblad resonance ~1 kpc, corotation ~5 kpc: regular orbits),
    random azimuths, every second particle up to 10% of its radius off the plane and every
    third with v_z = 3 km/s; the model's spherical circular speed (monopole + point mass) along
    the azimuth in the inertial frame, i.e. v - Omega x x in the bar's frame."""
    rng = np.random.default_rng(seed)
    r = np.geomspace(30.0, 500.0, n)
    phi = rng.uniform(0, 2 * math.pi, n)
    z = np.where(np.arange(n) % 2 == 1, rng.uniform(-0.1, 0.1, n) * r, 0.0)
    pos = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    radius = np.linalg.norm(pos, axis=1)
    v_circ = np.sqrt(-(zhao_bar_acceleration(pos, **ZHAO_BAR) * pos).sum(axis=1))
    vel = v_circ[:, None] * np.stack([-np.sin(phi), np.cos(phi), np.zeros(n)], axis=1)
    vel -= OMEGA_BAR * np.stack([-pos[:, 1], pos[:, 0], np.zeros(n)], axis=1)
    vel[:, 2] = np.where(np.arange(n) % 3 == 0, 3.0, 0.0)
    return pos, vel, v_circ / radius


def test_orbits_in_the_rotating_bar_follow_an_independent_integrator(tmp_path):
    """32 test particles in the thesis's rotating bar (b22 = 0.1, Omega_bar = 40 km/s/kpc, the
    4e6 Msun point mass) over one bar rotation, 2 pi / Omega_bar = 153.6 Myr, against
    rotating_bar_orbits (the model written from eqs. 2.6-2.9) at 8 output times.

    The program's KDK leapfrog (second order, symplectic) makes a phase error on these regular,
    near-circular orbits that grows like c (omega dt)^2 omega t (omega = v_circ / r): measured
    c <= 0.091 in position (|dx| / r) and <= 0.10 in velocity (|dv| / v_circ), the same at 2048,
    4096, 8192 and 16384 steps per rotation (pure dt^2: no chaotic orbit among them). The
    tolerance is c < 0.3. 8192 steps keep the innermost orbit's error (96 orbits at 30 pc,
    |dx| / r = 0.2) in that dt^2 regime, so the inner orbits are checked only at that level;
    the outer ones carry the test (beyond 100 pc |dx| / r < 5e-3). A Coriolis force of the wrong
    sign gives c = 7e3, no centrifugal force 5e2, the bar's long axis on y (b22 < 0) 4e3,
    Omega_bar 2.9% too fast (the frame turns 0.18 rad too far in one rotation) 2e2, no central
    point mass 44. About 10 s of CPU, most of it the DOP853 reference."""
    pos, vel, omega_circ = bar_orbit_initial_conditions()
    steps = 8192
    step = 2 * math.pi / OMEGA_BAR / steps
    snaps = run_orbits(tmp_path / "run", "bar_orbits", pos, vel, {"OmegaBar": 40.0, "BarCoreRadius": 0.0},
                       steps * step, steps * step / 8, step=step)
    times = np.array([t for t, _, _, _ in snaps])
    assert len(snaps) == 9 and times[-1] == pytest.approx(2 * math.pi / OMEGA_BAR)
    ref_pos, ref_vel = rotating_bar_orbits(pos, vel, times)
    radius = np.linalg.norm(pos, axis=1)
    # per snapshot and particle: the leapfrog's expected phase-error scale
    scale = (omega_circ * step) ** 2 * omega_circ * times[1:, None]
    dx = np.array([np.linalg.norm(p - q, axis=1) for (_, p, _, _), q in zip(snaps[1:], ref_pos[1:])]) / radius
    dv = np.array([np.linalg.norm(v - w, axis=1) for (_, _, v, _), w in zip(snaps[1:], ref_vel[1:])])
    dv /= omega_circ * radius
    c_x, c_v = (dx / scale).max(), (dv / scale).max()
    outer = radius > 100.0
    print(f"{len(pos)} orbits, {steps} steps of {step / MYR * 1e3:.2f} kyr: |dx|/r after one rotation "
          f"{dx[-1].min():.2g}..{dx[-1].max():.2g} (beyond 100 pc at most {dx[-1][outer].max():.2g}); "
          f"c = |dx|/r / ((omega dt)^2 omega t) <= {c_x:.3g}, for |dv|/v_circ {c_v:.3g}")
    assert c_x < 0.3 and c_v < 0.3


def test_jacobi_integral_in_the_rotating_bar(tmp_path):
    """E_J = v^2/2 + Phi - Omega^2 R^2 / 2, with the program's own Phi (its Potential block) and
    Omega = 40 km/s/kpc from here, conserved to 1e-5 over 5 bar rotations (measured: 7.1e-7 with
    the 2000-yr step, 2.2e-7 with 1000 yr and 1000 particles: the leapfrog's second order).

    It catches a force that is not -grad of the program's potential, a centrifugal term that is
    missing (9e-4 with 20 particles) or does not match Omega_bar (2.9% off: 5e-5), and secular
    drift of the integrator. It cannot catch a Coriolis force of either sign or size (it does no
    work), nor a wrong potential whose force is its exact gradient (b22 of the wrong sign, a
    wrong rho0 or alpha): E_J of that potential is conserved as well. The comparison with an
    independent integrator (test_orbits_in_the_rotating_bar_follow_an_independent_integrator) does."""
    omega_bar = 40.0 * 1e-3                      # km/s/kpc -> km/s/pc = 1/code time
    extra = {"OmegaBar": 40.0}
    rng = np.random.default_rng(5)
    n = JACOBI_PARTICLES
    r = rng.uniform(60.0, 400.0, n)
    phi = rng.uniform(0, 2 * math.pi, n)
    pos = np.stack([r * np.cos(phi), r * np.sin(phi), rng.normal(0, 2.0, n)], axis=1)
    acc, _ = accelerations(tmp_path, "bar_orbits", pos, extra)
    # x1-like: tangential at the local circular speed of the radial force, in the bar's frame.
    radial = -(acc[:, 0] * pos[:, 0] + acc[:, 1] * pos[:, 1]) / r
    v_circ = np.sqrt(r * radial)
    tangent = np.stack([-np.sin(phi), np.cos(phi), np.zeros(n)], axis=1)
    vel = v_circ[:, None] * tangent - omega_bar * np.stack([-pos[:, 1], pos[:, 0], np.zeros(n)], axis=1)
    rotation = 2 * math.pi / omega_bar
    snaps = run_orbits(tmp_path / "run", "bar_orbits", pos, vel, extra, 5 * rotation, rotation / 4, step=JACOBI_STEP)

    def jacobi(p, v, potential):
        return 0.5 * (v**2).sum(axis=1) + potential - 0.5 * omega_bar**2 * (p[:, 0] ** 2 + p[:, 1] ** 2)

    e0 = jacobi(*snaps[0][1:])
    worst = max(np.abs(jacobi(p, v, u) / e0 - 1).max() for _, p, v, u in snaps[1:])
    print(f"{n} particles, 5 bar rotations ({5 * rotation / MYR:.0f} Myr): worst relative change of E_J {worst:.3g}")
    assert snaps[-1][0] == pytest.approx(5 * rotation)
    assert worst < 1e-5


def nsc_circular_speed(r, m_bh=4e6, eps=0.01, v_c=98.6, r_c=2.0):
    """Thesis eq. 4.1-4.3, with the module's Plummer softening of the black hole."""
    return np.sqrt(G_PC * m_bh * r**2 / (r**2 + eps**2) ** 1.5 + v_c**2 * r**2 / (r_c**2 + r**2))


def test_circular_orbits_around_the_smbh_and_nsc(tmp_path):
    radii = np.array([1.5, 3.0, 4.5])
    pos = np.stack([radii, np.zeros(3), np.zeros(3)], axis=1)
    acc, _ = accelerations(tmp_path, "nsc_orbits", pos, {})
    v_program = np.sqrt(radii * -acc[:, 0])
    v_analytic = nsc_circular_speed(radii)
    print("circular speeds (km/s):", v_program, "analytic:", v_analytic)
    assert np.abs(v_program / v_analytic - 1).max() < 1e-6
    periods = 2 * math.pi * radii / v_analytic
    step = periods[0] / 1000  # 1000 steps per orbit of the innermost
    snaps = run_orbits(tmp_path / "run", "nsc_orbits", pos, np.stack([np.zeros(3), v_analytic, np.zeros(3)], axis=1),
                       {}, 100 * periods[-1], periods[-1], step=step)
    r_t = np.array([np.linalg.norm(p, axis=1) for _, p, _, _ in snaps])
    change = np.abs(r_t / radii - 1).max(axis=0)
    print("steps per orbit:", periods / step, "largest radius change over 100 orbits of the outer one:", change)
    assert np.all(change < 1e-4)


MU_MP = 2.0 * 1.67262192369e-24                     # g, mu = 2
OUTFLOW_DENSITIES = np.array([40.0, 5.0, 1000.0, 40.0, 10.0])  # cm^-3, of the five near R_out
OUTFLOW_RADII = np.array([1.0, 1.0, 0.5, 2.0, 1.2])                 # pc


def write_outflow_ics(path):
    """Five gas particles inside and outside R_out = 1.5 pc, at rest on the x axis, and 35 more
    1 kpc away (outside R_out, beyond every h of the five) that make up the gas count DesNumNgb
    40 needs (the run refuses DesNumNgb above it)."""
    radii = OUTFLOW_RADII
    pos = np.stack([radii, np.zeros(5), np.zeros(5)], axis=1)
    rho_code = OUTFLOW_DENSITIES * MU_MP / (MSUN_G / PC_CM**3)
    far = np.array([0.0, 1000.0, 0.0]) + np.random.default_rng(4).uniform(-1, 1, (35, 3))
    pos, rho_code = np.concatenate([pos, far]), np.concatenate([rho_code, np.full(len(far), rho_code[1])])
    n = len(pos)
    ids = np.arange(1, n + 1, dtype=np.uint32)
    parts = {0: dict(Coordinates=pos, Velocities=np.zeros((n, 3)), Masses=np.full(n, 2.0), ParticleIDs=ids,
                     InternalEnergy=np.full(n, 0.1), Density=rho_code, SmoothingLength=np.full(n, 0.1))}
    snapshot.write_snapshot(str(path), parts, fmt=3, double_precision=True)



@pytest.mark.parametrize("threshold", [10.0, 100.0])
def test_outflow_speed_and_energy_in_the_log(tmp_path, threshold):
    """The gas of write_outflow_ics: one step, then each particle's velocity change is
    compared with eq. 4.7 by hand. DesNumNgb 40 is what the five reach among themselves (at
    most 5 x 10.7). The SPH densities of the four inside R_out come out at 14 to 91 cm^-3, so
    n_0 = 10 (the thesis's) kicks them all and n_0 = 100 none."""
    radii = OUTFLOW_RADII
    write_outflow_ics(tmp_path / "ics")
    dt = 1e-9  # so short that the potential's kick is negligible beside the outflow's
    params = write_parameters(tmp_path / "outflow.param", {
        **UNITS, "InitCondFile": "ics.hdf5", "TimeMax": repr(dt), "MaxSizeTimestep": repr(dt),
        "MinSizeTimestep": repr(dt), "TimeBetSnapshot": repr(dt), "TimeOfFirstSnapshot": repr(dt),
        "OutflowThresholdDensity": threshold, "DesNumNgb": 40})
    run_gcturb(params, setup="nsc_orbits")
    _, out = snapshot.read_snapshot(str(tmp_path / "out/snapshot_000"))
    order = np.argsort(out[0]["ParticleIDs"])[:5]  # the five near R_out
    vx = out[0]["Velocities"][order][:, 0]
    v_esc = math.sqrt(2) * nsc_circular_speed(radii)
    # With SPH in the loop the outflow sees the SPH density of the step (the snapshot's Density
    # block), not the ICs'; the SPH kick over dt = 1e-9 is far below the tolerance.
    n_per_cm3 = out[0]["Density"][order] * (MSUN_G / PC_CM**3) / MU_MP
    kicked = (radii < 1.5) & (n_per_cm3 >= threshold)
    expected = np.where(kicked, 0.15 * np.sqrt(threshold / n_per_cm3) * v_esc, 0.0)
    print("number densities (cm^-3):", n_per_cm3, "outflow speeds (km/s):", vx, "by hand:", expected)
    assert kicked.sum() == (4 if threshold == 10.0 else 0)  # both sides of the threshold are exercised
    gravity_kick = nsc_circular_speed(radii) ** 2 / radii * dt
    assert np.allclose(vx + gravity_kick, expected, rtol=1e-9, atol=1e-9)
    assert vx[3] < 0  # outside R_out: only gravity's pull
    energy = np.loadtxt(tmp_path / "out/energy.txt", ndmin=2)
    # The outflow acts after the closing kick, on v = -gravity_kick (radial).
    injected = 0.5 * 2.0 * ((expected - gravity_kick) ** 2 - gravity_kick**2).sum()
    print(f"outflow energy in the log {energy[-1, 30]:.10g}, by hand {injected:.10g}")
    assert energy[-1, 30] == pytest.approx(injected, rel=1e-9)


def test_outflow_with_individual_steps_acts_every_source_timestep(tmp_path):
    """With individual time steps the outflow acts at every tick of SourceTimestep, inside the
    particles' steps (docs/physics.md, "Sources with individual time steps"): the gas of
    write_outflow_ics in one step of 8 x SourceTimestep (MaxSizeTimestep; the potential and
    Courant criteria allow far more) ends with the velocities and the outflow energy of 8
    fixed steps of SourceTimestep, each kicked by eq. 4.7 (its speed adds: the outflow's
    strength scales with 1/SourceTimestep). Tolerances: the two integrate the same gravity and
    SPH forces differently (one force computation against eight; the viscosity grows with the
    outflow's speeds), which moves a velocity by at most 5e-5 km/s here (the particle outside
    R_out, which only they move) and the outflow energy by ~1e-6 of itself; one outflow tick
    more or fewer moves the kicked particles by 10-34 km/s and the energy by an eighth."""
    write_outflow_ics(tmp_path / "ics")
    dt = 1e-9
    runs = {"fixed": {"MaxSizeTimestep": repr(dt), "MinSizeTimestep": repr(dt)},
            "individual": {"IndividualTimesteps": 1, "MaxSizeTimestep": repr(8 * dt), "MinSizeTimestep": 0,
                           "SourceTimestep": repr(dt)}}
    result = {}
    for name, keys in runs.items():
        d = tmp_path / name
        d.mkdir()
        params = write_parameters(d / "outflow.param", {
            **UNITS, **keys, "InitCondFile": str(tmp_path / "ics.hdf5"), "TimeMax": repr(8 * dt),
            "TimeBetSnapshot": repr(8 * dt), "TimeOfFirstSnapshot": repr(8 * dt), "DesNumNgb": 40})
        run_gcturb(params, setup="nsc_orbits")
        _, out = snapshot.read_snapshot(str(d / "out/snapshot_000"))
        order = np.argsort(out[0]["ParticleIDs"])[:5]
        energy = np.loadtxt(d / "out/energy.txt", ndmin=2)
        result[name] = (out[0]["Velocities"][order][:, 0], energy[-1, 30])
    (v_fixed, e_fixed), (v_ind, e_ind) = result["fixed"], result["individual"]
    print("final vx fixed:", v_fixed, "individual:", v_ind, "outflow energy:", e_fixed, e_ind)
    assert v_fixed[0] > 4 * 0.15 * math.sqrt(10 / 40) * math.sqrt(2) * nsc_circular_speed(1.0)  # kicked 8 times
    assert np.allclose(v_ind, v_fixed, rtol=0, atol=1e-4)
    assert e_ind == pytest.approx(e_fixed, rel=1e-5)
