"""How far runs on 2 and 3 ranks end from the 1-rank run, with RankCountInvariant 0 and 1
(docs/architecture.md, "Results independent of the rank count"): the CMZ quick state
(gcturb-ics cmz --scale 0.02, SETUP=cmz, paramfiles/cmz/cmz_fiducial_quick.param with a 16^3
cube library), N fixed steps, the last snapshot in double precision; printed per rank count
and dataset: "identical" or the largest difference over the largest value.

    make SETUP=cmz
    /usr/bin/python3 bench/modules/rank_invariant_check.py [--steps 100] [--invariant 0 1]"""
import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from support import binary, read_parameters, run_gcturb, write_parameters  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--scale", type=float, default=0.02)
    ap.add_argument("--invariant", type=int, nargs="+", default=[0, 1])
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rank_invariant_check_"))
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--scale", str(args.scale), "-o", str(work / "ics.hdf5")],
                   check=True, capture_output=True)
    base = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = float(base["MaxSizeTimestep"])
    t_max = repr(args.steps * dt)
    base.update({"InitCondFile": "ics.hdf5", "OutputDir": "out", "TimeMax": t_max, "TimeBetSnapshot": t_max,
                 "TimeBetStatistics": t_max, "TurbLibraryPoints": 16, "TurbKMax": 16, "OutputInDoublePrecision": 1})
    for invariant in args.invariant:
        result = {}
        for ranks in (1, 2, 3):
            d = work / f"i{invariant}_r{ranks}"
            d.mkdir()
            (d / "ics.hdf5").symlink_to(work / "ics.hdf5")
            run_gcturb(write_parameters(d / "run.param", dict(base, RankCountInvariant=invariant)), ranks=ranks,
                       setup="cmz", timeout=3600)
            with h5py.File(sorted((d / "out").glob("snapshot_*.hdf5"))[-1]) as f:
                g = f["PartType0"]
                order = np.argsort(g["ParticleIDs"][:])
                result[ranks] = {k: g[k][:][order] for k in ("Coordinates", "Velocities", "Density", "SmoothingLength")}
        for ranks in (2, 3):
            for key, a in result[1].items():
                b = result[ranks][key]
                diff = "identical" if np.array_equal(a, b) else f"{np.max(np.abs(a - b)) / np.max(np.abs(a)):.2e}"
                print(f"BENCH rank_invariant_check invariant={invariant} ranks={ranks} steps={args.steps} "
                      f"dataset={key} difference={diff}")


if __name__ == "__main__":
    main()
