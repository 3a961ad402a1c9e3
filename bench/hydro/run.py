#!/usr/bin/env python3
"""SPH through the time loop: the gcturb program itself, SETUP=hydro.

1. Seconds per particle-step of the SPH stage (density with the h solve, ghost exchange and
   forces: cpu.txt's hydro column) at N ~ 1e5: a perturbed lattice in a periodic unit box,
   fixed steps, on 1 core (1 rank, 1 thread), 2 cores as 2 ranks, and 2 cores as 1 rank with
   2 threads (OMP_NUM_THREADS=2).
2. The Sod shock tube (tests/physics/sod_setup.py) at spacings 1/64, 1/96, 1/128 with the cubic
   spline at 64 +- 2 neighbours (Gadget-2's scheme) and Wendland C4 at 200 +- 5: per-particle
   L1 of rho, v, P over 0.6 < x < 1.4 against the exact solution, and the run time.

    python3 bench/hydro/run.py [--n-side 47] [--steps 4] [--sod 64 96 128] [--skip-throughput]
Prints a table and one "BENCH ..." line per measurement.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "physics"))

from support import MPIRUN, write_parameters  # noqa: E402
from analysis import snapshot  # noqa: E402
import sod_setup  # noqa: E402

KERNELS = {  # name: (build directory, make flags, DesNumNgb, MaxNumNgbDeviation)
    "cubic": ("build/hydro", ["SETUP=hydro"], 64, 2),
    "wendland_c4": ("build/hydro+KERNELwendland_c4", ["SETUP=hydro", "KERNEL=wendland_c4"], 200, 5),
}


def build(flags):
    subprocess.run(["make", "-s", "-j2", *flags], cwd=ROOT, check=True)


def run(binary, param, ranks=1, threads=1):
    cmd = [str(ROOT / binary / "gcturb"), str(param)]
    if ranks > 1:
        cmd = MPIRUN + ["-np", str(ranks)] + cmd
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    start = time.perf_counter()
    subprocess.run(cmd, cwd=param.parent, check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def hydro_seconds(out):
    """Hydro seconds (rank 0, cpu.txt) per force computation from step 2 on: the first two
    start h from a guess, the later ones from the previous step's h (the steady state)."""
    lines = (out / "cpu.txt").read_text().split("\n")
    cumulative = [float(lines[i + 1].split()[2]) for i, l in enumerate(lines) if l.startswith("Step ")]
    return (cumulative[-1] - cumulative[1]) / (len(cumulative) - 2)


def throughput(a, tmp):
    n1 = a.n_side
    rng = np.random.default_rng(3)
    g = (np.arange(n1) + 0.5) / n1
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    pos = (pos + rng.uniform(-0.2, 0.2, pos.shape) / n1) % 1.0  # not a perfect lattice
    n = len(pos)
    vel = rng.normal(0, 0.05, pos.shape)
    d = tmp / "throughput"
    d.mkdir()
    parts = {0: dict(Coordinates=pos, Velocities=vel, Masses=np.full(n, 1.0 / n),
                     ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.full(n, 1.0))}
    snapshot.write_snapshot(str(d / "ics"), parts, fmt=3, double_precision=True)
    dt = 1e-4
    param = write_parameters(d / "run.param", {
        "InitCondFile": "ics.hdf5", "PeriodicBoundariesOn": 1, "BoxSize": 1.0, "TimeMax": a.steps * dt,
        "TimeBetSnapshot": 1.0, "TimeOfFirstSnapshot": 1.0, "MaxSizeTimestep": dt, "MinSizeTimestep": dt,
        "SofteningGas": 0})
    print(f"SPH stage per particle-step, N = {n}, {a.steps} fixed steps, from step 3 on; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'layout':>22} {'s/step':>9} {'s/particle-step':>16}")
    for label, ranks, threads in (("1 core", 1, 1), ("2 cores: 2 ranks", 2, 1), ("2 cores: 2 threads", 1, 2)):
        run(KERNELS["cubic"][0], param, ranks, threads)
        per_step = hydro_seconds(d / "out")
        print(f"{label:>22} {per_step:9.4f} {per_step / n:16.3e}")
        print(f"BENCH sph_throughput N={n} ranks={ranks} threads={threads} s_per_step={per_step:.4f} "
              f"s_per_particle_step={per_step / n:.3e}")


def sod(a, tmp):
    print("Sod (periodic 2 x 0.125 x 0.125, t = 0.2), per-particle L1 over 0.6 < x < 1.4")
    print(f"{'kernel':>12} {'ngb':>4} {'1/d':>4} {'N':>6} {'L1 rho':>8} {'L1 v':>8} {'L1 P':>8} {'plateau':>8} "
          f"{'shock/h':>8} {'contact/h':>9} {'wall s':>7}")
    for kernel, (binary, flags, ngb, dev) in KERNELS.items():
        for cells in a.sod:
            d = tmp / f"sod_{kernel}_{cells}"
            d.mkdir()
            param = sod_setup.write_sod(d, cells, extra_parameters={"DesNumNgb": ngb, "MaxNumNgbDeviation": dev})
            wall = run(binary, param)
            _, gas = sod_setup.read_final(d)
            e = sod_setup.errors(gas)
            shock_h = (e["shock"] - e["shock_exact"]) / e["h_shock"]
            contact_h = (e["contact"] - e["contact_exact"]) / e["h_contact"]
            print(f"{kernel:>12} {ngb:4d} {cells:4d} {len(gas['Density']):6d} {e['l1_rho']:8.5f} {e['l1_v']:8.5f} "
                  f"{e['l1_p']:8.5f} {e['plateau_rho']:8.4f} {shock_h:8.2f} {contact_h:9.2f} {wall:7.2f}")
            print(f"BENCH sod_loop kernel={kernel} ngb={ngb} cells_per_unit={cells} l1_rho={e['l1_rho']:.5f} "
                  f"l1_v={e['l1_v']:.5f} l1_p={e['l1_p']:.5f} plateau_rho={e['plateau_rho']:.4f} wall_s={wall:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-side", type=int, default=47)  # 47^3 = 103823 particles
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--sod", type=int, nargs="*", default=[64, 96, 128])
    ap.add_argument("--skip-throughput", action="store_true")
    a = ap.parse_args()
    for _, flags, _, _ in KERNELS.values():
        build(flags)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if not a.skip_throughput:
            throughput(a, tmp)
        if a.sod:
            sod(a, tmp)


if __name__ == "__main__":
    main()
