#!/usr/bin/env python3
"""Gravity: seconds per step against force error, gcturb and SWIFT on the same particles.

The set: the CMZ clouds of `gcturb-ics cmz --seed 1 --scale S` (0.02: 2e4 particles, 0.1: 1e5)
as collisionless particles with a fixed Plummer-equivalent softening of 0.001 pc, positions
rounded to single precision once so that both codes see the same coordinates. For each
setting, two runs:
  error  three steps of 1e-9 from velocities 0 (nothing moves), the accelerations of the last
         force computation (the first one opens the tree by the geometric criterion in both
         codes) against an exact sum with the code's own softening kernel: gcturb's
         GravitySolver direct (Gadget-2's spline), SWIFT's force-check build's exact file
         (its Wendland-C2); the relative error |a - a_exact| / |a_exact| per particle, its
         median and 99th percentile;
  time   STEPS fixed steps of 1000 yr from the ICs' velocities, wall seconds per step over the
         steps after K0 from each code's own log (gcturb cpu.txt's total, SWIFT timesteps.txt's
         wall-clock column), so start-up is excluded; REPEATS alternating rounds, the median.
Settings: gcturb ErrTolForceAcc 0.0025-0.04 with TreeQuadrupoles 1 and 0 (1 rank x 2 threads,
the generic build: no external potential, no mesh); SWIFT (gravity only, 2 threads) epsilon_fmm
0.0025-0.04 with its `gadget` MAC (Gadget-4's relative criterion) and its `adaptive` one,
multipole order 4 (its default build).

    /usr/bin/python3 bench/gravity/gravity_curve.py --scale 0.02 --swift DIR/swift \\
        --swift-check DIR2/swift [--work DIR] [--steps 128] [--plot FILE.png] [--phase errors|times]

--swift: SWIFT built with --with-hydro=gadget2 --disable-mpi; --swift-check: the same built
with --enable-gravity-force-checks=K (every K-th particle gets an exact sum: 1 for 2e4, 20 for
1e5, where the sums over every particle take SWIFT minutes per step). An error run that has
finished is not run again (its directory holds `done`). Needs build/generic/gcturb and
gcturb-ics. Writes WORK/curve.json (every run's numbers) and prints the table.
"""
import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "bench" / "gravity"))
from analysis.snapshot import write_snapshot  # noqa: E402
from gravity_speed import seconds_per_step  # noqa: E402  (cpu.txt's columns per step)
from support import read_parameters, write_parameters  # noqa: E402

DT = 0.001022712          # 1000 yr in pc / (km/s)
FT_DT = 1e-9              # the error runs' steps: nothing moves
SOFTENING = 0.001         # pc, Plummer-equivalent, both codes
SWIFT_BOX = 512.0         # pc; SWIFT needs every particle inside its box (shift by half of it)
TOLERANCES = (0.0025, 0.005, 0.01, 0.02, 0.04)
UNIT_KEYS = ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s", "GravityConstantInternal")


def make_set(work, scale, ics_exe):
    """The gcturb and SWIFT ICs of the set (velocities kept and zeroed); returns N."""
    base = work / "cmz"
    if not base.with_suffix(".hdf5").exists():
        subprocess.run([str(ics_exe), "cmz", "--scale", str(scale), "--seed", "1", "-o", str(base)], check=True,
                       stdout=subprocess.DEVNULL)
    with h5py.File(base.with_suffix(".hdf5"), "r") as f:
        pos = f["PartType0/Coordinates"][...].astype(np.float32).astype(np.float64)
        vel, mass, ids = (f["PartType0/" + k][...] for k in ("Velocities", "Masses", "ParticleIDs"))
        units = dict(f["Units"].attrs)
    if np.any(np.abs(pos) > 0.45 * SWIFT_BOX):
        raise SystemExit("particles beyond SWIFT's box: widen SWIFT_BOX")
    for tag, v in (("time", vel), ("ft", np.zeros_like(vel))):
        write_snapshot(str(work / ("gcturb_%s" % tag)), {1: {"Coordinates": pos, "Velocities": v, "Masses": mass,
                                                            "ParticleIDs": ids}},
                       fmt=3, double_precision=True, units=units)
        write_swift_ics(work / ("swift_%s.hdf5" % tag), {"Coordinates": pos + SWIFT_BOX / 2,
                                                         "Velocities": v.astype(np.float32),
                                                         "Masses": mass.astype(np.float32),
                                                         "ParticleIDs": ids.astype(np.uint64)},
                        {k: v for k, v in units.items() if k.startswith("Unit ")})
    return len(ids)


def write_swift_ics(path, fields, units):
    """Type-1 particles in SWIFT's HDF5 IC layout (its box, its header attributes)."""
    npart = np.zeros(6, dtype=np.uint32)
    npart[1] = len(fields["ParticleIDs"])
    with h5py.File(path, "w") as f:
        h = f.create_group("Header")
        h.attrs.update({"BoxSize": np.full(3, SWIFT_BOX), "Flag_Entropy_ICs": np.zeros(6, dtype=np.uint32),
                        "NumFilesPerSnapshot": 1, "Time": 0.0, "Dimension": 3, "MassTable": np.zeros(6),
                        "NumPart_ThisFile": npart, "NumPart_Total": npart,
                        "NumPart_Total_HighWord": np.zeros(6, dtype=np.uint32)})
        g = f.create_group("Units")
        for k, v in units.items():
            g.attrs[k] = v
        p = f.create_group("PartType1")
        for k, v in fields.items():
            p.create_dataset(k, data=v)


def run(cmd, cwd, env=None):
    with open(cwd / "stdout.log", "w") as out, open(cwd / "stderr.log", "w") as err:
        rc = subprocess.run(cmd, cwd=cwd, stdout=out, stderr=err, env=dict(os.environ, **(env or {}))).returncode
    if rc != 0:
        raise SystemExit("%s failed (exit %d): see %s" % (" ".join(map(str, cmd)), rc, cwd))


# --- gcturb ---------------------------------------------------------------------------------

def gcturb_run(work, name, keys, kind, steps, exe):
    d = work / name
    if kind == "ft" and (d / "done").exists():   # an error run's forces do not depend on the load
        return d
    d.mkdir(parents=True, exist_ok=True)
    units = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = FT_DT if kind == "ft" else DT
    n = 3 if kind == "ft" else steps
    values = {k: units[k] for k in UNIT_KEYS}
    values.update({"InitCondFile": "../gcturb_%s.hdf5" % kind, "TimeMax": repr(n * dt), "MaxSizeTimestep": repr(dt),
                   "MinSizeTimestep": repr(dt), "TimeOfFirstSnapshot": repr(n * dt if kind == "ft" else 10 * n * dt),
                   "TimeBetSnapshot": repr(10 * n * dt), "TimeBetStatistics": repr(10 * n * dt),
                   "SofteningHalo": SOFTENING, "OutputAcceleration": 1 if kind == "ft" else 0})
    values.update(keys)
    write_parameters(d / "run.param", values)
    run([str(exe), "run.param"], d, {"OMP_NUM_THREADS": "2"})
    (d / "done").write_text("")
    return d


def gcturb_accelerations(d):
    with h5py.File(sorted((d / "out").glob("snapshot_*.hdf5"))[-1], "r") as f:
        return f["PartType1/ParticleIDs"][...], f["PartType1/Acceleration"][...]


def gcturb_seconds_per_step(d, k0):
    return seconds_per_step(d / "out" / "cpu.txt", skip=k0)[1]["total"]


# --- SWIFT ----------------------------------------------------------------------------------

def swift_yml(d, ic, mac, eps, kind, steps, units):
    dt = FT_DT if kind == "ft" else DT
    k = max(1, math.ceil(math.log2(steps + 1)))
    end = 4 * FT_DT if kind == "ft" else DT * 2 ** k   # a power-of-two time line: every step exactly dt
    text = f"""InternalUnitSystem:
  UnitMass_in_cgs:     {units['UnitMass_in_g']}
  UnitLength_in_cgs:   {units['UnitLength_in_cm']}
  UnitVelocity_in_cgs: {units['UnitVelocity_in_cm_per_s']}
  UnitCurrent_in_cgs:  1
  UnitTemp_in_cgs:     1
TimeIntegration:
  time_begin: 0.
  time_end:   {end!r}
  dt_min:     {0.999 * dt!r}
  dt_max:     {dt * (1 + 1e-6)!r}
Snapshots:
  basename:   snap
  time_first: {100 * end!r}
  delta_time: {100 * end!r}
Statistics:
  delta_time: {100 * end!r}
Restarts:
  enable:     0
InitialConditions:
  file_name:  {ic}
  periodic:   0
Gravity:
  MAC:                           {mac}
  epsilon_fmm:                   {eps}
  theta_cr:                      0.5
  eta:                           1e4
  comoving_DM_softening:         {SOFTENING}
  max_physical_DM_softening:     {SOFTENING}
  comoving_baryon_softening:     {SOFTENING}
  max_physical_baryon_softening: {SOFTENING}
"""
    if kind == "ft":
        text += "ForceChecks:\n  only_when_all_active: 0\n  only_at_snapshots:    0\n"
    (d / "swift.yml").write_text(text)


def swift_run(work, name, mac, eps, kind, steps, exe):
    d = work / name
    if kind == "ft" and (d / "done").exists():
        return d
    d.mkdir(parents=True, exist_ok=True)
    units = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    swift_yml(d, work / ("swift_%s.hdf5" % kind), mac, eps, kind, steps, units)
    run([str(exe), "--threads=2", "--self-gravity", "-n", str(2 if kind == "ft" else steps), "swift.yml"], d)
    (d / "done").write_text("")
    return d


def swift_errors(d):
    path = sorted(d.glob("gravity_checks_swift_step*_order*.dat"))[-1]
    step = re.search(r"step(\d+)", path.name).group(1)
    approx, exact = np.loadtxt(path), np.loadtxt(d / ("gravity_checks_exact_step%s.dat" % step))
    exact = exact[np.argsort(exact[:, 0])]
    approx = approx[np.argsort(approx[:, 0])]
    if not np.array_equal(approx[:, 0], exact[:, 0]):
        raise SystemExit("%s: the exact and approximate files hold different particles" % d)
    return relative_errors(approx[:, 4:7], exact[:, 4:7])


def swift_seconds_per_step(d, k0):
    rows = []
    for line in (d / "timesteps.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            c = line.split()
            rows.append((int(c[0]), float(c[12])))   # step, wall-clock ms of the step
    use = [ms for step, ms in rows if step > k0]
    return sum(use) / len(use) / 1000.0


def relative_errors(a, ref):
    e = np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1)
    return {"median": float(np.median(e)), "p99": float(np.percentile(e, 99)), "max": float(e.max())}


def error_rows(work, settings, exe, swift_check):
    """Each setting's force errors, against the code's own exact sum (the docstring)."""
    ids_ref, a_ref = gcturb_accelerations(gcturb_run(work, "gcturb_direct", {"GravitySolver": "direct"}, "ft", 3, exe))
    order = np.argsort(ids_ref)
    rows = []
    for code, family, tol, what in settings:
        name = "%s_%s_%g" % (code, family.replace(" ", "_"), tol)
        if code == "gcturb":
            ids, acc = gcturb_accelerations(gcturb_run(work, name + "_ft", what, "ft", 3, exe))
            err = relative_errors(acc[np.argsort(ids)], a_ref[order])
        else:
            err = swift_errors(swift_run(work, name + "_ft", what, tol, "ft", 2, swift_check))
        rows.append({"code": code, "family": family, "tolerance": tol, "name": name, **err})
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", type=float, default=0.02)
    ap.add_argument("--swift", type=Path)
    ap.add_argument("--swift-check", type=Path)
    ap.add_argument("--build", type=Path, default=ROOT / "build/generic")
    ap.add_argument("--work", type=Path, default=Path("/tmp/gcturb-gravity-curve"))
    ap.add_argument("--steps", type=int, default=64)
    ap.add_argument("--k0", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--phase", choices=("all", "errors", "times", "report"), default="all",
                    help="errors: the error runs only (they need no idle machine), kept in WORK/errors.json; "
                         "times: the timed runs, with the errors from there; report: the table and plot of "
                         "WORK/curve.json again")
    a = ap.parse_args()
    if a.phase != "report" and not (a.swift and a.swift_check):
        ap.error("--swift and --swift-check are needed to run (all but --phase report)")
    work = a.work / ("scale%g" % a.scale)
    work.mkdir(parents=True, exist_ok=True)
    exe = a.build / "gcturb"
    settings = [("gcturb", "quadrupoles" if q else "monopoles", tol, {"ErrTolForceAcc": tol, "TreeQuadrupoles": q})
                for q in (1, 0) for tol in TOLERANCES]
    settings += [("SWIFT", "MAC " + mac, eps, mac) for mac in ("gadget", "adaptive") for eps in TOLERANCES]
    errors_json, curve_json = work / "errors.json", work / "curve.json"
    if a.phase == "report":
        curve = json.loads(curve_json.read_text())
    else:
        n = make_set(work, a.scale, a.build / "gcturb-ics")
        if a.phase == "times":
            rows = json.loads(errors_json.read_text())
        else:
            rows = error_rows(work, settings, exe, a.swift_check)
            errors_json.write_text(json.dumps(rows, indent=1))
            if a.phase == "errors":
                return
        for row in rows:
            row["seconds"] = []
        for _ in range(a.repeats):    # alternating rounds over every setting
            for (code, family, tol, what), row in zip(settings, rows):
                if code == "gcturb":
                    d = gcturb_run(work, row["name"], what, "time", a.steps, exe)
                    row["seconds"].append(gcturb_seconds_per_step(d, a.k0))
                else:
                    d = swift_run(work, row["name"], what, tol, "time", a.steps, a.swift)
                    row["seconds"].append(swift_seconds_per_step(d, a.k0))
        for row in rows:
            row["s_per_step"] = statistics.median(row["seconds"])
        curve = {"N": n, "steps": a.steps, "k0": a.k0, "repeats": a.repeats, "rows": rows, "load": os.getloadavg()}
        curve_json.write_text(json.dumps(curve, indent=1))
    report(curve)
    if a.plot:
        plot(curve["rows"], curve["N"], a.plot)


def report(curve):
    rows = curve["rows"]
    print("N = %d, %d steps of 1000 yr (the first %d not timed), median of %d rounds; load %.2f at the end"
          % (curve["N"], curve["steps"], curve["k0"], curve["repeats"], curve["load"][0]))
    print("%-7s %-14s %8s %10s %10s %10s %12s  %s" % ("code", "setting", "tol", "median", "p99", "max", "s/step",
                                                     "rounds"))
    for r in rows:
        print("%-7s %-14s %8g %10.3g %10.3g %10.3g %12.4g  %s" % (r["code"], r["family"], r["tolerance"], r["median"],
                                                               r["p99"], r["max"], r["s_per_step"],
                                                               " ".join("%.4g" % s for s in r["seconds"])))
    # The curves: for each SWIFT setting, gcturb's fastest setting at a p99 no larger.
    gc = [r for r in rows if r["code"] == "gcturb"]
    print("SWIFT setting -> gcturb's fastest at no larger p99: time ratio gcturb / SWIFT")
    for r in rows:
        if r["code"] != "SWIFT":
            continue
        ok = [g for g in gc if g["p99"] <= r["p99"]]
        if not ok:
            print("  %s %g: no gcturb setting as accurate" % (r["family"], r["tolerance"]))
            continue
        g = min(ok, key=lambda g: g["s_per_step"])
        print("  %s %g (p99 %.3g, %.4g s) -> %s %g (p99 %.3g, %.4g s): %.2f"
              % (r["family"], r["tolerance"], r["p99"], r["s_per_step"], g["family"], g["tolerance"], g["p99"],
                 g["s_per_step"], g["s_per_step"] / r["s_per_step"]))


def plot(rows, n, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for (code, family), style in ((("gcturb", "quadrupoles"), "o-C0"), (("gcturb", "monopoles"), "s--C0"),
                                  (("SWIFT", "MAC gadget"), "^-C3"), (("SWIFT", "MAC adaptive"), "v--C3")):
        sel = [r for r in rows if r["code"] == code and r["family"] == family]
        ax.plot([r["p99"] for r in sel], [r["s_per_step"] for r in sel], style[:-2], color=style[-2:],
                label="%s, %s" % (code, family))
        for r in sel:
            ax.annotate("%g" % r["tolerance"], (r["p99"], r["s_per_step"]), fontsize=6, xytext=(3, 2),
                        textcoords="offset points")
    ax.set_xscale("log")
    ax.set_xlabel("99th percentile of |a - a_exact| / |a_exact|")
    ax.set_ylabel("wall seconds per step (2 cores)")
    ax.set_title("self-gravity, CMZ clouds, N = %d" % n, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
