"""Through the program: the share of a step that the turbulence
injection takes at 1e5 gas particles (SETUP=driven_cloud: SPH + tree self-gravity + driving).

    make SETUP=driven_cloud
    build/generic/gcturb-cubes -o cubes128.hdf5          # 10 x 128^3, as the thesis
    /usr/bin/python3 bench/turbulence/step_fraction.py cubes128.hdf5 [--particles N] [--ranks R] [--steps S]

The cloud of bench/turbulence/driven_cloud.py (uniform sphere, G = M = R = 1), fixed steps of
1e-3, an injection after every step (N_t = 1), 64^3 cubes of 1/16 (the CMZ tiling's count),
F = sqrt(G rho). From cpu.txt (cumulative seconds, rank 0): the "sources" column is the
driving hook alone (no outflow in this setup), "total" the whole run; the first step is
excluded (start-up: the first density solve)."""
import argparse
import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from support import run_gcturb, write_parameters  # noqa: E402

spec = importlib.util.spec_from_file_location("driven_cloud", ROOT / "bench/turbulence/driven_cloud.py")
cloud = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cloud)


def cpu_columns(path):
    rows = []
    lines = Path(path).read_text().splitlines()
    for head, values in zip(lines[0::2], lines[1::2]):
        step = int(head.split(",")[0].split()[1])
        rows.append((step, *map(float, values.split())))
    return rows  # step, total, gravity, hydro, domain, potential, drift, kick, snapshot, sources


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("library")
    ap.add_argument("--particles", type=int, default=100000)
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--out", default="step_fraction")
    args = ap.parse_args()
    d = Path(args.out).resolve()
    d.mkdir(parents=True, exist_ok=True)
    cloud.make_ics(d, args.particles, 5)
    dt = 1e-3
    params = write_parameters(d / "step.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(args.steps * dt), "MaxSizeTimestep": dt, "MinSizeTimestep": dt,
        "SofteningGas": 0.01, "TimeBetSnapshot": 10.0, "TimeBetStatistics": 10.0, "TurbEnergyIn": 1e-3,
        "DensityDepenTurb": 1, "TurbCubeSize": 1 / 16, "TurbCubesX": 64, "TurbCubesY": 64, "TurbCubesZ": 64,
        "TurbStepsBetweenInjections": 1, "TurbLibraryFile": str(Path(args.library).resolve())})
    run_gcturb(params, ranks=args.ranks, setup="driven_cloud", timeout=3600)
    rows = cpu_columns(d / "out/cpu.txt")
    first, last = rows[0], rows[-1]
    steps = last[0] - first[0]
    step_s = (last[1] - first[1]) / steps
    inject_s = (last[9] - first[9]) / steps
    print(f"N = {args.particles}, {args.ranks} rank(s), steps {first[0] + 1}-{last[0]}: "
          f"{step_s:.3f} s per step (gravity {(last[2] - first[2]) / steps:.3f}, hydro {(last[3] - first[3]) / steps:.3f}), "
          f"injection {1e3 * inject_s:.1f} ms = {100 * inject_s / step_s:.2f}% of a step "
          f"(cpu.txt has 0.01 s resolution: +-{1e3 * 0.01 / steps:.1f} ms)")
    print(f"BENCH step_fraction N={args.particles} ranks={args.ranks} step_s={step_s:.4f} "
          f"injection_s={inject_s:.4f} fraction={inject_s / step_s:.4f}")


if __name__ == "__main__":
    main()
