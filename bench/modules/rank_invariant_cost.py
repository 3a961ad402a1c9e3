"""The cost of RankCountInvariant 1 (docs/architecture.md, "Results independent of the rank
count"): seconds of tree gravity and of SPH per step on the CMZ quick state (gcturb-ics cmz
--scale 0.02: 2e4 gas particles; SETUP=cmz: tree gravity, SPH, P_ext, the bar, the driving),
with RankCountInvariant 0 (A) and 1 (B) in alternating runs A B A B ..., on 1 and 2 ranks.
Per pair the ratio B/A of the per-step wall seconds (cpu.txt, rank 0's gravity and hydro
columns, the first step left out); printed: the median and the range of the ratios.

    make SETUP=cmz
    /usr/bin/python3 bench/modules/rank_invariant_cost.py [--steps 20] [--pairs 3] [--ranks 1 2]"""
import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from support import read_parameters, run_gcturb, write_parameters, binary  # noqa: E402


def per_step(out):
    """(gravity, hydro) wall seconds per step after the first, from cpu.txt."""
    rows = [line.split() for line in (out / "cpu.txt").read_text().splitlines() if not line.startswith("Step")]
    first, last = [float(x) for x in rows[0]], [float(x) for x in rows[-1]]
    steps = len(rows) - 1
    return (last[1] - first[1]) / steps, (last[2] - first[2]) / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--scale", type=float, default=0.02)
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rank_invariant_cost_"))
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--scale", str(args.scale), "-o",
                    str(work / "ics.hdf5")], check=True, capture_output=True)
    base = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = float(base["MaxSizeTimestep"].split()[0])
    base.update({"InitCondFile": "ics.hdf5", "TimeMax": repr(args.steps * dt), "TimeBetSnapshot": repr(10 * args.steps * dt),
                 "TimeBetStatistics": repr(10 * args.steps * dt), "TurbLibraryPoints": 16, "TurbKMax": 16})
    for ranks in args.ranks:
        ratios = {"gravity": [], "hydro": []}
        seconds = {0: [], 1: []}
        for pair in range(args.pairs):
            result = {}
            for invariant in (0, 1):
                d = work / f"r{ranks}_p{pair}_i{invariant}"
                d.mkdir()
                (d / "ics.hdf5").symlink_to(work / "ics.hdf5")
                params = write_parameters(d / "run.param", dict(base, OutputDir="out", RankCountInvariant=invariant))
                run_gcturb(params, ranks=ranks, setup="cmz", timeout=3600)
                result[invariant] = per_step(d / "out")
                seconds[invariant].append(result[invariant])
            ratios["gravity"].append(result[1][0] / result[0][0])
            ratios["hydro"].append(result[1][1] / result[0][1])
        for part, k in (("gravity", 0), ("hydro", 1)):
            r = ratios[part]
            a = statistics.median(s[k] for s in seconds[0])
            b = statistics.median(s[k] for s in seconds[1])
            print(f"BENCH rank_invariant_cost ranks={ranks} part={part} seconds_per_step_A={a:.4f} "
                  f"seconds_per_step_B={b:.4f} ratio_median={statistics.median(r):.3f} ratio_min={min(r):.3f} "
                  f"ratio_max={max(r):.3f} pairs={len(r)} steps={args.steps}")


if __name__ == "__main__":
    main()
