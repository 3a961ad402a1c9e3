#!/usr/bin/env python3
"""What individual time steps save: a CMZ quick-like run (SETUP=cmz, gcturb-ics cmz
--scale 0.02, 2e4 particles, paramfiles/cmz/cmz_fiducial_quick.param with a 16^3 cube
library) to 0.5 Myr with the fixed 1 kyr step, the global adaptive step and individual
steps (IndividualTimesteps 1), both with MaxSizeTimestep 1 kyr (--max-kyr). Prints the steps, the force
evaluations (timings.txt's Nf summed: active particle-steps) and the wall time of each.

The turbulence is injected every TurbTimeBetweenInjections 2 kyr (N_t counts steps, which
differ between the three): with the global step at the first step end at or after each time,
with individual steps at each time on every particle (docs/physics.md, "Sources with
individual time steps"). With individual steps the SPH passes and the gravity walk take the
active particles only. The run time against the error of what the thesis measures:
bench/timesteps/time_vs_error.py.

    python3 bench/timesteps/run.py [--scale 0.02] [--myr 0.5] [--ranks 1] [--build DIR] [--start SNAP]

--build: a directory with gcturb and gcturb-ics of SETUP=cmz (default: build/cmz, made first).
--start: begin from this snapshot (an evolved state, e.g. a quick run's 5-Myr output) at its
time instead of from new ICs.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from support import MPIRUN, read_parameters  # noqa: E402

KYR = 0.001022712  # code time (pc, km/s)


def runs(max_step):
    return {"fixed 1 kyr": {"MaxSizeTimestep": KYR, "MinSizeTimestep": KYR},
            "global adaptive": {"MaxSizeTimestep": max_step, "MinSizeTimestep": 1e-8, "IndividualTimesteps": 0},
            "individual": {"MaxSizeTimestep": max_step, "MinSizeTimestep": 1e-8, "IndividualTimesteps": 1}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scale", type=float, default=0.02)
    ap.add_argument("--myr", type=float, default=0.5)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--max-kyr", type=float, default=1.0, help="MaxSizeTimestep of the adaptive runs")
    ap.add_argument("--build", type=Path, help="binaries to use (default: make SETUP=cmz, build/cmz)")
    ap.add_argument("--start", type=Path, help="a snapshot to begin from (default: new ICs at t = 0)")
    a = ap.parse_args()
    build = a.build.resolve() if a.build else ROOT / "build/cmz"
    if not a.build:
        subprocess.run(["make", "-s", "-j2", "SETUP=cmz"], cwd=ROOT, check=True)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t_begin = 0.0
        if a.start:
            import h5py
            with h5py.File(a.start) as f:
                t_begin = float(f["Header"].attrs["Time"])
            (tmp / "ics.hdf5").symlink_to(a.start.resolve())
        else:
            subprocess.run([str(build / "gcturb-ics"), "cmz", "--scale", str(a.scale), "--cube-points", "32",
                            "-o", str(tmp / "ics")], check=True, capture_output=True)
        t_end = t_begin + a.myr * 1000 * KYR
        for name, overrides in runs(a.max_kyr * KYR).items():
            d = tmp / name.replace(" ", "_")
            d.mkdir()
            values = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
            values.update(InitCondFile=str(tmp / "ics.hdf5"), OutputDir="out", TimeBegin=repr(t_begin), TimeMax=repr(t_end),
                          TimeBetSnapshot=repr(t_end), TimeBetStatistics=repr(t_end), TurbLibraryPoints="16",
                          TurbStepsBetweenInjections="0", TurbTimeBetweenInjections=repr(2 * KYR))
            values.update({k: str(v) for k, v in overrides.items()})
            (d / "run.param").write_text("".join(f"{k:32s} {v}\n" for k, v in values.items()))
            cmd = [str(build / "gcturb"), "run.param"]
            if a.ranks > 1:
                cmd = MPIRUN + ["-np", str(a.ranks)] + cmd
            start = time.perf_counter()
            subprocess.run(cmd, cwd=d, check=True, capture_output=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
            wall = time.perf_counter() - start
            lines = (d / "out/timings.txt").read_text().splitlines()
            forces = sum(int(line.split()[1]) for line in lines if line.startswith("Nf="))
            steps = sum(1 for line in lines if line.startswith("Step="))
            cpu = [float(v) for v in (d / "out/cpu.txt").read_text().splitlines()[-1].split()]
            results[name] = dict(steps=steps, force_evaluations=forces, wall_seconds=wall,
                                 gravity_seconds=cpu[1], hydro_seconds=cpu[2])
            print(f"{name:16s} {steps:7d} steps {forces:11d} force evaluations {wall:8.1f} s "
                  f"(gravity {cpu[1]:.1f} s, SPH {cpu[2]:.1f} s)", flush=True)
    print("BENCH " + json.dumps({"bench": "timesteps", "scale": a.scale, "myr": a.myr, "ranks": a.ranks,
                                 "start": str(a.start) if a.start else None,
                                 "max_kyr": a.max_kyr,
                                 "runs": results}))


if __name__ == "__main__":
    main()
