#!/usr/bin/env python3
"""Issue 7, acceptance 2: start each full thesis run (paramfiles/{cmz,ring,cnd}/*.param, not the
quick ones) for a few steps on 2 ranks, and extrapolate its step time to the thesis's run length.

    /usr/bin/python3 scripts/time_full_runs.py [--steps 3] [--work /tmp/gcturb-full] [RUN ...]

For each run: builds nothing (make SETUP=<setup> first; the script says which is missing),
makes the full-size ICs with the command in the parameter file's header (once per distinct
command), runs the parameter file with TimeMax = STEPS fixed steps and no snapshots, and
reads cpu.txt: the wall time of steps 2..STEPS (step 1 includes the first density solve and
the tree build from scratch) gives the time per step. Extrapolated wall time = time per step x
(TimeMax / step) of the real parameter file. Prints one table row per run and a
machine-readable line `full-run <name> <particles> <s/step> <steps> <hours> <load>`. The
machine's 1-minute load average at the start of each run is printed with it: on a shared
machine the wall time per step is that of the share the run got (the CPU seconds of the
whole run, all ranks, are printed too).
"""
import argparse
import os
import re
import resource
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests/regression"))
sys.path.insert(0, str(ROOT))
from analysis import snapshot  # noqa: E402
from cases import read_parameters  # noqa: E402

MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "2"]


def header_commands(param):
    text = param.read_text()
    setup = re.search(r"^% make SETUP=(\S+)", text, re.M).group(1)
    ics = re.search(r"^% (build/\S+/gcturb-ics .*?)(?:\s{3}\(|$)", text, re.M).group(1).strip()
    return setup, ics


def cpu_totals(path):
    """Step number -> cumulative wall seconds, from cpu.txt."""
    totals, step = {}, None
    for line in Path(path).read_text().splitlines():
        m = re.match(r"Step (\d+),", line)
        if m:
            step = int(m.group(1))
        elif step is not None and line.strip():
            totals[step] = float(line.split()[0])
            step = None
    return totals


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", help="run names (default: all 16)")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--work", default="/tmp/gcturb-full-runs")
    a = ap.parse_args()
    params = sorted(p for d in ("cmz", "ring", "cnd") for p in (ROOT / "paramfiles" / d).glob("*.param")
                    if not p.stem.endswith("_quick") and (not a.runs or p.stem in a.runs))
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    made = {}
    print(f"{'run':14s} {'setup':12s} {'N':>8s} {'ICs s':>6s} {'start s':>8s} {'s/step':>8s} {'steps':>8s} "
          f"{'wall (2 cores)':>18s} {'load':>5s} {'CPU s':>6s}")
    for param in params:
        setup, ics_cmd = header_commands(param)
        exe = ROOT / "build" / setup / "gcturb"
        if not exe.exists():
            print(f"{param.stem:14s} {setup:12s} missing {exe}: make SETUP={setup}")
            continue
        values = read_parameters(param)
        ic_name = values["InitCondFile"]
        t_ics = 0.0
        if ics_cmd not in made:
            argv = shlex.split(ics_cmd)
            argv[0] = str(ROOT / argv[0])
            t0 = time.time()
            subprocess.run(argv, cwd=work, check=True, capture_output=True)
            t_ics = time.time() - t0
            made[ics_cmd] = ic_name
        dt = float(values["MaxSizeTimestep"])
        full_steps = round(float(values["TimeMax"]) / dt)
        run_dir = work / param.stem
        run_dir.mkdir(exist_ok=True)
        values.update(InitCondFile=str(work / made[ics_cmd]), OutputDir=str(run_dir / "out"),
                      TimeMax=f"{a.steps * dt:.12g}", TimeBetSnapshot=f"{1000 * dt:.12g}",
                      TimeOfFirstSnapshot=f"{1000 * dt:.12g}", TimeBetStatistics=f"{a.steps * dt:.12g}")
        p = run_dir / "timing.param"
        p.write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
        load = os.getloadavg()[0]
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.time()
        proc = subprocess.run(MPIRUN + [str(exe), str(p)], cwd=run_dir, capture_output=True, text=True,
                              env=dict(os.environ, OMP_NUM_THREADS="1"))  # 2 ranks x 1 thread: 2 cores
        wall = time.time() - t0
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = cpu1.ru_utime + cpu1.ru_stime - cpu0.ru_utime - cpu0.ru_stime
        if proc.returncode != 0:
            print(f"{param.stem:14s} {setup:12s} run failed ({proc.returncode}): {proc.stderr.strip()[-300:]}")
            continue
        tot = cpu_totals(run_dir / "out" / "cpu.txt")
        steps = sorted(tot)
        per_step = (tot[steps[-1]] - tot[steps[0]]) / max(1, steps[-1] - steps[0])
        n = int(snapshot.read_snapshot(str(work / made[ics_cmd]))[0]["NumPart_Total"][0])
        hours = per_step * full_steps / 3600
        print(f"{param.stem:14s} {setup:12s} {n:8d} {t_ics:6.0f} {wall - tot[steps[-1]]:8.1f} {per_step:8.2f} "
              f"{full_steps:8d} {hours:10.0f} h ({hours / 24:4.0f} d) {load:5.1f} {cpu:6.0f}", flush=True)
        print(f"full-run {param.stem} {n} {per_step:.4g} {full_steps} {hours:.4g} {load:.1f}", flush=True)


if __name__ == "__main__":
    main()
