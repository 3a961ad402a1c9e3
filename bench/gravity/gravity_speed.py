#!/usr/bin/env python3
"""Through the program: seconds per step of self-gravity (the gravity
column of cpu.txt: tree build, essential-tree exchange, walk, net-force removal; the Zhao
potential is in the potential column) on the clumpy CMZ-like set of 1e5 gas particles
(bench/hydro/cmz_set: 100 clouds of 1000, radius 4 pc, annulus 30-200 pc, scale height 30 pc)
run by the cmz build (Zhao bar, rotating frame, self-gravity with adaptive gas softening,
ErrTolForceAcc of the scene file, the relative criterion), on 2 ranks x 1 thread and 1 rank x 2 threads,
STEPS fixed steps; the first two are not timed (the first force uses Barnes-Hut, the second
is balanced by counts rather than cost). Driving is on in the cmz build but injects only
after the timed steps. cpu.txt holds wall seconds: on a loaded machine they overstate the
cost (the load average is printed).

Compare with bench_gravity_mpi (the same set, forces alone) and the reference numbers: the
reference Gadget-2 fork 0.31 s per step on 2 cores, the target 5x less (0.062 s), SWIFT 0.067 s.

    /usr/bin/python3 bench/gravity/gravity_speed.py [--setup cmz] [--steps 6] [--keep DIR]

Needs build/<setup>/gcturb and build/generic/bench/hydro/cmz_set.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench" / "hydro"))

from sph_speed import write_ics  # noqa: E402  (the same ICs as the SPH speed run)
from support import MPIRUN, read_parameters, write_parameters  # noqa: E402

REFERENCE, TARGET, SWIFT = 0.31, 0.31 / 5, 0.067
COLUMNS = ("total", "gravity", "hydro", "domain", "potential")


def seconds_per_step(cpu_txt, skip=2):
    """Mean wall seconds per step of each column of cpu.txt over the steps after the first
    `skip` (the file is cumulative)."""
    lines = Path(cpu_txt).read_text().splitlines()
    rows = [(int(re.match(r"Step (\d+)", h).group(1)), [float(x) for x in n.split()])
            for h, n in zip(lines[::2], lines[1::2])]
    if len(rows) < skip + 2:
        raise SystemExit(f"{cpu_txt}: {len(rows)} steps, need {skip + 2}")
    (s0, a), (s1, b) = rows[skip - 1], rows[-1]
    return s1 - s0, {c: (b[i] - a[i]) / (s1 - s0) for i, c in enumerate(COLUMNS)}


def run(workdir, setup, ranks, threads, steps):
    d = workdir / f"np{ranks}_t{threads}"
    d.mkdir()
    dt = 1e-5  # code time (~10 yr): the gas hardly moves
    values = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    values.update({
        "InitCondFile": "../cmz_ics.hdf5", "OutputDir": "out", "TimeMax": repr(steps * dt),
        "TimeBetSnapshot": repr(10 * steps * dt), "TimeOfFirstSnapshot": repr(10 * steps * dt),
        "TimeBetStatistics": repr(10 * steps * dt),
        "MaxSizeTimestep": repr(dt), "MinSizeTimestep": repr(dt),
        "TurbStepsBetweenInjections": 10 * steps, "TurbLibraryCubes": 1, "TurbLibraryPoints": 16})
    params = write_parameters(d / "gravity_speed.param", values)
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [str(ROOT / "build" / setup / "gcturb"), str(params)]
    if ranks > 1:
        cmd = MPIRUN + ["-np", str(ranks), "-x", "OMP_NUM_THREADS"] + cmd
    proc = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return seconds_per_step(d / "out/cpu.txt")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--setup", default="cmz", help="build to time (default cmz)")
    ap.add_argument("--steps", type=int, default=6, help="fixed steps per run (default 6, the first 2 not timed)")
    ap.add_argument("--layouts", default="2x1,1x2", help="ranks x threads, comma-separated")
    ap.add_argument("--keep", help="run in this directory and keep it (default: a temporary one)")
    a = ap.parse_args(argv)
    workdir = Path(a.keep or tempfile.mkdtemp(prefix="gravity_speed_"))
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        n = write_ics(workdir, "generic")
        print(f"gravity per step on the clumpy CMZ set, N = {n}, build {a.setup}, {a.steps} fixed steps (2 not "
              f"timed); wall seconds from cpu.txt, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        print(f"{'layout':>16} {'gravity s':>10} {'vs target':>10} {'hydro s':>8} {'domain s':>9} {'total s':>8}")
        for layout in a.layouts.split(","):
            ranks, threads = map(int, layout.split("x"))
            timed, s = run(workdir, a.setup, ranks, threads, a.steps)
            print(f"{f'{ranks} rank x {threads} thr':>16} {s['gravity']:10.4f} {s['gravity'] / TARGET:9.2f}x "
                  f"{s['hydro']:8.4f} {s['domain']:9.4f} {s['total']:8.4f}")
            print(f"BENCH gravity_speed N={n} ranks={ranks} threads={threads} steps={timed} "
                  f"gravity_s_per_step={s['gravity']:.4f} target={TARGET:.3f} reference={REFERENCE} swift={SWIFT}")
        print(f"load average {os.getloadavg()[0]:.1f} at the end")
    finally:
        if not a.keep:
            shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
