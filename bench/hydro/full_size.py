#!/usr/bin/env python3
"""The full-size runs of the Sedov, Evrard and external-pressure tests, too long for make
test; each runs the problem of its test module
(tests/physics/test_{sedov,evrard,external_pressure}.py) at full size through the program and
prints its numbers and PASS/FAIL against the criterion:

  sedov     64^3 particles (--n) on a glass (--ics glass, ics/glass.py) or the cubic lattice
            (--ics lattice), 2 ranks: shock radius (outer half-jump of the shell-averaged
            density) within 3% of R(t) = 1.1517 (E t^2/rho)^(1/5) at t = 0.02, 0.04, 0.06;
            the density-peak radius, the peak density, each estimator's bias on the
            kernel-smoothed exact solution and the energy change beside it.
  evrard    2e4 particles (--n), tree gravity, 2 ranks, to t = 3: total energy within 1%
            (--individual: individual time steps, MaxSizeTimestep 0.1);
            the energy plot (bench/hydro/plot_energy.py) as evrard_energy.png in --dir.
  pressure  uniform isothermal sphere, 2e4 particles (--n): R90 within 2% for 10
            sound-crossing times with P_ext = P; expanding with 0, contracting with 10 P
            (over the first quarter crossing time).

    /usr/bin/python3 bench/hydro/full_size.py sedov|evrard|pressure [--n N] [--dir DIR] [--ranks 2]
                                               [--ics glass|lattice]  (sedov)

Needs the builds: hydro (sedov), generic (evrard), isothermal_pext (pressure).
"""
import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
for p in (ROOT, ROOT / "tests", ROOT / "tests/physics", ROOT / "bench/hydro"):
    sys.path.insert(0, str(p))


def sedov(d, n, ranks, ics="glass"):
    import test_sedov as t

    start = time.time()
    results, energy, _ = t.run_sedov(d, n or 64, ranks=ranks, glass=ics == "glass")
    print(f"Sedov {n or 64}^3 {ics}, {ranks} ranks, {time.time() - start:.0f} s wall "
          f"(load average {os.getloadavg()[0]:.1f})\n" + t.report(results, energy))
    ok = t.passes(results)
    times = ", ".join(f"{r['time']:g}" for r in results)
    print(f"shock radius (R_half) within {t.TOLERANCE:.0%} of R(t) at t = {times}: {'PASS' if ok else 'FAIL'}")
    return ok


def evrard(d, n, ranks, individual=False):
    import test_evrard as t
    import plot_energy

    extra = {"IndividualTimesteps": 1, "MaxSizeTimestep": 0.1} if individual else None
    energy, _ = t.run_evrard(d, n or 20000, t_max=3.0, ranks=ranks, solver="tree", extra=extra)
    text, change = t.summary(energy)
    png = d / "evrard_energy.png"
    steps = "individual steps (MaxSizeTimestep 0.1)" if individual else "the global step"
    plot_energy.plot(d / "out/energy.txt", png, title=f"Evrard collapse, {n or 20000} particles, {steps}")
    lines = (d / "out/timings.txt").read_text().splitlines()
    forces = sum(int(line.split()[1]) for line in lines if line.startswith("Nf="))
    ok = change < t.TOLERANCE
    print(f"Evrard, {n or 20000} particles, tree, {ranks} ranks, {steps}: {text}; {forces} force evaluations\n"
          f"plot: {png}\n"
          f"energy within {t.TOLERANCE:.0%}: {'PASS' if ok else 'FAIL'}")
    return ok


def pressure(d, n, ranks):
    import test_external_pressure as t

    n = n or 20000
    ok = True
    for ratio, crossings in ((1.0, t.CROSSINGS), (0.0, t.SHORT), (10.0, t.SHORT)):
        sub = d / f"pext_{ratio:g}"
        sub.mkdir()
        radii, _ = t.run_sphere(sub, n, ratio, crossings, ranks=ranks, snapshot_every=0.5 if ratio == 1 else 0.0625)
        r0 = radii[0][1]
        print(f"P_ext = {ratio:g} P, {n} particles: R90/R90(0) at t = {t.describe(radii)}")
        if ratio == 1.0:
            worst = max(abs(r / r0 - 1) for _, r in radii)
            passed = worst < t.TOLERANCE
            settled = [r for tt, r in radii if tt >= t.SETTLED - 1e-9]
            print(f"  largest change {worst:.2%}: {'PASS' if passed else 'FAIL'} (within {t.TOLERANCE:.0%}); "
                  f"after t = {t.SETTLED:g}: {max(abs(r / settled[0] - 1) for r in settled):.2%}")
        else:
            end = radii[-1][1] / r0 - 1
            passed = end > t.CHANGE if ratio == 0 else end < -t.CHANGE
            print(f"  R90 change by t = {t.SHORT:g}: {end:+.2%}: {'PASS' if passed else 'FAIL'}")
        ok &= passed
    return ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem", choices=("sedov", "evrard", "pressure"))
    ap.add_argument("--n", type=int, help="particles (sedov: per side)")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--ics", choices=("glass", "lattice"), default="glass", help="sedov: particle arrangement")
    ap.add_argument("--dir", help="run directory, kept (default: a new temporary one, kept)")
    ap.add_argument("--individual", action="store_true", help="evrard: individual time steps")
    a = ap.parse_args(argv)
    d = Path(a.dir or tempfile.mkdtemp(prefix=f"full_size_{a.problem}_"))
    d.mkdir(parents=True, exist_ok=True)
    print(f"run directory: {d}")
    if a.problem == "sedov":
        ok = sedov(d, a.n, a.ranks, a.ics)
    elif a.problem == "evrard":
        ok = evrard(d, a.n, a.ranks, a.individual)
    else:
        ok = pressure(d, a.n, a.ranks)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
