#!/usr/bin/env python3
"""Run each quick scene run (paramfiles/{cmz,ring,cnd}/
*_quick.param) to completion on 2 ranks and check that it completed.

    /usr/bin/python3 scripts/run_quick_runs.py [--work /tmp/gcturb-quick-runs] [RUN ...]

Builds nothing (make SETUP=<setup> first; the script says which is missing). For each run:
makes the ICs with the command in the parameter file's header (once per distinct command),
runs the parameter file unchanged but for InitCondFile and OutputDir (work/<run>/out) under
`mpirun -np 2` at nice 10, and checks that it completed: exit status 0, the last snapshot's
time is TimeMax, no NaN or inf in any field of the last snapshot, energy.txt is there.

It records wall and CPU seconds (all ranks), the steps and the wall seconds per step (cpu.txt,
steps 2..N: step 1 includes the first density solve), and from energy.txt and the last
snapshot: the gas mass left M/M0, the change of the mechanical energy (kinetic + potential +
the rotating frame's centrifugal term: the Jacobi integral of an isothermal run) and the
energy the kicks injected and the outflow added, all over the initial kinetic energy K0
(the potential's zero is arbitrary: the bar's is positive), so that the energy the run
dissipated (shocks, the isothermal equation of state) is E_in + E_out - dE; the maximum
density n_max (cm^-3, with the file's MeanMolecularWeight) and the peak of the face-on
column-density map (cm^-3 pc). The map (analysis.maps, 600 px, face-on) of the last
snapshot goes to docs/figures/quick_runs/<run>.png; the table to docs/scene_runs.md, section
"Quick runs" (rows of runs not run this time are kept). One line per run is printed too,
machine-readable: `quick-run <name> <particles> <steps> <wall s> <s/step> <completed>`.
"""
import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from scene_runs import (ROOT, be_nice, cpu_totals, existing_rows, header_commands, machine, make_ics,
                        read_parameters, run_gcturb, scene_params, write_section)
from analysis import snapshot  # noqa: E402  (scene_runs puts ROOT on sys.path)

PROTON_MASS_G = 1.67262192e-24
# energy.txt columns (docs/formats.md, 0-based): potential, kinetic, gas mass, injected by the
# kicks, added by the outflow, the rotating frame's centrifugal energy
E_POT, E_KIN, M_GAS, E_TURB, E_OUTFLOW, E_CENTRIFUGAL = 2, 3, 22, 29, 30, 31
TABLE_HEADER = ("| run | setup | particles | steps | wall s | CPU s | s/step | load | completed | "
                "M_gas/M0 | dE/K0 | E_in/K0 | E_out/K0 | n_max cm^-3 | N_max cm^-3 pc | map |\n"
                "|---|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---|")


def snapshots(out):
    """The run's snapshot files in order (HDF5 or format 1/2, one file each)."""
    return sorted(p for p in Path(out).glob("snapshot_*") if ".tmp" not in p.name and p.suffix != ".json")


def completion(proc, out, t_max):
    """(completed, why not): the checks of the docstring, in order."""
    if proc is None:
        return False, "timed out"
    if proc.returncode != 0:
        return False, f"exit {proc.returncode}: {proc.stderr.strip()[-400:]}"
    if not (out / "energy.txt").exists():
        return False, "no energy.txt"
    snaps = snapshots(out)
    if not snaps:
        return False, "no snapshot"
    header, parts = snapshot.read_snapshot(str(snaps[-1]))
    if abs(header["Time"] - t_max) > 1e-6 * t_max:
        return False, f"last snapshot {snaps[-1].name} at t = {header['Time']:.9g}, TimeMax = {t_max:.9g}"
    for ptype, fields in parts.items():
        for name, values in fields.items():
            bad = ~np.isfinite(values) if values.dtype.kind == "f" else np.zeros(values.shape, bool)
            if bad.any():
                return False, f"{bad.sum()} non-finite values in {name} of type {ptype} in {snaps[-1].name}"
    return True, ""


def summary(out, values):
    """Physical numbers of a completed run (see the docstring)."""
    energy = np.loadtxt(out / "energy.txt", ndmin=2)
    e_mech = energy[:, E_POT] + energy[:, E_KIN] + energy[:, E_CENTRIFUGAL]
    k0 = energy[0, E_KIN]  # the scale: the potential's zero is arbitrary (the bar's Phi > 0)
    header, parts = snapshot.read_snapshot(str(snapshots(out)[-1]))
    gas = parts[0]
    rho_cgs = float(gas["Density"].max()) * float(values["UnitMass_in_g"]) / float(values["UnitLength_in_cm"]) ** 3
    return dict(mass_left=energy[-1, M_GAS] / energy[0, M_GAS], de=(e_mech[-1] - e_mech[0]) / k0,
                e_in=energy[-1, E_TURB] / k0, e_out=energy[-1, E_OUTFLOW] / k0,
                n_max=rho_cgs / (float(values.get("MeanMolecularWeight", 2)) * PROTON_MASS_G),
                particles=int(sum(header["NumPart_Total"])))


def face_on_map(snap, stem, figure):
    """analysis.maps of the snapshot, face-on, 600 px; copies the PNG to `figure` (the CSV and
    JSON stay in the work directory). Returns the map's peak in cm^-3 pc."""
    subprocess.run([sys.executable, "-m", "analysis.maps", str(snap), "--inclination", "0", "--npix", "600",
                    "--output", str(stem)], cwd=ROOT, check=True, capture_output=True, text=True)
    figure.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(f"{stem}.png", figure)
    return json.loads(Path(f"{stem}.json").read_text())["panels"][0]["max_cm3_pc"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", help="run names, e.g. SBHT_quick (default: all 16)")
    ap.add_argument("--work", default="/tmp/gcturb-quick-runs")
    ap.add_argument("--timeout", type=float, default=3600, help="wall seconds per run before it counts as failed")
    ap.add_argument("--markdown", default=str(ROOT / "docs/scene_runs.md"))
    ap.add_argument("--figures", default=str(ROOT / "docs/figures/quick_runs"))
    a = ap.parse_args()
    be_nice()
    params = scene_params(quick=True, names=a.runs)
    work = Path(a.work)
    title = "Quick runs"
    rows = existing_rows(a.markdown, title)
    preamble = (f"`nice -n 10 /usr/bin/python3 scripts/run_quick_runs.py` (2 MPI ranks x 1 thread; last "
                f"invocation: {machine()}). Wall s per step from cpu.txt, steps 2..N; load = 1-minute load "
                "average at the start of the run (the machine is shared: wall times are those of the share the run "
                "got; CPU s are all ranks'). dE = change of kinetic + potential (+ centrifugal) energy; E_in = "
                "injected by the kicks, E_out = added by the outflow, all over the initial kinetic energy K0 "
                "(energy.txt); dissipated = E_in + E_out - dE. "
                "n_max: the densest particle; N_max: peak of the face-on column-density map.\n\n")
    print(f"{'run':18s} {'setup':12s} {'N':>6s} {'steps':>6s} {'wall s':>7s} {'s/step':>7s} {'load':>5s} completed")
    for param in params:
        setup, ics_cmd = header_commands(param)
        exe = ROOT / "build" / setup / "gcturb"
        if not exe.exists():
            print(f"{param.stem:18s} {setup:12s} missing {exe}: make SETUP={setup}", flush=True)
            continue
        values = read_parameters(param)
        t_max = float(values["TimeMax"])
        try:
            ics, _ = make_ics(ics_cmd, values["InitCondFile"], work)
        except RuntimeError as e:  # a finding for the table, not the end of the other runs
            print(f"{param.stem:18s} {setup:12s} {e}", flush=True)
            rows[param.stem] = f"| {param.stem} | {setup} | | | | | | | **no**: {str(e).splitlines()[0]} |"
            continue
        run_dir = work / param.stem
        out = run_dir / "out"
        shutil.rmtree(out, ignore_errors=True)
        run_dir.mkdir(parents=True, exist_ok=True)
        values.update(InitCondFile=str(ics), OutputDir=str(out))
        p = run_dir / "run.param"
        p.write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
        proc, wall, cpu, load = run_gcturb(exe, p, run_dir, a.timeout)
        if proc is not None:
            (run_dir / "stdout.txt").write_text(proc.stdout)
            (run_dir / "stderr.txt").write_text(proc.stderr)
        ok, why = completion(proc, out, t_max)
        tot = cpu_totals(out / "cpu.txt") if (out / "cpu.txt").exists() else {}
        steps = max(tot, default=0)
        first = min(tot, default=0)
        per_step = (tot[steps] - tot[first]) / (steps - first) if steps > first else float("nan")
        cells = [param.stem, setup]
        if ok:
            s = summary(out, values)
            figure = Path(a.figures) / f"{param.stem}.png"
            peak = face_on_map(snapshots(out)[-1], run_dir / "faceon", figure)
            link = Path(figure).resolve().relative_to(Path(a.markdown).resolve().parent)
            cells += [s["particles"], steps, f"{wall:.0f}", f"{cpu:.0f}", f"{per_step:.3f}", f"{load:.1f}", "yes",
                      f"{s['mass_left']:.4f}", f"{s['de']:+.3g}", f"{s['e_in']:.3g}", f"{s['e_out']:.3g}",
                      f"{s['n_max']:.3g}", f"{peak:.3g}", f"[png]({link})"]
        else:
            n = int(sum(snapshot.read_header(str(ics))["NumPart_Total"]))
            cells += [n, steps, f"{wall:.0f}", f"{cpu:.0f}", f"{per_step:.3f}", f"{load:.1f}",
                      "**no**: " + why.replace("|", "/").replace("\n", " ")[:300]] + [""] * 7
        rows[param.stem] = "| " + " | ".join(str(c) for c in cells) + " |"
        print(f"{param.stem:18s} {setup:12s} {cells[2]:6d} {steps:6d} {wall:7.0f} {per_step:7.3f} {load:5.1f} "
              f"{'yes' if ok else 'NO: ' + why}", flush=True)
        print(f"quick-run {param.stem} {cells[2]} {steps} {wall:.1f} {per_step:.4g} {'yes' if ok else 'no'}", flush=True)
        write_section(a.markdown, title, preamble + TABLE_HEADER + "\n" + "\n".join(rows[k] for k in sorted(rows)))


if __name__ == "__main__":
    main()
