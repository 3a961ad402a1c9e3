#!/usr/bin/env python3
"""Communication per step by phase: the bytes and messages each rank sends and receives in
the domain update, the SPH halo, the gravity tree's import, the PM mesh and the sources, and
the work-load balance, for one scene run on several rank counts (oversubscribed on a small
machine: the counts do not depend on the cores, the times do).

    /usr/bin/python3 bench/comm/run.py [--ranks 1,2,4,8,16] [--scale 1] [--steps 6] [--k0 2]
        [--setup cmz] [--param paramfiles/cmz/cmz_fiducial.param] [--work DIR] [-o comm.json]

Builds bench/comm/comm_count.c into build/comm/libcomm_count.so (with mpicc), makes the ICs
with build/<setup>/gcturb-ics cmz --scale S (1: the thesis's 1e6 particles), runs
build/<setup>/gcturb under mpirun with the library preloaded for --steps fixed steps of the
scene file's length, and writes per rank count the per-step numbers of steps k0+1..N
(differences of the running totals, as cpu.txt is read): per phase the largest rank's and the
mean bytes received and sent, messages and calls, and the seconds inside MPI calls; the
work-load balance of timings.txt (gravity interactions, SPH pairs: max over ranks / mean);
cpu.txt's seconds per step. bench/comm/scaling_model.py turns the file into the model of
docs/architecture.md, "Communication per step".
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench" / "gravity"))

from gravity_speed import seconds_per_step  # noqa: E402
from support import MPIRUN, read_parameters  # noqa: E402

PHASES = ("other", "domain", "halo", "tree", "pm", "sources", "output")
FIELDS = ("sent", "received", "messages", "calls", "seconds")


def build_library():
    lib = ROOT / "build" / "comm" / "libcomm_count.so"
    src = ROOT / "bench" / "comm" / "comm_count.c"
    if not lib.exists() or lib.stat().st_mtime < src.stat().st_mtime:
        lib.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["mpicc", "-O2", "-Wall", "-Wextra", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    return lib


def counted_mpirun(ranks, prefix):
    """mpirun on `ranks` ranks with the counting library preloaded, writing PREFIX.<rank>.txt."""
    return MPIRUN + ["-np", str(ranks), "-x", f"LD_PRELOAD={build_library()}", "-x", f"COMM_COUNT_PREFIX={prefix}"]


def read_counts(path):
    """{step: (wall, {phase: {field: value}})} from one rank's running totals."""
    rows = {}
    for line in Path(path).read_text().splitlines():
        if line.startswith("#"):
            continue
        w = line.split()
        values = [float(x) for x in w[2:]]
        rows[int(w[0])] = (float(w[1]), {p: dict(zip(FIELDS, values[5 * k:5 * k + 5])) for k, p in enumerate(PHASES)})
    return rows


def read_balances(timings):
    """{step: (gravity, SPH pairs)} from timings.txt's `work-load balance: G  SPH pairs S` lines."""
    values, step = {}, 0
    for line in Path(timings).read_text().splitlines():
        if line.startswith("Step="):
            step = int(line.split()[1])
        elif line.startswith("work-load balance:"):
            w = line.split()
            if w[3:5] != ["SPH", "pairs"]:
                raise ValueError(f"{timings}: step {step}: not a balance line of gcturb's: {line!r}")
            values[step] = (float(w[2]), float(w[5]))
    return values


def work_balance(timings, k0, steps):
    """Mean over steps k0+1..N of timings.txt's two balances."""
    values = [v for s, v in read_balances(timings).items() if k0 < s <= steps]
    return [sum(v[k] for v in values) / len(values) for k in (0, 1)]


def run(ranks, args, ics):
    d = args.work / f"np{ranks}"
    d.mkdir(parents=True, exist_ok=True)
    values = read_parameters(ROOT / args.param)
    dt = float(values["MaxSizeTimestep"])
    far = repr(1e3 * args.steps * dt)
    values.update({"InitCondFile": str(ics), "OutputDir": ".", "TimeMax": repr(args.steps * dt),
                   "TimeBetSnapshot": far, "TimeOfFirstSnapshot": far, "TimeBetStatistics": far,
                   "CpuTimeBetRestartFile": "1e9"})
    (d / "run.param").write_text("".join(f"{k} {v}\n" for k, v in values.items()))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = counted_mpirun(ranks, d / "comm") + ["-x", "OMP_NUM_THREADS", str(ROOT / "build" / args.setup / "gcturb"),
                                               "run.param"]
    with open(d / "run.log", "w") as log:
        subprocess.run(cmd, cwd=d, env=env, stdout=log, stderr=subprocess.STDOUT, check=True)
    per_rank = []
    for r in range(ranks):
        rows = read_counts(d / f"comm.{r}.txt")
        (_, a), (_, b) = rows[args.k0], rows[args.steps]
        n = args.steps - args.k0
        per_rank.append({p: {f: (b[p][f] - a[p][f]) / n for f in FIELDS} for p in PHASES})
    phases = {}
    for p in PHASES:
        phases[p] = {}
        for f in FIELDS:
            v = [pr[p][f] for pr in per_rank]
            phases[p].update({f"{f}_max": max(v), f"{f}_mean": sum(v) / len(v)})
    _, cpu = seconds_per_step(d / "cpu.txt", skip=args.k0)
    gravity_balance, sph_balance = work_balance(d / "timings.txt", args.k0, args.steps)
    return {"ranks": ranks, "seconds_per_step": cpu, "phases": phases,
            "work_balance": {"gravity": gravity_balance, "sph": sph_balance}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ranks", default="1,2,4,8,16")
    ap.add_argument("--scale", type=float, default=1.0)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--k0", type=int, default=2, help="steps not counted (the first force uses Barnes-Hut)")
    ap.add_argument("--setup", default="cmz")
    ap.add_argument("--param", default="paramfiles/cmz/cmz_fiducial.param")
    ap.add_argument("--work", type=Path, default=Path("comm-runs"))
    ap.add_argument("-o", "--output", type=Path, default=Path("comm.json"))
    args = ap.parse_args()
    if args.steps <= args.k0:
        sys.exit(f"--steps ({args.steps}) must exceed --k0 ({args.k0})")
    build_library()
    args.work.mkdir(parents=True, exist_ok=True)
    ics = args.work.resolve() / "ics.hdf5"
    if not ics.exists():
        subprocess.run([str(ROOT / "build" / args.setup / "gcturb-ics"), "cmz", "--scale", repr(args.scale),
                        "-o", str(ics.with_suffix(""))], check=True)
    args.work = args.work.resolve()
    results = []
    for p in (int(x) for x in args.ranks.split(",")):
        results.append(run(p, args, ics))
        r = results[-1]
        moved = {ph: r["phases"][ph]["received_max"] for ph in ("domain", "halo", "tree", "pm", "sources")}
        print(f"{p:3d} ranks: {r['seconds_per_step']['total']:.3g} s/step; received per step by the busiest rank "
              + ", ".join(f"{ph} {v / 1e6:.3g} MB" for ph, v in moved.items())
              + f"; balance {r['work_balance']['gravity']:.3f} / {r['work_balance']['sph']:.3f}", flush=True)
    with open(args.output, "w") as f:
        json.dump({"scale": args.scale, "steps": args.steps, "k0": args.k0, "setup": args.setup, "param": args.param,
                   "runs": results}, f, indent=1)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
