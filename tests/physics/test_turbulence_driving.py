"""The turbulence driving (the energy of each injection, the cube assignment) through the
whole program (SETUP=driven: DRIVING=1, no gravity): the unit tests check the injector alone.
SPH runs (it computes the densities F(rho) uses) but exerts no force: pressureless gas (u = 0,
so P = A rho^gamma = 0) without artificial viscosity (ArtBulkViscConst 0), so velocities
change only at injections.

A 2x2x2 tiling of unit cubes centred on the origin, 300 gas particles inside it and 40
outside, unequal masses, random velocities with a kinetic energy comparable to TurbEnergyIn
(so the cross term b of the energy equation matters), a library file written by
gcturb-cubes, fixed steps, TurbStepsBetweenInjections 2: injections after steps 2, 4, 6 and
8, a snapshot after every step (with the SPH densities the kick used).

From the snapshots alone (independently of the program's own log) the test finds, for every
injection and cube, the library member whose trilinear field I reproduces the kick
dv = c F(rho) I(x) (thesis eq. 4.4), and checks
- the kinetic energy added per injection is TurbEnergyIn to 1e-9 relative (the exact mode's
  promise; the program sums in double with compensation, the test with math.fsum), for each
  F and both signs, on 1, 2 and 4 ranks, and the velocities agree across rank counts;
- c is one number per injection, +A then -A alternately (A from the log, 11 digits);
- particles outside the tiling, and everything between injections, keep their velocities
  bit for bit; with TurbActiveCubes 2, only the particles of 2 cubes are kicked;
- the cubes' members are re-drawn at every injection."""
import math

import h5py
import numpy as np
import pytest

from support import run_gcturb, write_parameters
from driven_setup import write_gas, write_library

CUBES = 2            # per axis
LIBRARY_CUBES, POINTS = 4, 16
STEP, STEPS, EVERY = 0.01, 8, 2
ENERGY = 1.0         # TurbEnergyIn, erg = code energy (cgs units)
G = 1.0              # GravityConstantInternal (F = sqrt(G rho))


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("driven")
    # the tiling is [-1, 1)^3; outside particles 1.1-2 from the centre along one axis
    gas = write_gas(d, seed=6, half=np.ones(3), beyond=(1.1, 2), speed=0.05)
    cubes = write_library(d / "cubes.hdf5", LIBRARY_CUBES, POINTS, seed=7)
    return d, gas, cubes


def run(d, name, ranks, extra):
    w = d / name
    w.mkdir()
    (w / "ics.hdf5").symlink_to(d / "ics.hdf5")
    params = write_parameters(w / "driven.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(STEPS * STEP), "MaxSizeTimestep": repr(STEP),
        "MinSizeTimestep": repr(STEP), "TimeBetSnapshot": repr(STEP), "TimeBetStatistics": repr(STEP),
        "TurbEnergyIn": repr(ENERGY), "TurbStepsBetweenInjections": EVERY, "TurbCubeSize": 1.0,
        "TurbCubesX": CUBES, "TurbCubesY": CUBES, "TurbCubesZ": CUBES, "TurbLibraryFile": str(d / "cubes.hdf5"),
        "TurbSeed": 11, "ArtBulkViscConst": 0.0, "DesNumNgb": 32, **extra})
    run_gcturb(params, ranks=ranks, setup="driven", timeout=300)
    snaps = []
    for k in range(STEPS + 1):
        with h5py.File(w / f"out/snapshot_{k:03d}.hdf5") as f:
            g = f["PartType0"]
            order = np.argsort(g["ParticleIDs"][:])
            snaps.append((g["Coordinates"][:][order], g["Velocities"][:][order], g["Density"][:][order]))
    log = np.loadtxt(w / "out/turb.txt", ndmin=2)
    return snaps, log


def trilinear(cube, pos):
    """The library's field at positions in the 2x2x2 tiling: point j at j/n of a cube,
    periodic wrap (turbulence/cube_tiling.hpp)."""
    n = cube.shape[0]
    s = (pos - np.floor(pos)) * n       # cells of side 1 start at integers
    j0 = np.floor(s).astype(int)
    t = s - j0
    j1 = (j0 + 1) % n
    out = np.zeros_like(pos)
    for a in (0, 1):
        for b in (0, 1):
            for c in (0, 1):
                w = ((t[:, 0] if a else 1 - t[:, 0]) * (t[:, 1] if b else 1 - t[:, 1]) *
                     (t[:, 2] if c else 1 - t[:, 2]))
                ix, iy, iz = (j1 if a else j0)[:, 0], (j1 if b else j0)[:, 1], (j1 if c else j0)[:, 2]
                out += w[:, None] * cube[ix, iy, iz]
    return out


def density_factor(code, rho):
    return {0: np.ones_like(rho), 1: np.sqrt(G * rho), 2: rho ** -0.25}[code]


def kinetic_change(m, v0, v1):
    return math.fsum(0.5 * m * np.einsum("ij,ij->i", v1 - v0, v1 + v0))


def analyse(gas, cubes, snaps, log, code):
    """Per injection: the coefficient c, the members per cube, the energy added."""
    m = gas["Masses"]
    injections = []
    for k in range(1, STEPS + 1):
        (x0, v0, _), (x1, v1, rho) = snaps[k - 1], snaps[k]
        F = density_factor(code, rho)
        if k % EVERY:
            assert np.array_equal(v0, v1), f"velocities changed at step {k}, which is no injection step"
            continue
        inside = np.all(np.abs(x1) < CUBES / 2, axis=1)
        assert np.array_equal(v0[~inside], v1[~inside]), "a particle outside the tiling was kicked"
        cell = np.floor(x1 + CUBES / 2).astype(int)
        members, coefficients = {}, []
        dv = v1 - v0
        for key in {tuple(c) for c in cell[inside]}:
            sel = inside & np.all(cell == key, axis=1)
            if not np.any(dv[sel]):
                members[key] = None  # inactive
                continue
            best = None
            for member in range(LIBRARY_CUBES):
                u = F[sel, None] * trilinear(cubes[member], x1[sel])
                c = np.sum(dv[sel] * u) / np.sum(u * u)
                residual = np.sqrt(np.sum((dv[sel] - c * u) ** 2) / np.sum(dv[sel] ** 2))
                if best is None or residual < best[0]:
                    best = (residual, member, c)
            # The kick is c F I to the float32 library's and the double velocities' rounding.
            assert best[0] < 1e-9, f"step {k}, cube {key}: no library member gives the kick (residual {best[0]:.2e})"
            members[key] = best[1]
            coefficients.append(best[2])
        injections.append(dict(step=k, energy=kinetic_change(m, v0, v1), c=np.array(coefficients),
                               members=members, kicked=int(np.sum(np.any(dv != 0, axis=1)))))
    assert len(injections) == STEPS // EVERY == len(log)
    for j, (inj, row) in enumerate(zip(injections, log)):
        sign, amplitude = int(row[2]), row[3]
        assert sign == (1 if j % 2 == 0 else -1), "the sign alternates, starting with +"
        # One coefficient per injection, +A / -A (the log holds 11 digits).
        np.testing.assert_allclose(inj["c"], sign * amplitude, rtol=1e-9)
        assert inj["kicked"] == int(row[6])
        assert abs(row[5] / ENERGY - 1) < 1e-9, "the log's measured energy"
    return injections


@pytest.mark.parametrize("code", [0, 1, 2])
def test_exact_energy_per_injection_on_1_2_4_ranks(scene, code):
    d, gas, cubes = scene
    final = {}
    for ranks in (1, 2, 4):
        snaps, log = run(d, f"F{code}_np{ranks}", ranks, {"DensityDepenTurb": code})
        injections = analyse(gas, cubes, snaps, log, code)
        for inj in injections:
            # Thesis eq. 2.16 solved exactly, both signs: 1e-9 of dE_in (double rounding of
            # sums over 300 particles whose kinetic energy is about dE_in).
            assert abs(inj["energy"] / ENERGY - 1) < 1e-9, (ranks, inj["step"], inj["energy"])
            assert all(m is not None for m in inj["members"].values()), "all 8 cubes are active"
        for a, b in zip(injections, injections[1:]):
            assert a["members"] != b["members"], "the cubes are re-drawn at every injection"
        final[ranks] = (snaps[-1][1], [inj["members"] for inj in injections])
        assert np.ptp(snaps[-1][2]) > 0.5 * np.mean(snaps[-1][2]), "the densities (and F) differ between particles"
    for ranks in (2, 4):
        # Same draws; the amplitude to round-off (reduction order).
        assert final[ranks][1] == final[1][1]
        np.testing.assert_allclose(final[ranks][0], final[1][0], rtol=1e-12, atol=1e-14)


def test_inactive_cubes_get_no_kick(scene):
    d, gas, cubes = scene
    snaps, log = run(d, "active2", 2, {"DensityDepenTurb": 1, "TurbActiveCubes": 2})
    injections = analyse(gas, cubes, snaps, log, 1)
    active_sets = []
    for inj in injections:
        active = {k for k, m in inj["members"].items() if m is not None}
        assert len(active) == 2, inj["members"]
        active_sets.append(frozenset(active))
        assert abs(inj["energy"] / ENERGY - 1) < 1e-9
    assert len(set(active_sets)) > 1, "the active cubes are drawn anew at each injection"


def test_time_cadence_with_adaptive_steps_does_not_slip(scene):
    """TurbTimeBetweenInjections with adaptive steps: injection k at the first step end at or
    after k dt (steps of at most 0.01 summed in floating point reach 0.02 an ulp early or late);
    none at the start."""
    d, gas, cubes = scene
    interval, t_max = 0.02, 0.2
    w = d / "adaptive"
    w.mkdir()
    (w / "ics.hdf5").symlink_to(d / "ics.hdf5")
    params = write_parameters(w / "driven.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max), "MaxSizeTimestep": 0.01, "MinSizeTimestep": 1e-9,
        "TimeBetSnapshot": 1.0, "TurbEnergyIn": repr(ENERGY), "DensityDepenTurb": 0,
        "TurbStepsBetweenInjections": 0, "TurbTimeBetweenInjections": repr(interval), "TurbCubeSize": 1.0,
        "TurbCubesX": CUBES, "TurbCubesY": CUBES, "TurbCubesZ": CUBES, "TurbLibraryFile": str(d / "cubes.hdf5"),
        "ArtBulkViscConst": 0.0, "DesNumNgb": 32})
    run_gcturb(params, setup="driven", timeout=300)
    steps = [float(line.split("Time:")[1].split(",")[0]) for line in (w / "out/info.txt").read_text().splitlines()
             if line.startswith("Begin Step")] + [t_max]
    log = np.loadtxt(w / "out/turb.txt", ndmin=2)
    expected = [min(t for t in steps[1:] if t >= k * interval * (1 - 1e-9)) for k in range(1, round(t_max / interval) + 1)]
    np.testing.assert_allclose(log[:, 0], expected, rtol=1e-12)
    assert len(log) == round(t_max / interval)
