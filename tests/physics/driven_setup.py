"""The scene of the program-level turbulence tests (SETUP=driven): pressureless gas in and
around the tiled driving domain, and a cube library written by gcturb-cubes. Shared by
tests/physics/test_turbulence_driving.py and tests/physics/test_turbulence_kicks.py."""
import subprocess

import h5py
import numpy as np

from support import binary
from analysis import snapshot

N_IN, N_OUT = 300, 40


def write_gas(path, seed, half, beyond, speed):
    """N_IN gas particles uniform in 0.999 of the tiling [-half, half) and N_OUT outside it
    (uniform in twice the tiling, then one random axis moved to beyond = (low, high) times
    half, on a random side); masses 0.5-1.5, Gaussian velocities of standard deviation speed,
    u = 0. Written as path/ics.hdf5; returns the gas."""
    rng = np.random.default_rng(seed)
    inside = rng.uniform(-0.999, 0.999, (N_IN, 3)) * half
    outside = rng.uniform(-1, 1, (N_OUT, 3)) * 2 * half
    axis = rng.integers(0, 3, N_OUT)
    outside[np.arange(N_OUT), axis] = rng.choice([-1, 1], N_OUT) * rng.uniform(*beyond, N_OUT) * half[axis]
    pos = np.vstack([inside, outside])
    n = len(pos)
    gas = dict(Coordinates=pos, Velocities=rng.normal(0, speed, (n, 3)), Masses=rng.uniform(0.5, 1.5, n),
               ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.zeros(n))
    snapshot.write_snapshot(str(path / "ics"), {0: gas}, fmt=3, double_precision=True)
    return gas


def write_library(path, cubes, points, seed):
    """A library of `cubes` cubes of points^3 at path (gcturb-cubes); returns its /Velocity as
    float64, (cube, ix, iy, iz, component)."""
    subprocess.run([str(binary("driven", "gcturb-cubes")), "-o", str(path), "--cubes", str(cubes),
                    "--points", str(points), "--seed", str(seed)], check=True, capture_output=True)
    with h5py.File(path) as f:
        return f["Velocity"][:].astype(np.float64)
