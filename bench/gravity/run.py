#!/usr/bin/env python3
"""bench/gravity for `make bench`:
  1. bench_gravity: the table of the opening criteria (ErrTolForceAcc 0.0025/0.005/0.01/0.02,
     ErrTolTheta 0.3/0.5/0.7; median and p99 force error against direct summation,
     interactions per particle, seconds per force) on the 1e5 Plummer sphere and the 1e5
     clumpy galactic-centre set, and the particle-force evaluations per second per core;
  2. bench_gravity_mpi: one gravity step of the 1e5 CMZ-like clumpy set on 2 cores, as
     2 ranks x 1 thread and 1 rank x 2 threads, beside the reference fork's 0.31 s and
     SWIFT's 0.067 s.
Runs one program at a time (the machine is shared).

    python3 bench/gravity/run.py [--quick] [--build build/generic]
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from support import MPIRUN  # noqa: E402

REFERENCE_FORK_S, SWIFT_S = 0.31, 0.067


def run(cmd, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    return proc.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="bench_gravity --quick")
    ap.add_argument("--build", default="build/generic")
    a = ap.parse_args()
    bench = ROOT / a.build / "bench/gravity"
    print(run([str(bench / "bench_gravity")] + (["--quick"] if a.quick else []), threads=2), end="")
    rows = []
    for ranks, threads in ((2, 1), (1, 2)):
        cmd = [str(bench / "bench_gravity_mpi")]
        if ranks > 1:
            cmd = MPIRUN + ["-np", str(ranks)] + cmd
        out = run(cmd, threads)
        print(out, end="")
        line = next(l for l in out.splitlines() if l.startswith("BENCH "))
        rows.append(json.loads(line[len("BENCH "):]))
    print("one gravity step of the 1e5 CMZ-like set on 2 cores (ErrTolForceAcc 0.005):")
    for r in rows:
        print(f"  {r['ranks']} rank(s) x {r['threads']} thread(s): {r['seconds']:.3f} s "
              f"(reference fork {REFERENCE_FORK_S} s: x{REFERENCE_FORK_S / r['seconds']:.2f}; "
              f"SWIFT {SWIFT_S} s: x{SWIFT_S / r['seconds']:.2f}), {r['interactions']:.0f} interactions/particle, "
              f"p99 {r['p99']:.2e}")


if __name__ == "__main__":
    main()
