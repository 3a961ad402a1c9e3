"""A two-body Kepler orbit (e = 0.5) for 100 orbits with fixed steps.

Energy is kept to 1e-5, and the orbit precesses at the rate of the kick-drift-kick leapfrog
itself: the same integration done independently here in Python (the scheme written out
by hand) gives the same apsidal precession to 1%, and halving the step quarters it (a
second-order integrator's error)."""
import math

import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.two_body import kepler_pair

E = 0.5
ORBITS = 100
STEPS_PER_ORBIT = 4000


def reference_kdk(pos, vel, mass, dt, steps):
    """Kick-drift-kick leapfrog of two point masses, G = 1, in plain Python floats."""
    (x1, y1, z1), (x2, y2, z2) = pos
    (u1, v1, w1), (u2, v2, w2) = vel
    m1, m2 = mass

    def acc(x1, y1, z1, x2, y2, z2):
        dx, dy, dz = x1 - x2, y1 - y2, z1 - z2
        r3 = (dx * dx + dy * dy + dz * dz) ** 1.5
        return -m2 * dx / r3, -m2 * dy / r3, -m2 * dz / r3, m1 * dx / r3, m1 * dy / r3, m1 * dz / r3

    a = acc(x1, y1, z1, x2, y2, z2)
    h = 0.5 * dt
    for _ in range(steps):
        u1 += h * a[0]; v1 += h * a[1]; w1 += h * a[2]; u2 += h * a[3]; v2 += h * a[4]; w2 += h * a[5]
        x1 += dt * u1; y1 += dt * v1; z1 += dt * w1; x2 += dt * u2; y2 += dt * v2; z2 += dt * w2
        a = acc(x1, y1, z1, x2, y2, z2)
        u1 += h * a[0]; v1 += h * a[1]; w1 += h * a[2]; u2 += h * a[3]; v2 += h * a[4]; w2 += h * a[5]
    return np.array([[x1, y1, z1], [x2, y2, z2]]), np.array([[u1, v1, w1], [u2, v2, w2]])


def periapsis_angle(pos, vel, mass):
    """Direction of the Runge-Lenz vector of the relative orbit (G M = 1)."""
    r = pos[1] - pos[0]
    v = vel[1] - vel[0]
    gm = mass.sum()
    ecc = np.cross(v, np.cross(r, v)) / gm - r / np.linalg.norm(r)
    return math.atan2(ecc[1], ecc[0])


def run_orbit(tmp_path, steps_per_orbit, orbits):
    pos, vel, mass = kepler_pair(E)
    write_ics(tmp_path / "ics", pos, vel, mass)
    period = 2 * math.pi
    dt = period / steps_per_orbit
    params = write_parameters(tmp_path / "kepler.param", {
        "InitCondFile": "ics.hdf5",
        "TimeMax": repr(orbits * period),
        "MaxSizeTimestep": repr(dt), "MinSizeTimestep": repr(dt),
        "TimeBetSnapshot": repr(orbits * period), "TimeOfFirstSnapshot": repr(orbits * period),
        "TimeBetStatistics": repr(period / 50), "GravitySolver": "direct",
    })
    run_gcturb(params)
    with h5py.File(tmp_path / "out/snapshot_000.hdf5") as f:
        order = np.argsort(f["PartType1/ParticleIDs"][:])
        end_pos = f["PartType1/Coordinates"][:][order]
        end_vel = f["PartType1/Velocities"][:][order]
    energy = np.loadtxt(tmp_path / "out/energy.txt")
    return (pos, vel, mass), (end_pos, end_vel), energy, dt


@pytest.fixture(scope="module")
def fine_run(tmp_path_factory):
    return run_orbit(tmp_path_factory.mktemp("kepler"), STEPS_PER_ORBIT, ORBITS)


def test_energy_kept_to_1e5(fine_run):
    _, _, energy, _ = fine_run
    total = energy[:, 2] + energy[:, 3]
    assert energy.shape[1] == 34, "energy.txt: Gadget-2's 28 columns + gcturb's 6 (docs/formats.md)"
    assert energy.shape[0] >= 50 * ORBITS
    drift = np.abs(total / total[0] - 1).max()
    print(f"max relative energy error over {ORBITS} orbits: {drift:.3g}")
    assert drift < 1e-5


def test_precession_is_the_leapfrogs(fine_run):
    (pos, vel, mass), (end_pos, end_vel), _, dt = fine_run
    ref_pos, ref_vel = reference_kdk(pos, vel, mass, dt, STEPS_PER_ORBIT * ORBITS)
    start = periapsis_angle(pos, vel, mass)
    ours = periapsis_angle(end_pos, end_vel, mass) - start
    theirs = periapsis_angle(ref_pos, ref_vel, mass) - start
    print(f"precession over {ORBITS} orbits: gcturb {ours:.6g} rad, reference leapfrog {theirs:.6g} rad")
    assert abs(ours - theirs) <= 0.01 * abs(theirs)
    assert abs(ours) < 1e-2, "a leapfrog at 4000 steps per orbit precesses far less than 0.01 rad in 100 orbits"
    # Same integrator: the phase along the orbit agrees too.
    assert np.abs(end_pos - ref_pos).max() < 1e-6


def test_precession_is_second_order(fine_run, tmp_path):
    (pos, vel, mass), (end_pos, end_vel), _, _ = fine_run
    (_, _, _), (coarse_pos, coarse_vel), _, _ = run_orbit(tmp_path, STEPS_PER_ORBIT // 2, ORBITS)
    start = periapsis_angle(pos, vel, mass)
    fine = periapsis_angle(end_pos, end_vel, mass) - start
    coarse = periapsis_angle(coarse_pos, coarse_vel, mass) - start
    print(f"precession ratio for dt x 2: {coarse / fine:.4f} (4 for a second-order scheme)")
    assert coarse / fine == pytest.approx(4.0, rel=0.02)
