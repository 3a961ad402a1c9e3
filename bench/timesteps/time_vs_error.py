#!/usr/bin/env python3
"""Run time against error of individual time steps, for a scene's quick run: the thesis's fixed
step (the reference) against individual steps (IndividualTimesteps 1, TimestepLimiter 1) at
ErrTolIntAccuracy eta and MaxSizeTimestep k x the fixed step, from the ICs or from an evolved
snapshot, over --myr of simulated time.

The error is that of what the thesis measures, at the end of the run, against the reference run
with the scene's cube seed (TurbSeed 1):
  - the density PDF: the lognormal fit's mu and sigma (thesis eq. 2.17; analysis.pdf);
  - the mass inside the cylinder R (CMZ 30 pc, the ICs' cavity; ring 100 pc, inside the nuclear
    ring; CND 2 pc, the disk's inner edge),
    its difference as a fraction of the gas mass (the CMZ's cavity is empty at the start);
  - L_z, the total angular momentum (inertial frame);
  - the face-on column-density map: rms over the pixels of log10 N(run) - log10 N(reference).
Turbulent runs are chaotic, so an error matters only beyond what the cube seed alone changes:
the seed spread is the same measure between the reference and a fixed-step run with TurbSeed 2.
Each run also gives its wall time and its force evaluations (timings.txt's Nf summed: the
particle-steps with a force computation).

With individual steps the sources keep their times: the scene's step mode (CMZ: N_t = 2)
injects every N_t x SourceTimestep with SourceTimestep = the fixed step (docs/physics.md,
"Sources with individual time steps"); time mode (CND) is unchanged.

    python3 bench/timesteps/time_vs_error.py --scene cmz [--start SNAP] [--myr 0.5] [--floor] [--json F]
    python3 bench/timesteps/time_vs_error.py --scene cmz --start SNAP --alternate fixed_seed_1 eta_0.025_max_32x
    python3 bench/timesteps/time_vs_error.py --scene cmz_1e5 --start SNAP --alternate ... --layouts 2x1 1x2
            (the full run's parameter file on a 1e5-particle state, each setting on its own
            ranks x threads; also prints the ratio of the steps' seconds)
    python3 bench/timesteps/time_vs_error.py --plot F.json [F2.json ...] --png docs/figures/x.png
    python3 bench/timesteps/time_vs_error.py --table F.json

--build: binaries of the scene's setup (default build/<setup>, made first). The machine is
shared: wall times of one invocation are comparable only as ratios to its own reference.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from support import MPIRUN, read_parameters  # noqa: E402
from analysis import angular_momentum, common, maps, pdf, profiles  # noqa: E402

KYR = 0.001022712  # code time of 1000 yr (pc, km/s units)
SCENES = {
    "cmz": dict(setup="cmz", param="paramfiles/cmz/cmz_fiducial_quick.param", step=KYR, radius_pc=30.0,
                ics=["cmz", "--scale", "0.02", "--cube-points", "32"]),
    "ring": dict(setup="ring", param="paramfiles/ring/SBLT_quick.param", step=KYR, radius_pc=100.0,
                 ics=["ring", "--omega-bar", "40", "--sound-speed", "0.6", "--scale", "0.04"]),
    # STS-t100-47: kicks every 100 yr, so the seed spread grows within a short run (LTS-t5-49
    # injects every 0.1 Myr) and the sources' cost with individual steps shows
    # the fiducial run's own file (its 128^3 cube library) on 1e5 particles, for the extrapolation
    # of the full run (docs/scene_runs.md)
    "cmz_1e5": dict(setup="cmz", param="paramfiles/cmz/cmz_fiducial.param", step=KYR, radius_pc=30.0,
                    ics=["cmz", "--scale", "0.1"]),
    "cnd": dict(setup="cnd", param="paramfiles/cnd/STS-t100-47_quick.param", step=0.1 * KYR, radius_pc=2.0,
                ics=["cnd", "--scale", "0.03"]),
}
ETAS = (0.0125, 0.025, 0.05)
FACTORS = (2, 8, 32, 64)


def settings(scene, etas, factors, floor=False):
    """The reference, the seed spread and the individual-step settings; with floor, the
    individual steps take the fixed step as MinSizeTimestep with NoStopBelowMinTimestep 1 (no
    particle steps below the thesis's step, as under the fixed step; docs/parameters.md)."""
    step = SCENES[scene]["step"]
    runs = {"fixed seed 1": {}, "fixed seed 2": {"TurbSeed": "2"}}
    for eta in etas:
        for k in factors:
            s = {"MaxSizeTimestep": repr(k * step), "MinSizeTimestep": "0", "IndividualTimesteps": "1",
                 "TimestepLimiter": "1", "ErrTolIntAccuracy": repr(eta), "SourceTimestep": repr(step)}
            if floor:
                s.update(MinSizeTimestep=repr(step), NoStopBelowMinTimestep="1")
            runs[f"eta {eta} max {k}x" + (" floor" if floor else "")] = s
    return runs


def measure(path, radius_pc, width_pc=None, npix=128):
    path = str(path)
    args = pdf.build_parser().parse_args([path])
    snap = common.load(path, args, (0,), need=("Density", "SmoothingLength"))
    d = pdf.measure(snap, args)
    r_cyl, _ = profiles.radii(snap, (0.0, 0.0, 0.0), False)
    m_msun = snap.mass * snap.units.msun
    am = angular_momentum.build_parser().parse_args([path])
    j = angular_momentum.specific_angular_momentum(snap, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                                   common.frame_omega_of(snap, am))
    if width_pc is None:
        width_pc = maps.default_width(snap, (0.0, 0.0, 0.0))
    n_col, _ = maps.column_density_map(snap, (0.0, 0.0, 0.0), 0.0, 0.0, width_pc, npix)
    return dict(mu=float(d["fit_mu"]), sigma=float(d["fit_sigma"]),
                m_in=float(profiles.enclosed_mass(r_cyl, m_msun, radius_pc)), m_gas=float(m_msun.sum()),
                lz=float(np.sum(m_msun * j[:, 2])), width_pc=width_pc), n_col


def errors(m, n_col, ref, ref_col):
    both = (n_col > 0) & (ref_col > 0)
    return dict(mu=abs(m["mu"] - ref["mu"]), sigma=abs(m["sigma"] - ref["sigma"]) / ref["sigma"],
                m_in=abs(m["m_in"] - ref["m_in"]) / ref["m_gas"], lz=abs(m["lz"] / ref["lz"] - 1.0),
                log_n_rms=float(np.sqrt(np.mean((np.log10(n_col[both]) - np.log10(ref_col[both])) ** 2))))


def step_seconds(d):
    """The wall seconds of the steps: cpu.txt's cumulative total at the last step (start-up,
    the ICs and the cube library excluded)."""
    last = (d / "out/cpu.txt").read_text().splitlines()[-1]
    return float(last.split()[0])


def run_all(a):
    scene = SCENES[a.scene]
    build = a.build.resolve() if a.build else ROOT / "build" / scene["setup"]
    if not a.build:
        subprocess.run(["make", "-s", "-j2", f"SETUP={scene['setup']}"], cwd=ROOT, check=True)
    results = {}
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp())
    work.mkdir(parents=True, exist_ok=True)
    t_begin = 0.0
    ics = work / "ics.hdf5"
    if a.start:
        import h5py
        with h5py.File(a.start) as f:
            t_begin = float(f["Header"].attrs["Time"])
        if not ics.exists():
            ics.symlink_to(a.start.resolve())
    elif not ics.exists():
        subprocess.run([str(build / "gcturb-ics"), *scene["ics"], "-o", str(work / "ics")], check=True,
                       capture_output=True)
    t_end = t_begin + a.myr * 1000 * KYR

    def run_one(name, overrides, ranks=a.ranks, threads=1):
        """Runs one setting in its directory on `ranks` MPI ranks of `threads` threads (OpenMP
        and the SPH pool); returns (wall seconds, the directory)."""
        d = work / name.replace(" ", "_")
        shutil.rmtree(d / "out", ignore_errors=True)
        d.mkdir(exist_ok=True)
        values = read_parameters(ROOT / scene["param"])
        values.update(InitCondFile=str(ics), OutputDir="out", TimeBegin=repr(t_begin), TimeMax=repr(t_end),
                      TimeOfFirstSnapshot=repr(t_end), TimeBetSnapshot=repr(t_end), TimeBetStatistics=repr(t_end),
                      CpuTimeBetRestartFile="1e9", TimeLimitCPU="1e9")
        values.update(overrides)
        (d / "run.param").write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
        cmd = [str(build / "gcturb"), "run.param"]
        if ranks > 1:
            cmd = MPIRUN + ["-np", str(ranks)] + cmd
        start = time.perf_counter()
        subprocess.run(cmd, cwd=d, check=True, capture_output=True, env=dict(os.environ, OMP_NUM_THREADS=str(threads)))
        return time.perf_counter() - start, d

    every = settings(a.scene, a.etas, a.factors, a.floor)
    if a.alternate:
        # Wall time as a ratio of alternating runs (A B A B ...): the machine's load changes
        # between minutes, not within one pair.
        first, second = (n.replace("_", " ") for n in a.alternate)
        # each setting on its own layout (RANKSxTHREADS), default --ranks x 1
        layout = [tuple(int(v) for v in spec.split("x")) for spec in (a.layouts or [f"{a.ranks}x1"] * 2)]
        ratios, step_ratios = [], []
        for _ in range(a.repeat):
            wall_a, d_a = run_one(first, every[first], *layout[0])
            wall_b, d_b = run_one(second, every[second], *layout[1])
            steps_a, steps_b = step_seconds(d_a), step_seconds(d_b)
            ratios.append(wall_a / wall_b)
            step_ratios.append(steps_a / steps_b)
            print(f"{first}: {wall_a:.1f} s ({steps_a:.1f} s in steps), {second}: {wall_b:.1f} s "
                  f"({steps_b:.1f} s in steps), ratio {wall_a / wall_b:.2f} (steps {steps_a / steps_b:.2f})",
                  flush=True)
        for what, r in (("wall", ratios), ("steps", step_ratios)):
            print(f"{what}({first}) / {what}({second}): median {np.median(r):.2f}, range {min(r):.2f}-"
                  f"{max(r):.2f} over {a.repeat} pairs")
        print("BENCH " + json.dumps(dict(bench="time_vs_error_alternate", scene=a.scene, pair=[first, second],
                                         ratios=ratios, step_ratios=step_ratios, layouts=layout,
                                         machine=os.uname().nodename)))
        return
    ref = ref_col = None
    for name, overrides in every.items():
        wall, d = run_one(name, overrides)
        lines = (d / "out/timings.txt").read_text().splitlines()
        forces = sum(int(line.split()[1]) for line in lines if line.startswith("Nf="))
        steps = sum(1 for line in lines if line.startswith("Step="))
        snap = sorted((d / "out").glob("snapshot_*.hdf5"))[-1]
        m, n_col = measure(snap, scene["radius_pc"], ref["width_pc"] if ref else None)
        if ref is None:
            ref, ref_col = m, n_col
        results[name] = dict(steps=steps, force_evaluations=forces, wall_seconds=wall, measures=m,
                             errors=errors(m, n_col, ref, ref_col), settings=overrides)
        e = results[name]["errors"]
        print(f"{name:24s} {steps:7d} steps {forces:11d} forces {wall:8.1f} s  err: mu {e['mu']:.3g} "
              f"sigma {e['sigma']:.3g} M(<R) {e['m_in']:.3g} Lz {e['lz']:.3g} logN {e['log_n_rms']:.3g}", flush=True)
    out = dict(bench="time_vs_error", scene=a.scene, start=str(a.start) if a.start else None, t_begin=t_begin,
               myr=a.myr, ranks=a.ranks, machine=os.uname().nodename, runs=results)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))
    print("BENCH " + json.dumps(out))


def plot(files, png):
    plt = common.pyplot()
    data = [json.loads(Path(f).read_text()) for f in files]
    keys = ("mu", "sigma", "m_in", "lz", "log_n_rms")
    labels = {"mu": "PDF fit mu (abs.)", "sigma": "PDF fit sigma (rel.)", "m_in": "M(<R) / M_gas",
              "lz": "L_z (rel.)", "log_n_rms": "rms log10 N"}
    fig, axes = plt.subplots(len(data), len(keys), figsize=(3.2 * len(keys), 3.0 * len(data)), squeeze=False)
    for row, d in zip(axes, data):
        runs = d["runs"]
        ref = runs["fixed seed 1"]
        spread = runs["fixed seed 2"]["errors"]
        title = f"{d['scene']} from t = {d['t_begin'] / KYR / 1000:.2g} Myr, {d['myr']} Myr"
        colours = {0.0125: "tab:blue", 0.025: "tab:orange", 0.05: "tab:green"}
        for ax, k in zip(row, keys):
            labelled = set()
            for name, r in runs.items():
                if not name.startswith("eta"):
                    continue
                eta, factor = float(name.split()[1]), name.split()[3]
                x, y = r["wall_seconds"] / ref["wall_seconds"], max(r["errors"][k], 1e-6)
                ax.scatter(x, y, color=colours.get(eta, "k"), s=14,
                           label=f"ErrTolIntAccuracy {eta}" if eta not in labelled else None)
                labelled.add(eta)
                ax.annotate(factor, (x, y), fontsize=6, xytext=(2, 2), textcoords="offset points")
            ax.axhline(max(spread[k], 1e-6), color="k", ls="--", lw=0.8, label="seed spread (fixed step)")
            ax.set_xlim(0, 1.05)
            ax.set_yscale("log")
            ax.set_xlabel("wall time / the fixed step's")
            ax.set_title(f"{labels[k]}\n{title}", fontsize=8)
        row[0].legend(fontsize=6)
    fig.tight_layout()
    common.save_figure(fig, png)


def table(path):
    """A markdown table of one results file: every setting's cost and errors, and the seed spread."""
    d = json.loads(Path(path).read_text())
    runs = d["runs"]
    ref = runs["fixed seed 1"]
    lines = [f"{d['scene']}, from t = {d['t_begin'] / KYR / 1000:.3g} Myr for {d['myr']} Myr, {d['ranks']} rank(s):",
             "",
             "| setting | steps | force evaluations | fewer than fixed | wall / fixed | mu | sigma (rel.) | "
             "M(<R)/M_gas | L_z (rel.) | rms log10 N |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in runs.items():
        e = r["errors"]
        label = "seed spread (fixed, TurbSeed 2)" if name == "fixed seed 2" else name
        lines.append(f"| {label} | {r['steps']} | {r['force_evaluations']:,} | "
                     f"{ref['force_evaluations'] / r['force_evaluations']:.1f}x | "
                     f"{r['wall_seconds'] / ref['wall_seconds']:.2f} | {e['mu']:.2g} | {e['sigma']:.2g} | "
                     f"{e['m_in']:.2g} | {e['lz']:.2g} | {e['log_n_rms']:.3g} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", choices=sorted(SCENES), default="cmz")
    ap.add_argument("--start", type=Path, help="an evolved snapshot to begin from (default: new ICs at t = 0)")
    ap.add_argument("--myr", type=float, default=0.5)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--etas", type=float, nargs="+", default=ETAS)
    ap.add_argument("--factors", type=int, nargs="+", default=FACTORS, help="MaxSizeTimestep / the fixed step")
    ap.add_argument("--build", type=Path)
    ap.add_argument("--floor", action="store_true",
                    help="individual steps no shorter than the fixed step (MinSizeTimestep, NoStopBelowMinTimestep 1)")
    ap.add_argument("--work", help="directory for the runs (default: a new temporary one)")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--plot", nargs="+", help="plot these results files instead of running")
    ap.add_argument("--alternate", nargs=2, metavar="SETTING",
                    help="instead: run these two settings (e.g. fixed_seed_1 eta_0.025_max_32x) alternately")
    ap.add_argument("--repeat", type=int, default=3, help="pairs of --alternate runs")
    ap.add_argument("--layouts", nargs=2, metavar="RANKSxTHREADS",
                    help="--alternate: ranks x threads of each of the two settings (e.g. 2x1 1x2; default --ranks x 1)")
    ap.add_argument("--png", default="docs/figures/time_vs_error.png")
    ap.add_argument("--table", help="print the markdown table of this results file instead of running")
    a = ap.parse_args()
    if a.table:
        print(table(a.table))
    elif a.plot:
        plot(a.plot, a.png)
    else:
        run_all(a)


if __name__ == "__main__":
    main()
