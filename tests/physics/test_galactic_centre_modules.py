"""Issue 5, acceptance 3-5, through the whole program (the unit tests check the modules
alone): orbits in the Zhao bar and its rotating frame, around the SMBH + NSC, and the
artificial outflow's energy in the energy log.

Units: pc, Msun, km/s (time unit 0.978 Myr); steps of 1000 yr as in the thesis. Circular
speeds come from the program's own accelerations (a run with TimeMax = TimeBegin writes them),
not from a separate formula; the SMBH + NSC speeds are then checked against the analytic ones."""
import math
import os

import h5py
import numpy as np
import pytest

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
# 1000 test particles over 5 bar rotations (768k steps) take under a minute here;
# GCTURB_JACOBI_PARTICLES overrides.
JACOBI_PARTICLES = int(os.environ.get("GCTURB_JACOBI_PARTICLES", "1000"))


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


def test_circular_orbit_in_the_axisymmetric_bar_stays_circular(tmp_path):
    extra = {"BarB22": 0.0, "OmegaBar": 0.0}
    pos = np.array([[100.0, 0.0, 0.0]])
    acc, _ = accelerations(tmp_path, "bar_orbits", pos, extra)
    v_circ = math.sqrt(100.0 * -acc[0, 0])
    period = 2 * math.pi * 100.0 / v_circ
    snaps = run_orbits(tmp_path / "run", "bar_orbits", pos, np.array([[0.0, v_circ, 0.0]]), extra,
                       100 * period, period)
    radii = np.array([np.linalg.norm(p[0]) for _, p, _, _ in snaps])
    print(f"v_circ(100 pc) = {v_circ:.6f} km/s, period {period / MYR:.4f} Myr; "
          f"radius over 100 orbits within {np.abs(radii / 100 - 1).max():.3g}")
    assert len(snaps) == 101
    assert np.abs(radii / 100.0 - 1).max() < 1e-4


def test_jacobi_integral_in_the_rotating_bar(tmp_path):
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
    snaps = run_orbits(tmp_path / "run", "bar_orbits", pos, vel, extra, 5 * rotation, rotation / 4)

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


@pytest.mark.parametrize("threshold", [10.0, 30.0])
def test_outflow_speed_and_energy_in_the_log(tmp_path, threshold):
    """Gas inside and outside R_out = 1.5 pc: one step, then each particle's velocity change is
    compared with eq. 4.7 by hand. The SPH densities of these few particles come out near
    17 cm^-3, so n_0 = 10 (the thesis's) kicks the particles inside R_out and n_0 = 30 none."""
    n_per_cm3 = np.array([40.0, 5.0, 1000.0, 40.0, 10.0])
    radii = np.array([1.0, 1.0, 0.5, 2.0, 1.2])
    pos = np.stack([radii, np.zeros(5), np.zeros(5)], axis=1)
    mu_mp = 2.0 * 1.67262192369e-24
    rho_code = n_per_cm3 * mu_mp / (MSUN_G / PC_CM**3)
    ids = np.arange(1, 6, dtype=np.uint32)
    parts = {0: dict(Coordinates=pos, Velocities=np.zeros((5, 3)), Masses=np.full(5, 2.0), ParticleIDs=ids,
                     InternalEnergy=np.full(5, 0.1), Density=rho_code, SmoothingLength=np.full(5, 0.1))}
    snapshot.write_snapshot(str(tmp_path / "ics"), parts, fmt=3, double_precision=True)
    dt = 1e-9  # so short that the potential's kick is negligible beside the outflow's
    params = write_parameters(tmp_path / "outflow.param", {
        **UNITS, "InitCondFile": "ics.hdf5", "TimeMax": repr(dt), "MaxSizeTimestep": repr(dt),
        "MinSizeTimestep": repr(dt), "TimeBetSnapshot": repr(dt), "TimeOfFirstSnapshot": repr(dt),
        "OutflowThresholdDensity": threshold})
    run_gcturb(params, setup="nsc_orbits")
    _, out = snapshot.read_snapshot(str(tmp_path / "out/snapshot_000"))
    order = np.argsort(out[0]["ParticleIDs"])
    vx = out[0]["Velocities"][order][:, 0]
    v_esc = math.sqrt(2) * nsc_circular_speed(radii)
    # With SPH in the loop the outflow sees the SPH density of the step (the snapshot's Density
    # block), not the ICs' (for 5 particles, each at the largest useful h); the SPH kick over
    # dt = 1e-9 is far below the tolerance.
    n_per_cm3 = out[0]["Density"][order] * (MSUN_G / PC_CM**3) / mu_mp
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
