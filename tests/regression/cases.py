#!/usr/bin/env python3
"""The regression cases: one small run per scene (a few thousand particles, STEPS fixed steps,
2 MPI ranks, direct-summation gravity so that the result does not depend on the tree's
decomposition), made from the scene's quick parameter file with the overrides below.

    /usr/bin/python3 tests/regression/cases.py --reference      (what `make reference` runs)
    /usr/bin/python3 tests/regression/cases.py --check [names]  (run and compare, as make test)

`--reference` rewrites tests/regression/reference/<case>.hdf5 and manifest.txt (the commit it
was made from). Regenerating the references is a deliberate, reviewed act: it
refuses a working tree with uncommitted changes unless --allow-dirty is given.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from compare import Incomparable, compare  # noqa: E402

REFERENCE_DIR = ROOT / "tests/regression/reference"
MPIRUN = ["mpirun", "--allow-run-as-root", "--oversubscribe"]
STEPS = 30
RANKS = 2

CASES = {
    # 10 clouds of 300 particles of 1000 Msun: bar + rotating frame, self-gravity, P_ext and
    # an injection every 2 steps (the fiducial CMZ, thesis §2.3-2.5)
    "cmz": dict(setup="cmz", param="paramfiles/cmz/cmz_fiducial_quick.param",
                ics=["cmz", "--clouds", "10", "--scale", "0.03", "--cube-points", "8"], overrides={}),
    # SBHT: 3077 ring particles, self-gravity, an injection every 2 steps (Table 3.1)
    "ring": dict(setup="ring", param="paramfiles/ring/SBHT_quick.param",
                 ics=["ring", "--scale", "0.004"], overrides={}),
    # LTS-t5-50: 3000 CND particles, one active quadrant (F = rho^-1/4), the outflow; an
    # injection every 10 steps (1000 yr) instead of 1e5 yr, so that the run contains three
    "cnd": dict(setup="cnd_lts", param="paramfiles/cnd/LTS-t5-50_quick.param",
                ics=["cnd", "--scale", "0.003"], overrides={"TurbTimeBetweenInjections": "steps:10"}),
    # the cnd case with the CND's inner edge at 1 pc instead of 1.5 (thesis §4.3), so that gas
    # lies inside R_out = 1.5 pc and the outflow (eq. 4.7) acts from the first step; an
    # injection every 7 steps, so that the last step's velocities are the outflow's alone
    "cnd_outflow": dict(setup="cnd_lts", param="paramfiles/cnd/LTS-t5-50_quick.param",
                        ics=["cnd", "--scale", "0.003", "--r-min", "1.0"],
                        overrides={"TurbTimeBetweenInjections": "steps:7"}),
    # the cmz case with the octree (GravitySolver tree, Gadget-2's relative criterion,
    # ErrTolForceAcc 0.005, the value of the scene files when its reference was made): its force
    # depends on the decomposition, which is the same on every run on RANKS ranks, so
    # compare.py's tolerances hold (README.md: the measured rerun)
    "cmz_tree": dict(setup="cmz", param="paramfiles/cmz/cmz_fiducial_quick.param",
                     ics=["cmz", "--clouds", "10", "--scale", "0.03", "--cube-points", "8"],
                     overrides={"GravitySolver": "tree", "ErrTolForceAcc": "0.005"}),
}


def read_parameters(path):
    """Key -> value of a Gadget-style parameter file, in file order (comments dropped)."""
    values = {}
    for line in Path(path).read_text().splitlines():
        words = line.split("%")[0].split()
        if words:
            values[words[0]] = " ".join(words[1:])
    return values


def write_case_parameters(case, workdir, overrides=None):
    values = read_parameters(ROOT / case["param"])
    dt = float(values["MaxSizeTimestep"])
    t_end = f"{STEPS * dt:.12g}"
    # energy.txt every step: the physical checks of test_regression.py read the budget per step
    values.update(InitCondFile="ics.hdf5", OutputDir="out", TimeMax=t_end, TimeBetSnapshot=t_end,
                  TimeBetStatistics=f"{dt:.12g}", GravitySolver="direct", OutputInDoublePrecision="1")
    if "TurbLibraryPoints" in values:
        values["TurbLibraryPoints"] = "16"  # a cheap library: the regression is about the code
    for k, v in {**case["overrides"], **(overrides or {})}.items():
        values[k] = f"{int(v.split(':')[1]) * dt:.12g}" if str(v).startswith("steps:") else str(v)
    path = Path(workdir) / "case.param"
    path.write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
    return path


def run_case(name, workdir, build_root=ROOT / "build", overrides=None):
    """Makes the case's ICs, runs it; returns the last snapshot's path."""
    case = CASES[name]
    build = Path(build_root) / case["setup"]
    for exe in ("gcturb", "gcturb-ics"):
        if not (build / exe).exists():
            raise FileNotFoundError(f"{build / exe} is missing: make SETUP={case['setup']}")
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    subprocess.run([str(build / "gcturb-ics"), *case["ics"], "-o", str(workdir / "ics")], check=True,
                   capture_output=True, text=True)
    param = write_case_parameters(case, workdir, overrides)
    proc = subprocess.run(MPIRUN + ["-np", str(RANKS), str(build / "gcturb"), str(param)], cwd=workdir,
                          capture_output=True, text=True, timeout=600, env=dict(os.environ, OMP_NUM_THREADS="1"))
    if proc.returncode != 0:
        raise RuntimeError(f"case {name}: gcturb failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    snaps = sorted((workdir / "out").glob("snapshot_*.hdf5"))
    if not snaps:
        raise RuntimeError(f"case {name}: no snapshot in {workdir / 'out'}")
    return snaps[-1]


def make_references(names, allow_dirty):
    status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    if status and not allow_dirty:
        sys.exit("make reference: the working tree has uncommitted changes; commit first (references must come "
                 "from a committed state of the code), or pass --allow-dirty")
    commit = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    REFERENCE_DIR.mkdir(parents=True, exist_ok=True)
    lines = [f"# regression references: {STEPS} steps on {RANKS} ranks, made by `make reference` from {commit}"]
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            snap = run_case(name, tmp)
            shutil.copyfile(snap, REFERENCE_DIR / f"{name}.hdf5")
        lines.append(f"{name}.hdf5  setup {CASES[name]['setup']}  from {CASES[name]['param']}")
        print(f"reference: wrote {REFERENCE_DIR / (name + '.hdf5')}")
    (REFERENCE_DIR / "manifest.txt").write_text("\n".join(lines) + "\n")


def check(names, overrides=None):
    failed = False
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            snap = run_case(name, tmp, overrides=overrides)
            try:
                report, failures = compare(REFERENCE_DIR / f"{name}.hdf5", snap)
            except Incomparable as e:
                report, failures = [], [str(e)]
        print(f"== {name}\n" + "\n".join(report))
        for f in failures:
            print(f"FAIL {name}: {f}")
        failed = failed or bool(failures)
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", default=list(CASES))
    ap.add_argument("--reference", action="store_true", help="rewrite the reference snapshots")
    ap.add_argument("--allow-dirty", action="store_true")
    ap.add_argument("--check", action="store_true", help="run the cases and compare with the references")
    ap.add_argument("--set", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
                    help="override a parameter of the check runs (e.g. --set ArtBulkViscConst 0.5)")
    a = ap.parse_args()
    if a.reference:
        make_references(a.names, a.allow_dirty)
        return 0
    return check(a.names, dict(a.set))


if __name__ == "__main__":
    sys.exit(main())
