#!/usr/bin/env python3
"""Energy conservation of the Evrard (1988) collapse in gcturb and in Gadget-2, on the same
particles with the same accuracy parameters, both with individual time steps.

The particles: ics/hydro_tests.py's Evrard sphere (--n, default 2e4; M = R = G = 1,
u = 0.05), written as HDF5 for gcturb and as Gadget format 1 (single precision, as Gadget-2
reads it by default) for Gadget-2. The parameters: paramfiles/examples/evrard.param's
(ErrTolIntAccuracy, CourantFac, ErrTolForceAcc with the relative opening criterion,
DesNumNgb, MaxNumNgbDeviation, ArtBulkViscConst, SofteningGas) with MaxSizeTimestep 0.1 and
MinSizeTimestep 0, to t = 3, energy statistics every 0.01; gcturb with IndividualTimesteps 1
(and its limiter, TimestepLimiter 1, the default), Gadget-2 with its own individual steps
(it has no limiter). Both write energy.txt with time, thermal, potential and kinetic energy in
columns 1-4, so the same reader serves both (bench/hydro/plot_energy.py).

Gadget-2 is not part of gcturb: --gadget2 names a binary built with the entropy formulation
(no ISOTHERM_EQS), no periodic box and no PMGRID, and with COMPUTE_POTENTIAL_ENERGY (without
it Gadget-2's energy.txt has no potential energy). E.g. from the public Gadget-2.0.7 sources
(or a fork such as the thesis's), Makefile options
    -DUNEQUALSOFTENINGS -DPEANOHILBERT -DWALLCLOCK -DSYNCHRONIZATION -DCOMPUTE_POTENTIAL_ENERGY
Gadget-2 refuses a parameter file with keys it does not know or without the keys it needs; a
fork's own keys go in with --gadget2-key (the thesis's fork: DensityDepenTurb 0, TurbEnergyIn 0,
ExternalPressure 0, OutTestTurbFile turbout.txt, OmegaBar 0).

    /usr/bin/python3 bench/hydro/evrard_vs_gadget2.py --gadget2 PATH/Gadget2 [--gadget2-key KEY VALUE ...]
        [--n 20000] [--dir DIR [--reuse]] [--ranks 1] [--png docs/figures/evrard_vs_gadget2.png]

--reuse: a code whose DIR/gcturb or DIR/gadget2 run reached t = 3 already is not run again (the
plot and the numbers are made from its energy.txt; its wall time is then not known).

Prints, for each code, the largest |E(t) - E(0)| / |E(0)| up to t = 3 and the wall time, and
draws the two total energies against time.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
for p in (ROOT, ROOT / "tests", ROOT / "tests/physics", ROOT / "bench/hydro"):
    sys.path.insert(0, str(p))

from support import MPIRUN, read_parameters  # noqa: E402
from ics import hydro_tests  # noqa: E402
from analysis import snapshot  # noqa: E402
import plot_energy  # noqa: E402
import test_evrard  # noqa: E402

T_MAX = 3.0
MAX_STEP = 0.1


def gadget2_parameters(example, extra=()):
    """Gadget-2's parameter file: every key it requires, the accuracy keys from gcturb's example."""
    same = ("ErrTolIntAccuracy", "CourantFac", "ErrTolForceAcc", "DesNumNgb", "MaxNumNgbDeviation",
            "ArtBulkViscConst", "SofteningGas", "TimeBetStatistics")
    values = {
        "InitCondFile": "evrard_ics.dat", "OutputDir": "out/", "EnergyFile": "energy.txt", "InfoFile": "info.txt",
        "TimingsFile": "timings.txt", "CpuFile": "cpu.txt", "RestartFile": "restart", "SnapshotFileBase": "snapshot",
        "OutputListFilename": "none", "TimeLimitCPU": 1e6, "ResubmitOn": 0, "ResubmitCommand": "none",
        "ICFormat": 1, "SnapFormat": 1, "ComovingIntegrationOn": 0, "TypeOfTimestepCriterion": 0,
        "OutputListOn": 0, "PeriodicBoundariesOn": 0, "TimeBegin": 0.0, "TimeMax": T_MAX, "Omega0": 0,
        "OmegaLambda": 0, "OmegaBaryon": 0, "HubbleParam": 1.0, "BoxSize": 0, "TimeBetSnapshot": 0.5,
        "TimeOfFirstSnapshot": 0, "CpuTimeBetRestartFile": 1e9, "NumFilesPerSnapshot": 1,
        "NumFilesWrittenInParallel": 1, "MaxSizeTimestep": MAX_STEP, "MinSizeTimestep": 0,
        "ErrTolTheta": 0.5, "TypeOfOpeningCriterion": 1, "TreeDomainUpdateFrequency": 0.1, "InitGasTemp": 0,
        "MinGasTemp": 0, "PartAllocFactor": 3.0, "TreeAllocFactor": 3.0, "BufferSize": 100,
        "UnitLength_in_cm": 1, "UnitMass_in_g": 1, "UnitVelocity_in_cm_per_s": 1, "GravityConstantInternal": 1,
        "MinGasHsmlFractional": 0, "MaxRMSDisplacementFac": 0.2,
    }
    for k in same:
        values[k] = example[k]
    for t in ("Gas", "Halo", "Disk", "Bulge", "Stars", "Bndry"):  # gas only
        values[f"Softening{t}"] = values[f"Softening{t}MaxPhys"] = example["SofteningGas"] if t == "Gas" else 0
    values.update(extra)
    return "".join(f"{k:28s} {v}\n" for k, v in values.items())


def run_gadget2(binary, d, ics, example, ranks, extra):
    d.mkdir(parents=True, exist_ok=True)
    (d / "out").mkdir(exist_ok=True)
    n = len(ics["pos"])
    snapshot.write_snapshot(str(d / "evrard_ics.dat"), {0: dict(
        Coordinates=ics["pos"], Velocities=ics["vel"], ParticleIDs=np.arange(1, n + 1), Masses=ics["mass"],
        InternalEnergy=ics["u"])}, fmt=1)
    (d / "gadget2.param").write_text(gadget2_parameters(example, extra))
    start = time.perf_counter()
    with open(d / "run.log", "w") as log:
        subprocess.run(MPIRUN + ["-np", str(ranks), str(binary), "gadget2.param"], cwd=d, check=True, stdout=log,
                       stderr=subprocess.STDOUT)
    return time.perf_counter() - start


def run_gcturb_evrard(d, n, ranks):
    """gcturb's run: tests/physics/test_evrard.py's, with individual steps."""
    d.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    test_evrard.run_evrard(d, n, t_max=T_MAX, ranks=ranks, solver="tree",
                           extra={"IndividualTimesteps": 1, "MaxSizeTimestep": repr(MAX_STEP), "MinSizeTimestep": 0})
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gadget2", required=True, type=Path, help="a Gadget-2 binary (see above)")
    ap.add_argument("--gadget2-key", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
                    help="one more key for Gadget-2's parameter file (repeat)")
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--dir", type=Path, help="work directory (default: a new temporary one)")
    ap.add_argument("--reuse", action="store_true", help="keep a run of DIR that reached t = 3")
    ap.add_argument("--png", default="docs/figures/evrard_vs_gadget2.png")
    a = ap.parse_args()
    d = a.dir or Path(tempfile.mkdtemp())
    example = read_parameters(ROOT / "paramfiles/examples/evrard.param")
    ics = hydro_tests.evrard_ics(a.n)
    files = {"gcturb": d / "gcturb/out/energy.txt", "Gadget-2": d / "gadget2/out/energy.txt"}
    runs = {"gcturb": lambda: run_gcturb_evrard(d / "gcturb", a.n, a.ranks),
            "Gadget-2": lambda: run_gadget2(a.gadget2.resolve(), d / "gadget2", ics, example, a.ranks, a.gadget2_key)}
    walls = {}
    for name, run in runs.items():
        done = a.reuse and files[name].exists() and plot_energy.energies(files[name])[0][-1] >= T_MAX - 1e-6
        walls[name] = None if done else run()
    from analysis.common import pyplot, save_figure
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for name, path in files.items():
        t, _, _, _, total = plot_energy.energies(path)
        keep = t <= T_MAX + 1e-9
        change = plot_energy.relative_change(total[keep])
        print(f"{name}: {len(ics['pos'])} particles, {a.ranks} rank(s), to t = {t[keep][-1]:g}: "
              f"max |dE/E| = {change:.3%}, wall " + ("(reused run)" if walls[name] is None else f"{walls[name]:.0f} s"))
        ax.plot(t[keep], total[keep] / abs(total[0]), label=f"{name} (max |dE/E| {change:.2%})")
    ax.set_xlabel("time (G = M = R = 1)")
    ax.set_ylabel("E(t) / |E(0)|")
    ax.set_title(f"Evrard collapse, {len(ics['pos'])} particles, individual time steps")
    ax.legend()
    save_figure(fig, str(ROOT / a.png) if not os.path.isabs(a.png) else a.png)
    print(f"plot: {a.png}")


if __name__ == "__main__":
    main()
