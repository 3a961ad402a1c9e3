#!/usr/bin/env python3
"""Start each full thesis run (paramfiles/{cmz,ring,cnd}/*.param, not the
quick ones) for a few steps on 2 ranks, and extrapolate its step time to the thesis's run length.

    /usr/bin/python3 scripts/time_full_runs.py [--steps 3] [--work /tmp/gcturb-full] [RUN ...]

For each run: builds nothing (make SETUP=<setup> first; the script says which is missing),
makes the full-size ICs with the command in the parameter file's header (once per distinct
command), runs the parameter file with TimeMax = STEPS fixed steps and no snapshots (at nice
10), and reads cpu.txt: the wall time of steps 2..STEPS (step 1 includes the first density
solve and the tree build from scratch) gives the time per step. Extrapolated wall time = time
per step x (TimeMax / step) of the real parameter file. Prints one table row per run and a
machine-readable line `full-run <name> <particles> <s/step> <steps> <hours> <load>`, and
writes the table to docs/scene_runs.md, section "Full runs" (rows of runs not timed this time
are kept). The machine's 1-minute load average at the start of each run is printed with it:
on a shared machine the wall time per step is that of the share the run got (the CPU seconds
of the whole run, all ranks, are printed too).
"""
import argparse
from pathlib import Path

from scene_runs import (ROOT, be_nice, cpu_totals, existing_rows, header_commands, machine, make_ics,
                        read_parameters, run_gcturb, scene_params, write_section)
from analysis import snapshot  # noqa: E402  (scene_runs puts ROOT on sys.path)

TABLE_HEADER = ("| run | setup | particles | ICs s | start s | step 1 s | s/step | steps of the thesis run | "
                "extrapolated wall (2 cores) | load | CPU s |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", help="run names (default: all 16)")
    ap.add_argument("--steps", type=int, default=3)
    ap.add_argument("--work", default="/tmp/gcturb-full-runs")
    ap.add_argument("--markdown", default=str(ROOT / "docs/scene_runs.md"))
    a = ap.parse_args()
    be_nice()
    params = scene_params(quick=False, names=a.runs)
    work = Path(a.work)
    title = "Full runs"
    rows = existing_rows(a.markdown, title)
    preamble = (f"`nice -n 10 /usr/bin/python3 scripts/time_full_runs.py --steps {a.steps}` (2 MPI ranks x 1 "
                f"thread; last invocation: {machine()}). s/step: wall seconds per step from cpu.txt, steps "
                "2..N; extrapolated wall = s/step x TimeMax/step of the thesis parameter file; start s = wall "
                "time outside the steps (start-up, ICs read, cube library); step 1 s: the first step (the density solve "
                "and the trees from scratch); load = 1-minute load average at the "
                "start of the run.\n\n")
    print(f"{'run':14s} {'setup':12s} {'N':>8s} {'ICs s':>6s} {'start s':>8s} {'s/step':>8s} {'steps':>8s} "
          f"{'wall (2 cores)':>18s} {'load':>5s} {'CPU s':>6s}")
    for param in params:
        setup, ics_cmd = header_commands(param)
        exe = ROOT / "build" / setup / "gcturb"
        if not exe.exists():
            print(f"{param.stem:14s} {setup:12s} missing {exe}: make SETUP={setup}")
            continue
        values = read_parameters(param)
        try:
            ics, t_ics = make_ics(ics_cmd, values["InitCondFile"], work)
        except RuntimeError as e:  # a finding for the table, not the end of the other runs
            print(f"{param.stem:14s} {setup:12s} {e}", flush=True)
            rows[param.stem] = f"| {param.stem} | {setup} | | | | | | | **ICs failed**: {str(e).splitlines()[0]} | | |"
            continue
        dt = float(values["MaxSizeTimestep"])
        full_steps = round(float(values["TimeMax"]) / dt)
        run_dir = work / param.stem
        run_dir.mkdir(parents=True, exist_ok=True)
        values.update(InitCondFile=str(ics), OutputDir=str(run_dir / "out"),
                      TimeMax=f"{a.steps * dt:.12g}", TimeBetSnapshot=f"{1000 * dt:.12g}",
                      TimeOfFirstSnapshot=f"{1000 * dt:.12g}", TimeBetStatistics=f"{a.steps * dt:.12g}")
        p = run_dir / "timing.param"
        p.write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
        proc, wall, cpu, load = run_gcturb(exe, p, run_dir)
        if proc.returncode != 0:
            print(f"{param.stem:14s} {setup:12s} run failed ({proc.returncode}): {proc.stderr.strip()[-300:]}")
            rows[param.stem] = (f"| {param.stem} | {setup} | | | | | | | **failed** ({proc.returncode}): "
                                f"{proc.stderr.strip()[-200:].replace('|', '/').replace(chr(10), ' ')} | {load:.1f} | |")
            write_section(a.markdown, title, preamble + TABLE_HEADER + "\n" + "\n".join(rows[k] for k in sorted(rows)))
            continue
        tot = cpu_totals(run_dir / "out" / "cpu.txt")
        steps = sorted(tot)
        per_step = (tot[steps[-1]] - tot[steps[0]]) / max(1, steps[-1] - steps[0])
        n = int(snapshot.read_header(str(ics))["NumPart_Total"][0])
        hours = per_step * full_steps / 3600
        print(f"{param.stem:14s} {setup:12s} {n:8d} {t_ics:6.0f} {wall - tot[steps[-1]]:8.1f} {per_step:8.2f} "
              f"{full_steps:8d} {hours:10.0f} h ({hours / 24:4.0f} d) {load:5.1f} {cpu:6.0f}", flush=True)
        print(f"full-run {param.stem} {n} {per_step:.4g} {full_steps} {hours:.4g} {load:.1f}", flush=True)
        rows[param.stem] = (f"| {param.stem} | {setup} | {n} | {t_ics:.0f} | {wall - tot[steps[-1]]:.1f} | "
                            f"{tot[steps[0]]:.0f} | {per_step:.2f} | {full_steps} | "
                            f"{hours:.0f} h = {hours / 24:.1f} d | {load:.1f} | {cpu:.0f} |")
        write_section(a.markdown, title, preamble + TABLE_HEADER + "\n" + "\n".join(rows[k] for k in sorted(rows)))


if __name__ == "__main__":
    main()
