#!/usr/bin/env python3
"""What the compile-time modules cost.

A build without a module contains none of its code (checked with nm, as the test
tests/physics/test_module_cost.py does), so the test problems run as before. This bench
measures the same N-body problem (a Plummer sphere, direct summation, fixed steps) with the
generic build and with a build that adds the rotating Zhao bar, alternating the runs so that
machine noise hits both alike, and prints seconds per step and their ratio.

    python3 bench/modules/run.py [--n 2048] [--steps 200] [--repeats 3]
"""
import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from support import write_ics, write_parameters  # noqa: E402
from ics.plummer import plummer  # noqa: E402

BUILDS = {
    "generic (no modules)": ("build/generic", []),
    "generic + zhao_bar + rotating": ("build/bench-bar", ["SETUP=generic", "POTENTIAL=zhao_bar", "FRAME=rotating",
                                                          "BUILD=build/bench-bar"]),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=2048)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    for _, (build, flags) in BUILDS.items():
        subprocess.run(["make", "-s", "-j2", *(flags or ["SETUP=generic"])], cwd=ROOT, check=True)
    times = {name: [] for name in BUILDS}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        pos, vel, mass = plummer(a.n, seed=1)
        pos, vel = pos * 100.0, vel * 10.0  # 100 pc, 10 km/s: the bar's force is not negligible
        write_ics(tmp / "ics", pos, vel, mass * 1e6)
        dt = 1e-3
        params = write_parameters(tmp / "bench.param", {
            "InitCondFile": "ics.hdf5", "TimeMax": repr(a.steps * dt), "MaxSizeTimestep": repr(dt),
            "MinSizeTimestep": repr(dt), "TimeBetSnapshot": 1e9, "TimeOfFirstSnapshot": 1e9,
            "UnitLength_in_cm": 3.0856775814913673e18, "UnitMass_in_g": 1.98841e33,
            "UnitVelocity_in_cm_per_s": 1e5, "GravityConstantInternal": 0, "SofteningHalo": 0.5,
            "TimeBetStatistics": 1e9, "OmegaBar": 40})
        generic_params = tmp / "generic.param"
        generic_params.write_text("\n".join(l for l in params.read_text().splitlines() if not l.startswith("OmegaBar")))
        for _ in range(a.repeats):
            for name, (build, _) in BUILDS.items():
                p = params if "zhao" in name else generic_params
                start = time.perf_counter()
                subprocess.run([str(ROOT / build / "gcturb"), str(p)], cwd=tmp, check=True, capture_output=True)
                times[name].append((time.perf_counter() - start) / a.steps)
    base = min(times["generic (no modules)"])
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"Plummer N = {a.n}, {a.steps} fixed steps, best of {a.repeats}")
    for name, t in times.items():
        print(f"  {name:32s} {min(t) * 1e3:8.3f} ms/step   ratio {min(t) / base:6.3f}")
    print("BENCH " + json.dumps({"bench": "modules", "n": a.n, "steps": a.steps,
                                 "seconds_per_step": {k: min(v) for k, v in times.items()}}))


if __name__ == "__main__":
    main()
