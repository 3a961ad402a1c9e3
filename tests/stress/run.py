#!/usr/bin/env python3
"""The numerical-stability stress suite (docs/stress.md): gcturb on extreme inputs. Each case
must end in one of two ways:

- cleanly: exit status 0, no NaN or Inf in the final snapshot, and the energy budget of every
  step closed (energy.txt, written every step: |Delta E - Delta(sources)| at most
  WatchdogEnergyTolerance of E_kin + |E_pot| + |E_frame| + E_int, the watchdog's criterion,
  docs/physics.md "The watchdog"); or
- stopped: exit status 1 with a message that names the particle ("particle ID") and the cause
  (the watchdog's, or an existing error), with the snapshots written before it kept.

Anything else fails the case: exit 0 with NaN or an open budget, a crash, a hang (timeout), a
message that names no particle. A case may also demand one of the two outcomes.

    /usr/bin/python3 tests/stress/run.py               (make stress: every case, a table)
    /usr/bin/python3 tests/stress/run.py --fast        (the cases make test runs)
    /usr/bin/python3 tests/stress/run.py cold_collapse far_particle
    GCTURB_BUILD_ROOT=/path/to/build ...               (where the setups' binaries are)

Needs the setups cmz, generic, hydro and bar_orbits built (make SETUP=...).
"""
import argparse
import math
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(TESTS))
sys.path.insert(0, str(TESTS.parent))
from support import ROOT, binary, read_parameters, run_gcturb, write_parameters  # noqa: E402
from analysis import snapshot  # noqa: E402
from ics import hydro_tests  # noqa: E402

WATCHDOG_ENERGY_TOLERANCE = 0.2  # the default of WatchdogEnergyTolerance (src/core/parameter_registry.cpp)
OMEGA_BAR = 40.0 * 1e-3           # OmegaBar 40 km/s/kpc in km/s/pc (1 / code time of the cmz units)
CMZ_STEP = 0.001022712            # 1000 yr, the cmz quick runs' fixed step


@dataclass
class Case:
    name: str
    what: str
    setup: str
    make: object          # make(workdir) -> parameter file
    expect: str = "either"  # "clean", "stopped" or "either"
    fast: bool = True       # in make test
    ranks: int = 1
    adiabatic: bool = False  # E_int is in the budget (EOS=adiabatic builds)
    check: object = None     # check(workdir) -> what is wrong with a clean run's output, or None


# --- inputs -------------------------------------------------------------------------------

def cmz_clouds(d, extra_gas=()):
    """The regression case's clouds (gcturb-ics cmz, 5 clouds of 300 particles) plus gas particles
    given as (position, velocity) pairs (h 0: the program finds it); returns the ICs' file name."""
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--clouds", "5", "--scale", "0.03", "--cube-points", "8",
                    "-o", str(d / "clouds")], check=True, capture_output=True)
    header = snapshot.read_header(str(d / "clouds.hdf5"))
    _, parts = snapshot.read_snapshot(str(d / "clouds.hdf5"))
    gas = {k: parts[0][k] for k in ("Coordinates", "Velocities", "Masses", "InternalEnergy", "SmoothingLength",
                                    "ParticleIDs")}
    for x, v in extra_gas:
        add = {"Coordinates": [x], "Velocities": [v], "Masses": gas["Masses"][:1], "InternalEnergy": gas["InternalEnergy"][:1],
               "SmoothingLength": [0.0], "ParticleIDs": [gas["ParticleIDs"].max() + 1]}
        gas = {k: np.concatenate([a, np.asarray(add[k], dtype=a.dtype)]) for k, a in gas.items()}
    snapshot.write_snapshot(str(d / "ics"), {0: gas}, fmt=3, double_precision=True, units=header.get("Units"))
    return "ics.hdf5"


def cmz_params(d, steps, **extra):
    p = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = float(p["MaxSizeTimestep"])
    p.update(InitCondFile="ics.hdf5", OutputDir="out", TimeMax=repr(steps * dt), TimeBetSnapshot=repr(steps * dt),
             TimeBetStatistics=0, TurbLibraryPoints=16, GravitySolver="direct")
    p.update({k: str(v) for k, v in extra.items()})
    return write_parameters(d / "case.param", p)


def driving(factor):
    def make(d):
        cmz_clouds(d)
        return cmz_params(d, 10, TurbEnergyIn=f"{1e47 * factor:g}")
    return make


def far_particle(floor):
    def make(d):
        r = 1e7  # pc, at rest in the inertial frame
        cmz_clouds(d, [([r, 0.0, 0.0], [0.0, -OMEGA_BAR * r, 0.0])])
        return cmz_params(d, 10, **({} if floor is None else {"ExternalPressureDensityFloor": floor}))
    return make


def gas_params(d, ics, t_max, step, **extra):
    hydro_tests.write_gas(d / "ics", ics, box=extra.get("BoxSize", 0.0))
    values = {"InitCondFile": "ics.hdf5", "TimeMax": t_max, "TimeBetSnapshot": t_max, "TimeOfFirstSnapshot": 0.0,
              "MaxSizeTimestep": step, "MinSizeTimestep": step, "TimeBetStatistics": 0}
    values.update(extra)
    return write_parameters(d / "case.param", values)


def cold_collapse(d):
    """A uniform sphere, M = R = G = 1, u = 1e-12 (no pressure support), collapsing through the
    softening 0.01 at t_ff = pi/2 sqrt(R^3 / 2GM) = 1.11; adaptive steps, to 1.3 t_ff."""
    pos, _ = hydro_tests.lattice_ball(500)
    n = len(pos)
    ics = dict(pos=pos, vel=np.zeros_like(pos), mass=np.full(n, 1.0 / n), u=np.full(n, 1e-12))
    return gas_params(d, ics, 1.45, 0.01, MinSizeTimestep=0, SofteningGas=0.01)


def coincident(d):
    """A lattice sphere of gas in its own gravity (u = 0.05, Evrard's) with particle 1 copied
    twice (three at one position) and particle 2 once (two)."""
    pos, _ = hydro_tests.lattice_ball(500)
    pos = np.concatenate([pos, pos[[0, 0, 1]]])
    n = len(pos)
    ics = dict(pos=pos, vel=np.zeros_like(pos), mass=np.full(n, 1.0 / n), u=np.full(n, 0.05))
    return gas_params(d, ics, 0.2, 0.002, SofteningGas=0.01)


def periodic_edge(d):
    """A periodic unit box of gas (8^3 lattice, u = 1, hydro setup: no self-gravity) with one
    particle exactly on the face x = 1 (the same point as x = 0) and one at the box's last
    representable x below 1, both moving through the face."""
    pos = hydro_tests.cubic_lattice(8)
    pos = np.concatenate([pos, [[1.0, 0.5, 0.5], [np.nextafter(1.0, 0.0), 0.25, 0.25]]])
    vel = np.zeros_like(pos)
    vel[-2:, 0] = 0.5
    n = len(pos)
    ics = dict(pos=pos, vel=vel, mass=np.full(n, 1.0 / n), u=np.full(n, 1.0))
    return gas_params(d, ics, 0.2, 0.005, PeriodicBoundariesOn=1, BoxSize=1.0)


UNITS_PC = {"UnitLength_in_cm": 3.0856775814913673e18, "UnitMass_in_g": 1.98841e33, "UnitVelocity_in_cm_per_s": 1e5,
            "GravityConstantInternal": 0}


def corotation_radius(d):
    """R where the bar's azimuthally averaged circular frequency equals OmegaBar: from the
    program's own accelerations on rings of test particles (a run with TimeMax 0)."""
    from support import write_ics
    radii = np.geomspace(100.0, 1e5, 61)
    phi = np.arange(8) * np.pi / 4
    pos = np.array([[r * np.cos(a), r * np.sin(a), 0.0] for r in radii for a in phi])
    probe = d / "probe"
    probe.mkdir()
    write_ics(probe / "ics", pos, np.zeros_like(pos), np.full(len(pos), 1.0))
    run_gcturb(write_parameters(probe / "probe.param", {**UNITS_PC, "InitCondFile": "ics.hdf5", "TimeMax": 0.0,
                                                        "OmegaBar": 40, "OutputAcceleration": 1}), setup="bar_orbits")
    _, parts = snapshot.read_snapshot(str(probe / "out/snapshot_000.hdf5"))
    order = np.argsort(parts[1]["ParticleIDs"])
    a = parts[1]["Acceleration"][order]
    # (the snapshot's Acceleration is the potential's, without the frame's centrifugal term)
    a_r = -np.einsum("ij,ij->i", a, pos) / radii.repeat(len(phi))
    omega_c = np.sqrt(np.maximum(a_r.reshape(len(radii), len(phi)).mean(axis=1), 0) / radii)
    k = np.nonzero(omega_c < OMEGA_BAR)[0][0]
    return float(np.exp(np.interp(0, [math.log(omega_c[k] / OMEGA_BAR), math.log(omega_c[k - 1] / OMEGA_BAR)],
                                  [math.log(radii[k]), math.log(radii[k - 1])])))


def corotation_ring(d):
    """200 test particles on a ring at the bar's corotation radius, at rest in the rotating
    frame (the Lagrange points L1-L5 are there), for 5 Myr of 1000-yr steps (bar_orbits setup)."""
    from support import write_ics
    r_cr = corotation_radius(d)
    phi = np.arange(200) * 2 * np.pi / 200
    pos = np.stack([r_cr * np.cos(phi), r_cr * np.sin(phi), np.zeros_like(phi)], axis=1)
    write_ics(d / "ics", pos, np.zeros_like(pos), np.full(len(pos), 1.0))
    t_max = 5000 * CMZ_STEP
    return write_parameters(d / "case.param", {**UNITS_PC, "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max),
                                               "TimeBetSnapshot": repr(t_max), "MaxSizeTimestep": CMZ_STEP,
                                               "MinSizeTimestep": CMZ_STEP, "OmegaBar": 40, "TimeBetStatistics": 0})


def few_snapshots(d):
    n = len(list((d / "out").glob("snapshot_*.hdf5")))
    return None if n <= 2 else f"{n} snapshots of one time"


def far_gas(x):
    """Evrard's sphere (u = 0.05, self-gravity) with one more gas particle at (x, 0, 0)."""
    def make(d):
        pos, _ = hydro_tests.lattice_ball(500)
        pos = np.concatenate([pos, [[x, 0.0, 0.0]]])
        n = len(pos)
        ics = dict(pos=pos, vel=np.zeros_like(pos), mass=np.full(n, 1.0 / n), u=np.full(n, 0.05))
        return gas_params(d, ics, 0.02, 0.002, SofteningGas=0.01)
    return make


def step_extreme(step, t_begin=0.0, steps=10):
    """The cmz clouds with fixed steps of `step` (code time; 1000 yr is 1.02e-3) from t_begin."""
    def make(d):
        cmz_clouds(d)
        p = cmz_params(d, 1)
        values = read_parameters(p)
        values.update(TimeBegin=repr(t_begin), TimeMax=repr(t_begin + steps * step), TimeOfFirstSnapshot=repr(t_begin),
                      TimeBetSnapshot=repr(steps * step), MaxSizeTimestep=repr(step), MinSizeTimestep=repr(step))
        return write_parameters(p, values)
    return make


CASES = [
    *[Case(f"driving_x1e{k}", f"cmz clouds, TurbEnergyIn 1e47 x 1e{k} erg every 2 steps, 10 steps", "cmz",
           driving(10.0 ** k), fast=k in (3, 12)) for k in range(3, 13)],
    Case("cold_collapse", "500 gas particles, u = 1e-12, collapse through the softening (1.3 t_ff, adaptive steps)",
         "generic", cold_collapse, adiabatic=True),
    Case("coincident", "gas sphere with three particles at one point and two at another", "generic", coincident,
         expect="clean", adiabatic=True),
    Case("far_particle", "cmz clouds plus a gas particle at 1e7 pc (ExternalPressureDensityFloor 0.01)", "cmz",
         far_particle(None), expect="clean"),
    Case("far_particle_thesis_pext", "the same with ExternalPressureDensityFloor 0 (the thesis's P_ext term)", "cmz",
         far_particle(0), expect="stopped"),
    Case("periodic_edge", "periodic unit box, particles on the face x = 1 and one ulp below it", "hydro",
         periodic_edge, expect="clean", adiabatic=True),
    Case("corotation_ring", "200 test particles at rest on the bar's corotation radius, 5 Myr", "bar_orbits",
         corotation_ring, expect="clean"),
    Case("largest_step", "cmz clouds, 3 fixed steps of 1 Myr (1000 times the thesis's)", "cmz",
         step_extreme(1000 * CMZ_STEP, steps=3)),
    Case("large_steps", "cmz clouds, 5 fixed steps of 0.1 Myr", "cmz", step_extreme(100 * CMZ_STEP, steps=5)),
    Case("smallest_step", "cmz clouds, 10 fixed steps of 1e-300", "cmz", step_extreme(1e-300), expect="clean"),
    Case("step_below_time_ulp", "cmz clouds at TimeBegin 1e6, 10 fixed steps of 1e-12 (below the ulp of t: TimeMax "
         "rounds to TimeBegin)", "cmz", step_extreme(1e-12, t_begin=1e6), expect="clean", check=few_snapshots),
    Case("particle_at_1e300", "gas sphere plus one gas particle at x = 1e300", "generic", far_gas(1e300),
         expect="stopped", adiabatic=True),
    Case("driving_2ranks", "driving x1e12 on 2 ranks", "cmz", driving(1e12), fast=False, ranks=2),
]


# --- outcomes -----------------------------------------------------------------------------

def step_closure(energy_file, adiabatic):
    """Largest |Delta E - Delta B| / (E_kin + |E_pot| + |E_frame| (+ E_int)) over the steps after
    the first (the watchdog's criterion; energy.txt columns, docs/formats.md)."""
    e = np.loadtxt(energy_file, ndmin=2)
    kin, pot, frame, thermal = e[:, 3], e[:, 2], e[:, 31], e[:, 1]
    energy = kin + pot + frame + (thermal if adiabatic else 0)
    budget = e[:, 29] + e[:, 30] - e[:, 33] - (0 if adiabatic else e[:, 32])
    scale = kin + np.abs(pot) + np.abs(frame) + thermal
    r = np.abs(np.diff(energy) - np.diff(budget)) / scale[1:]
    return float(r[1:].max()) if len(r) > 1 else 0.0


def judge(case, proc, d, seconds):
    """(passed, outcome, detail)."""
    out = d / "out"
    if proc is None:
        return False, "hang", f"no end within the timeout ({seconds:.0f} s)"
    text = proc.stdout + proc.stderr
    if proc.returncode == 0:
        snaps = sorted(out.glob("snapshot_*.hdf5"))
        _, parts = snapshot.read_snapshot(str(snaps[-1]))
        bad = [f"type {t} {k}" for t, blocks in parts.items() for k, v in blocks.items()
               if np.issubdtype(np.asarray(v).dtype, np.floating) and not np.all(np.isfinite(v))]
        if bad:
            return False, "NaN", "exit 0 with non-finite " + ", ".join(bad)
        closure = step_closure(out / "energy.txt", case.adiabatic)
        if not closure <= WATCHDOG_ENERGY_TOLERANCE:
            return False, "open budget", f"exit 0, per-step energy residual {closure:.3g} > {WATCHDOG_ENERGY_TOLERANCE}"
        problem = case.check(d) if case.check else None
        if problem:
            return False, "clean, wrong output", problem
        return case.expect in ("clean", "either"), "clean", f"per-step energy residual {closure:.2g}"
    lines = text.splitlines()
    message = next((line for line in lines if "gcturb: error" in line),
                   next((line for line in lines if "error" in line), text.strip()[-300:]))
    if proc.returncode != 1:
        return False, "crash", f"exit status {proc.returncode}: {message[:300]}"
    if "particle ID" not in message:
        return False, "stopped, no particle named", message[:300]
    info = out / "info.txt"
    written = re.findall(r"wrote snapshot (\S+)", info.read_text()) if info.exists() else []
    lost = [name for name in written if not (d / name).exists()]
    if lost:
        return False, "stopped, earlier snapshots lost", f"{lost[:3]}: {message[:300]}"
    cause = re.search(r"dominant term: [\w_]+|non-finite|the energy changed|MinSizeTimestep|shares its position", message)
    return case.expect in ("stopped", "either"), "stopped", (cause.group(0) + ": " if cause else "") + message[:400]


def run_case(case, d, timeout=600):
    d.mkdir(parents=True, exist_ok=True)
    param = case.make(d)
    start = time.time()
    try:
        proc = run_gcturb(param, ranks=case.ranks, setup=case.setup, check=False, timeout=timeout,
                          env={"OMP_NUM_THREADS": "1"})
    except subprocess.TimeoutExpired:
        proc = None
    seconds = time.time() - start
    return (*judge(case, proc, d, seconds), seconds)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="*", help="cases to run (default: all)")
    ap.add_argument("--fast", action="store_true", help="only the cases make test runs")
    ap.add_argument("--keep", help="run in this directory and keep the outputs")
    a = ap.parse_args()
    cases = [c for c in CASES if (not a.names or c.name in a.names) and (c.fast or not a.fast)]
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(a.keep or tmp)
        print("| case | input | outcome | detail | s |\n| --- | --- | --- | --- | --- |")
        for c in cases:
            passed, outcome, detail, seconds = run_case(c, base / c.name)
            failed += not passed
            print(f"| {c.name} | {c.what} | {outcome}{'' if passed else ' (FAIL)'} | {detail} | {seconds:.1f} |",
                  flush=True)
    print(f"{len(cases) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
