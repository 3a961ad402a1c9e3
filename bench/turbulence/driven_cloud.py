"""A uniform isothermal self-gravitating cloud collapses without driving
and is held near its initial density with driving, F = sqrt(G rho) (thesis eq. 2.10; the
thesis's Figs. 2.11-2.15 show the same kind of balance for the CMZ).

    make SETUP=driven_cloud
    /usr/bin/python3 bench/turbulence/driven_cloud.py [--particles N] [--energy dE] [--out DIR]

Cloud: G = M = R = 1 (cgs code units, so TurbEnergyIn in erg is code energy), N gas particles
at uniform random positions in the unit sphere, at rest, isothermal with c_s^2 = 0.04
(2 E_thermal / |W| = 0.2: it collapses; t_ff = sqrt(3 pi / (32 G rho_0)) = 1.11), softening
0.02, adaptive steps. Driving: 8^3 cubes of 0.5 (a domain of +-2), a library of 10 cubes of
32^3 generated at start-up (E(k) ~ k^-4, 2 <= k <= 32), dE_in every 0.01 time units, exact
mode. The run without driving is the same binary with no injection due before TimeMax.

Printed per snapshot (every 0.1): t / t_ff, the mass-weighted median SPH density and the
half-mass density 0.5 M / (4/3 pi r_50^3) about the centre of mass, both over their initial
values, for both runs (the collapse stops where its steps become too short: TimeLimitCPU);
and one BENCH line per run with the final ratios."""
import argparse
import math
import sys
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))
from support import run_gcturb, write_parameters  # noqa: E402
from analysis import snapshot  # noqa: E402

CS2 = 0.04
RHO0 = 3 / (4 * math.pi)
T_FF = math.sqrt(3 * math.pi / (32 * RHO0))


def make_ics(path, n, seed):
    rng = np.random.default_rng(seed)
    pos = np.empty((0, 3))
    while len(pos) < n:
        trial = rng.uniform(-1, 1, (2 * n, 3))
        pos = np.vstack([pos, trial[np.sum(trial**2, axis=1) < 1]])
    pos = pos[:n]
    gas = dict(Coordinates=pos, Velocities=np.zeros((n, 3)), Masses=np.full(n, 1.0 / n),
               ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.full(n, CS2))
    snapshot.write_snapshot(str(path / "ics"), {0: gas}, fmt=3, double_precision=True)


def run(work, name, t_max, energy, driven, cpu_limit):
    d = work / name
    d.mkdir(parents=True, exist_ok=True)
    if not (d / "ics.hdf5").exists():
        (d / "ics.hdf5").symlink_to(work / "ics.hdf5")
    params = write_parameters(d / "cloud.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max), "MaxSizeTimestep": 0.01, "MinSizeTimestep": 1e-7,
        "ErrTolIntAccuracy": 0.025, "SofteningGas": 0.02, "TimeBetSnapshot": 0.1, "TimeBetStatistics": 0.1,
        "DesNumNgb": 48, "TimeLimitCPU": repr(cpu_limit), "TurbEnergyIn": repr(energy), "DensityDepenTurb": 1, "TurbCubeSize": 0.5,
        "TurbCubesX": 8, "TurbCubesY": 8, "TurbCubesZ": 8, "TurbLibraryCubes": 10, "TurbLibraryPoints": 32,
        "TurbKMax": 32, "TurbStepsBetweenInjections": 0,
        # Without driving: the first injection would come after TimeMax.
        "TurbTimeBetweenInjections": 0.01 if driven else 10 * t_max})
    # A finished run with the same parameter file is reused (the collapse does not depend on dE_in).
    info = d / "out" / "info.txt"
    done = info.exists() and ("reached TimeMax" in info.read_text() or "stopping at" in info.read_text())
    if not (done and (d / "out" / "parameters-usedvalues").exists() and (d / "last.param").exists()
            and (d / "last.param").read_text() == params.read_text()):
        run_gcturb(params, setup="driven_cloud", timeout=3600)
        (d / "last.param").write_text(params.read_text())
    history = []
    for path in sorted((d / "out").glob("snapshot_*.hdf5")):
        with h5py.File(path) as f:
            t = f["Header"].attrs["Time"]
            g = f["PartType0"]
            x, m, rho = g["Coordinates"][:], g["Masses"][:], g["Density"][:]
        order = np.argsort(rho)
        cm = np.cumsum(m[order])
        median = rho[order][np.searchsorted(cm, 0.5 * cm[-1])]
        r = np.sqrt(np.sum((x - np.average(x, axis=0, weights=m)) ** 2, axis=1))
        ro = np.argsort(r)
        r50 = r[ro][np.searchsorted(np.cumsum(m[ro]), 0.5 * m.sum())]
        history.append((t, median, 0.5 * m.sum() / (4 / 3 * math.pi * r50**3)))
    turb = d / "out" / "turb.txt"
    injections = len(np.loadtxt(turb, ndmin=2)) if turb.exists() and turb.stat().st_size > 120 else 0
    return np.array(history), injections


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=4000)
    ap.add_argument("--energy", type=float, default=2e-3, help="TurbEnergyIn per injection (code energy)")
    ap.add_argument("--t-max", type=float, default=2.0)
    ap.add_argument("--out", default="driven_cloud")
    ap.add_argument("--cpu-limit", type=float, default=150,
                    help="TimeLimitCPU of each run (s): the collapse's steps shrink without bound near t_ff")
    args = ap.parse_args()
    work = Path(args.out).resolve()
    work.mkdir(parents=True, exist_ok=True)
    make_ics(work, args.particles, 4)
    print(f"uniform isothermal cloud, N = {args.particles}, c_s^2 = {CS2}, t_ff = {T_FF:.3f}; "
          f"driving dE_in = {args.energy:g} every 0.01 (power {args.energy / 0.01:g}; |W| = 0.6)")
    results = {}
    for name, driven in (("collapse", False), (f"driven_{args.energy:g}", True)):
        # The collapse run's TurbEnergyIn is never used (no injection is due): fixed, so the run is reused.
        results["driven" if driven else name] = run(work, name, args.t_max, args.energy if driven else 2e-3, driven,
                                                     args.cpu_limit)
    (h0, _), (h1, injections) = results["collapse"], results["driven"]
    print(f"{'t/t_ff':>7} | {'collapse: median rho/rho_i':>26} {'rho_50/rho_50,i':>16} | "
          f"{'driven: median rho/rho_i':>24} {'rho_50/rho_50,i':>16}")
    for k in range(max(len(h0), len(h1))):
        t = (h0 if k < len(h0) else h1)[k, 0]
        left = f"{h0[k, 1] / h0[0, 1]:26.3f} {h0[k, 2] / h0[0, 2]:16.3f}" if k < len(h0) else " " * 43
        right = f"{h1[k, 1] / h1[0, 1]:24.3f} {h1[k, 2] / h1[0, 2]:16.3f}" if k < len(h1) else ""
        print(f"{t / T_FF:7.2f} | {left} | {right}")
    print(f"driven run: {injections} injections")
    for name, (h, _) in results.items():
        print(f"BENCH driven_cloud run={name} N={args.particles} dE_in={args.energy if name == 'driven' else 0:g} t_over_tff={h[-1, 0] / T_FF:.3f} "
              f"median_rho_ratio={h[-1, 1] / h[0, 1]:.4f} max_median_rho_ratio={np.max(h[:, 1]) / h[0, 1]:.4f} "
              f"rho50_ratio={h[-1, 2] / h[0, 2]:.4f}")


if __name__ == "__main__":
    main()
