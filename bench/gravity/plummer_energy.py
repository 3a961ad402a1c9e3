#!/usr/bin/env python3
"""A Plummer sphere of 10^5 particles (Henon units) for 10 crossing
times with fixed steps and Gadget-2's relative opening criterion; prints the largest relative
change of the total energy (target 0.5%) and the total linear momentum relative to
sum m |v| (target: round-off). The tree's forces are not pairwise antisymmetric, so their net
force is pure tree error; TreeRemoveNetForce 1 (the default, --remove-net-force 1) removes
it after every evaluation and momentum is conserved to round-off; with 0 (Gadget-2) it
drifts by the force error.

    python3 bench/gravity/plummer_energy.py [--n 100000] [--dt 0.015625] [--crossings 10]
                                            [--ranks 1] [--threads 2] [--setup generic]
                                            [--remove-net-force 1]
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from support import MPIRUN, binary, write_ics, write_parameters  # noqa: E402
from ics.plummer import plummer  # noqa: E402

CROSSING_TIME = 2 * math.sqrt(2)  # Henon units


def momentum(path):
    with h5py.File(path) as f:
        v = f["PartType1/Velocities"][:]
        m = f["PartType1/Masses"][:]
    return (m[:, None] * v).sum(axis=0), (m * np.linalg.norm(v, axis=1)).sum()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=100000)
    ap.add_argument("--dt", type=float, default=1 / 64)
    ap.add_argument("--crossings", type=float, default=10)
    ap.add_argument("--softening", type=float, default=0.01)
    ap.add_argument("--alpha", type=float, default=0.005, help="ErrTolForceAcc")
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--setup", default="generic")
    ap.add_argument("--remove-net-force", type=int, default=1, choices=(0, 1), help="TreeRemoveNetForce")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        pos, vel, mass = plummer(a.n, seed=5)
        write_ics(d / "ics", pos, vel, mass)
        t_max = a.crossings * CROSSING_TIME
        params = write_parameters(d / "plummer.param", {
            "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max),
            "MaxSizeTimestep": repr(a.dt), "MinSizeTimestep": repr(a.dt),
            "TimeBetSnapshot": repr(t_max), "TimeOfFirstSnapshot": 0.0,
            "TimeBetStatistics": repr(CROSSING_TIME / 4),
            "SofteningHalo": a.softening, "GravitySolver": "tree",
            "TypeOfOpeningCriterion": 1, "ErrTolForceAcc": a.alpha,
            "TreeRemoveNetForce": a.remove_net_force,
        })
        cmd = [str(binary(a.setup)), str(params)]
        if a.ranks > 1:
            cmd = MPIRUN + ["-np", str(a.ranks)] + cmd
        env = dict(os.environ, OMP_NUM_THREADS=str(a.threads))
        t0 = time.time()
        proc = subprocess.run(cmd, cwd=d, capture_output=True, text=True, env=env)
        wall = time.time() - t0
        if proc.returncode != 0:
            sys.exit(f"gcturb failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
        energy = np.loadtxt(d / "out/energy.txt")
        total = energy[:, 2] + energy[:, 3]
        de = np.abs(total / total[0] - 1)
        snaps = sorted((d / "out").glob("snapshot_*.hdf5"))
        p0, s0 = momentum(snaps[0])
        p1, s1 = momentum(snaps[-1])
        steps = round(t_max / a.dt)
        print(f"Plummer N={a.n}, softening {a.softening}, dt={a.dt:g} ({steps} steps, "
              f"{CROSSING_TIME / a.dt:.0f} per crossing time), ErrTolForceAcc {a.alpha}, "
              f"{a.ranks} rank(s) x {a.threads} thread(s), TreeRemoveNetForce {a.remove_net_force}: {wall:.0f} s wall, "
              f"load average {os.getloadavg()[0]:.1f} at the end")
        print(f"  t = {energy[-1, 0]:.3f} ({energy[-1, 0] / CROSSING_TIME:.2f} crossing times)")
        print(f"  max |E/E0 - 1| = {de.max():.3e} (final {de[-1]:.3e}); 2K/|W| final "
              f"{2 * energy[-1, 3] / abs(energy[-1, 2]):.4f}")
        print(f"  |sum m v| / sum m |v|: initial {np.linalg.norm(p0) / s0:.2e}, final {np.linalg.norm(p1) / s1:.2e}")
        print(f'BENCH {{"bench":"plummer_energy","n":{a.n},"dt":{a.dt},"max_dE":{de.max():.4e},'
              f'"momentum":{np.linalg.norm(p1) / s1:.3e},"wall_s":{wall:.1f}}}')


if __name__ == "__main__":
    main()
