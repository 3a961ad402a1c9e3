#!/usr/bin/env python3
"""Seconds per step of the SPH part (density with the h iteration,
and forces) on the clumpy CMZ-like set of 1e5 gas particles (bench/hydro/cmz_set, the set of
the gravity benchmarks: 100 clouds of 1000 particles, radius 4 pc, annulus 30-200 pc, scale
height 30 pc), through the program: the hydro column of cpu.txt over STEPS fixed steps after
the first (whose h solve starts from nothing), on 2 ranks x 1 thread, 1 rank x 2 threads and
1 rank x 1 thread. cpu.txt holds wall seconds: on a loaded machine they overstate the cost
(the load average is printed with the table). --cpu adds the CPU seconds (user + system of
all ranks and threads) per step of the whole program, from a second run of 3 steps
subtracted from the first: on a shared machine a steadier measure of the work (it counts
MPI's busy waiting too, and SMT siblings slow each other).

Compared with the reference numbers on this machine: the reference Gadget-2 fork 0.57 s per
step on 2 cores, the target 5x less (0.114 s), SWIFT's Gadget-2 scheme 0.066 s.

    /usr/bin/python3 bench/hydro/sph_speed.py [--setup hydro] [--steps 10] [--keep DIR] [--cpu]

Needs build/<setup>/gcturb and build/<setup>/bench/hydro/cmz_set (make SETUP=<setup> all bench-bins).
"""
import argparse
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

REFERENCE, TARGET, SWIFT = 0.57, 0.57 / 5, 0.066
PC_CM, MSUN_G = 3.085678e18, 1.98841e33


def hydro_seconds_per_step(cpu_txt):
    """(steps, mean hydro wall seconds per step) over the steps after the first, from the
    cumulative hydro column (3rd number) of cpu.txt."""
    steps, hydro = [], []
    lines = Path(cpu_txt).read_text().splitlines()
    for head, numbers in zip(lines[::2], lines[1::2]):
        steps.append(int(re.match(r"Step (\d+)", head).group(1)))
        hydro.append(float(numbers.split()[2]))
    if len(steps) < 3:
        raise SystemExit(f"{cpu_txt}: fewer than 3 steps")
    return len(steps) - 1, (hydro[-1] - hydro[0]) / (steps[-1] - steps[0])


def write_ics(workdir, setup):
    from analysis import snapshot

    raw = workdir / "cmz.bin"
    subprocess.run([str(ROOT / "build" / setup / "bench/hydro/cmz_set"), str(raw)], check=True)
    pos = np.fromfile(raw, dtype="<f8").reshape(-1, 3)
    n = len(pos)
    # pc, Msun, km/s; gas at rest with c_s ~ 1 km/s (u = 1 (km/s)^2): the pair loops do the
    # same work at any velocity.
    gas = dict(Coordinates=pos, Velocities=np.zeros_like(pos), Masses=np.full(n, 100.0),
               InternalEnergy=np.ones(n), ParticleIDs=np.arange(1, n + 1, dtype=np.uint32))
    snapshot.write_snapshot(str(workdir / "cmz_ics"), {0: gas}, fmt=3, double_precision=True)
    return n


def child_cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(workdir, setup, ranks, threads, steps, tag=""):
    from support import MPIRUN, write_parameters

    d = workdir / f"np{ranks}_t{threads}{tag}"
    d.mkdir()
    dt = 1e-5  # code time (0.98 Myr): the gas hardly moves; h changes a little each step
    params = write_parameters(d / "speed.param", {
        "InitCondFile": "../cmz_ics.hdf5", "OutputDir": "out", "TimeMax": repr(steps * dt),
        "TimeBetSnapshot": repr(10 * steps * dt), "TimeOfFirstSnapshot": repr(10 * steps * dt),
        "MaxSizeTimestep": repr(dt), "MinSizeTimestep": repr(dt),
        "UnitLength_in_cm": PC_CM, "UnitMass_in_g": MSUN_G, "UnitVelocity_in_cm_per_s": 1e5,
        "GravityConstantInternal": 0, "SofteningGas": 0.1,
        "DesNumNgb": 64, "MaxNumNgbDeviation": 2, "ArtBulkViscConst": 0.75})
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [str(ROOT / "build" / setup / "gcturb"), str(params)]
    if ranks > 1:
        cmd = MPIRUN + ["-np", str(ranks), "-x", "OMP_NUM_THREADS"] + cmd
    cpu0 = child_cpu_seconds()
    proc = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True)
    cpu = child_cpu_seconds() - cpu0
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return hydro_seconds_per_step(d / "out/cpu.txt"), cpu


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--setup", default="hydro", help="build to time (default hydro: SPH without gravity)")
    ap.add_argument("--steps", type=int, default=10, help="fixed steps per run (default 10)")
    ap.add_argument("--keep", help="run in this directory and keep it (default: a temporary one)")
    ap.add_argument("--cpu", action="store_true", help="also CPU seconds per step (a second, 3-step run per layout)")
    a = ap.parse_args(argv)
    workdir = Path(a.keep or tempfile.mkdtemp(prefix="sph_speed_"))
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        n = write_ics(workdir, a.setup)
        print(f"SPH step on the clumpy CMZ set, N = {n}, build {a.setup}, {a.steps} fixed steps (the first not timed); "
              f"wall seconds from cpu.txt, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'layout':>18} {'s/step':>8} {'s/particle-step':>16} {'vs ref 0.57':>12} {'vs SWIFT':>9}"
              + (f" {'CPU s/step':>11} {'CPU s/particle-step':>20}" if a.cpu else ""))
        for ranks, threads in ((2, 1), (1, 2), (1, 1)):
            (steps, per_step), cpu = run(workdir, a.setup, ranks, threads, a.steps)
            cpu_columns = ""
            if a.cpu:
                _, cpu_short = run(workdir, a.setup, ranks, threads, 3, tag="_short")
                cpu_per_step = (cpu - cpu_short) / (a.steps - 3)
                cpu_columns = f" {cpu_per_step:11.4f} {cpu_per_step / n:20.3e}"
            print(f"{f'{ranks} rank x {threads} thr':>18} {per_step:8.4f} {per_step / n:16.3e} "
                  f"{REFERENCE / per_step:11.2f}x {SWIFT / per_step:8.2f}x" + cpu_columns)
            print(f"BENCH sph_speed N={n} ranks={ranks} threads={threads} s_per_step={per_step:.4f} "
                  f"target={TARGET:.3f} swift={SWIFT}")
    finally:
        if not a.keep:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
