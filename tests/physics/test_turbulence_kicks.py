"""The turbulence kicks of the whole program (SETUP=driven) recomputed from the snapshots
alone: nothing is taken from the program's own turbulence log.

A kick is dv_i = A s_k F(rho_i) I(x_i) (thesis eq. 4.4): I the trilinear field of the library
cube tiled over the driving domain, s_k = +1, -1, +1, ... the sign of injection k, applied to
the field before the amplitude solve, and A the larger root of
dE_in = a A^2 + b A,  a = 1/2 sum m |s F I|^2,  b = sum m s F I . v  (thesis eq. 2.16).
Both roots inject exactly dE_in, so only the kick itself tells the larger from the smaller.

Set-up, as tests/physics/test_turbulence_driving.py: SPH computes the densities but exerts no
force (pressureless gas, c_s^2 = 0, no artificial viscosity), so velocities change only at
injections; fixed steps, a snapshot after every step. In a step the drift comes before the
forces, the closing kick and then the injection, and the step's snapshot comes after the
injection (src/run/simulation.cpp): so the snapshot after an injection holds the positions and
densities the kick used, and the one before it the velocities the kick was added to. The
library file (gcturb-cubes) holds ONE cube, so the cube of every tile at every injection is
known without the program's random draws. The tiling is 3 x 2 x 2 tiles of side 0.5 centred on
the origin (an odd count, so tile edges are not at the origin), read from the file by its
layout in docs/formats.md; 40 of the 340 particles lie outside it."""
import math

import numpy as np
import pytest

from support import run_gcturb, write_parameters
from analysis import snapshot
from driven_setup import write_gas, write_library

TILES = (3, 2, 2)    # TurbCubesX, Y, Z
SIDE = 0.5           # TurbCubeSize
POINTS = 8           # lattice points per side of the library cube
STEP = 1e-3
ENERGY = 1.0         # TurbEnergyIn (cgs units: erg = code energy)
HALF = 0.5 * SIDE * np.array(TILES)


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    d = tmp_path_factory.mktemp("kicks")
    gas = write_gas(d, seed=61, half=HALF, beyond=(1.05, 1.5), speed=0.01)
    cube = write_library(d / "cube.hdf5", 1, POINTS, seed=3)[0]  # (n, n, n, 3), point (ix, iy, iz)
    assert cube.shape == (POINTS, POINTS, POINTS, 3)
    return d, gas, cube


def run(d, name, steps, extra):
    """Runs `steps` fixed steps; returns the snapshots (time, x, v, rho, in ID order), one
    before the first step and one after each step."""
    w = d / name
    w.mkdir()
    (w / "ics.hdf5").symlink_to(d / "ics.hdf5")
    begin = float(extra.get("TimeBegin", 0.0))
    params = write_parameters(w / "driven.param", {
        "InitCondFile": "ics.hdf5", "TimeBegin": repr(begin), "TimeMax": repr(begin + steps * STEP),
        "MaxSizeTimestep": repr(STEP), "MinSizeTimestep": repr(STEP), "TimeOfFirstSnapshot": repr(begin),
        "TimeBetSnapshot": repr(STEP), "TurbEnergyIn": repr(ENERGY), "DensityDepenTurb": 2,
        "TurbCubeSize": SIDE, "TurbCubesX": TILES[0], "TurbCubesY": TILES[1], "TurbCubesZ": TILES[2],
        "TurbLibraryFile": str(d / "cube.hdf5"), "ArtBulkViscConst": 0.0, "DesNumNgb": 32,
        **{k: v for k, v in extra.items() if k != "TimeBegin"}})
    run_gcturb(params, setup="driven", timeout=300)
    snaps = []
    for k in range(steps + 1):
        header, parts = snapshot.read_snapshot(str(w / f"out/snapshot_{k:03d}.hdf5"))
        g = parts[0]
        order = np.argsort(g["ParticleIDs"])
        assert header["Time"] == pytest.approx(begin + k * STEP, rel=1e-12, abs=1e-15)
        snaps.append((g["Coordinates"][order], g["Velocities"][order], g["Density"][order]))
    return snaps


def field(cube, pos):
    """I(x): the tile of x (tiles [lo, lo + SIDE) from -HALF), then trilinear between the
    cube's lattice points (point j at j/n of the tile, periodic wrap from n-1 to 0); 0 outside
    the tiling (docs/formats.md, "The turbulence cube library")."""
    s = (pos + HALF) / SIDE
    inside = np.all((s >= 0) & (s < np.array(TILES)), axis=1)
    p = (s - np.floor(s)) * POINTS
    j0 = np.floor(p).astype(int)
    t = p - j0
    j1 = (j0 + 1) % POINTS
    out = np.zeros_like(pos)
    for corner in np.ndindex(2, 2, 2):
        w = np.prod([t[:, a] if c else 1 - t[:, a] for a, c in enumerate(corner)], axis=0)
        j = [(j1 if c else j0)[:, a] for a, c in enumerate(corner)]
        out += w[:, None] * cube[j[0], j[1], j[2]]
    out[~inside] = 0
    return out


def larger_root(a, b, energy):
    """The larger root of a A^2 + b A = energy, without cancellation."""
    q = math.sqrt(b * b + 4 * a * energy)
    return 2 * energy / (b + q) if b >= 0 else (q - b) / (2 * a)


def kicked_steps(snaps):
    """The steps after which some velocity differs from the step before (bit for bit: nothing
    but the kicks changes a velocity here)."""
    return [k for k in range(1, len(snaps)) if not np.array_equal(snaps[k][1], snaps[k - 1][1])]


def test_kick_is_the_larger_root_with_alternating_sign(scene):
    """Injections after steps 2, 4, 6, 8 (TurbStepsBetweenInjections 2). For each, from the
    snapshots: u_i = s_k F(rho_i) I(x_i) with F = rho^-1/4 (DensityDepenTurb 2), a and b from
    the masses and the velocities before the kick, A the larger root; then
    - every particle's dv is A u_i, to 1e-9 of the largest kick (the library is float32 in
      both; the rest is double rounding, ~1e-14): the smaller root, a missing sign flip or a
      wrong tile or lattice point is off by order one;
    - the kinetic energy added is dE_in to 1e-9 relative (math.fsum; the program sums with
      compensation);
    - b is far from 0 after the first injection (the gas moves along the field), so that the
      two roots differ: the smaller one is under half the larger in size there (with b = 0
      they would be -A and A)."""
    d, gas, cube = scene
    snaps = run(d, "roots", 8, {"TurbStepsBetweenInjections": 2})
    m = gas["Masses"]
    assert kicked_steps(snaps) == [2, 4, 6, 8]
    errors, energies, smaller_roots, report = [], [], [], []
    for k, sign in zip((2, 4, 6, 8), (+1, -1, +1, -1)):
        (_, v0, _), (x1, v1, rho) = snaps[k - 1], snaps[k]
        u = sign * rho[:, None] ** -0.25 * field(cube, x1)
        a = 0.5 * math.fsum(m * np.einsum("ij,ij->i", u, u))
        b = math.fsum(m * np.einsum("ij,ij->i", u, v0))
        amplitude = larger_root(a, b, ENERGY)
        smaller = -b / a - amplitude
        errors.append(np.abs(v1 - v0 - amplitude * u).max() / np.abs(amplitude * u).max())
        energies.append(math.fsum(0.5 * m * np.einsum("ij,ij->i", v1 - v0, v1 + v0)) / ENERGY - 1)
        smaller_roots.append(smaller / amplitude)
        report.append(f"step {k}: s {sign:+d} a {a:.6g} b {b:.6g} A {amplitude:.6g} (smaller root {smaller:.6g}), "
                      f"dv error {errors[-1]:.2e}, dE/dE_in - 1 {energies[-1]:.2e}")
    report = "\n".join(report)
    print(report)
    assert max(errors) < 1e-9, report
    assert max(map(abs, energies)) < 1e-9, report
    assert max(map(abs, smaller_roots[1:])) < 0.5, report
    assert np.ptp(snaps[-1][2]) > 0.5 * np.mean(snaps[-1][2]), "the densities (and F) differ between particles"


@pytest.mark.parametrize("begin, extra, expected", [
    (0.0, {"TurbStepsBetweenInjections": 2}, [2, 4, 6, 8]),
    (0.0107, {"TurbStepsBetweenInjections": 2}, [2, 4, 6, 8]),
    (0.0, {"TurbStepsBetweenInjections": 0, "TurbTimeBetweenInjections": repr(3 * STEP)}, [3, 6, 9]),
    (0.0107, {"TurbStepsBetweenInjections": 0, "TurbTimeBetweenInjections": repr(3 * STEP)}, [3, 6, 9]),
], ids=["steps", "steps-late-start", "time", "time-late-start"])
def test_injection_cadence_from_the_snapshots(scene, begin, extra, expected):
    """Nine fixed steps from TimeBegin: every N_t = 2 steps, or every 3 steps' worth of time
    (TurbTimeBetweenInjections), injections after exactly the steps the cadence names, counted
    from the start (turbulence/injection_cadence.hpp), none a step early or late, and none at
    the start: the first snapshot holds the ICs' velocities, and a run starting at
    TimeBegin = 0.0107 (10.7 steps after 0, not a multiple of the interval) keeps the same
    schedule. Exact: the kicked steps are those whose velocities differ at all."""
    d, gas, _ = scene
    name = "cadence-" + ("steps" if extra["TurbStepsBetweenInjections"] else "time") + f"-{begin}"
    snaps = run(d, name, 9, {"TimeBegin": begin, **extra})
    assert np.array_equal(snaps[0][1], gas["Velocities"]), "a kick before the first step"
    assert kicked_steps(snaps) == expected
