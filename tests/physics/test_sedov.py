"""Issue 4, acceptance 2: the Sedov-Taylor blast (E = 1, rho = 1, gamma = 5/3) in a periodic
unit box, cubic lattice, the energy in the central particles by kernel weighting
(ics/hydro_tests.py sedov), the example parameter file paramfiles/examples/sedov.param.

The shock radius (the radius of the density peak in spherical shells half a lattice spacing
wide, ics.hydro_tests.shock_radius) must be within 3% of R(t) = xi (E t^2/rho)^(1/5) at the
three snapshots t = 0.01, 0.03, 0.05, xi = 1.1517 from the self-similar solution. make test
runs 32^3 particles; the acceptance run at 64^3 is `bench/hydro/acceptance.py sedov`.
"""
import math

import numpy as np
import pytest

from support import ROOT, read_parameters, run_gcturb, write_parameters
from ics import hydro_tests
from analysis import snapshot

SETUP = "hydro"
TIMES = (0.01, 0.03, 0.05)
TOLERANCE = 0.03       # issue 4: the shock radius within 3% of the self-similar one
ENERGY_TOLERANCE = 0.01  # total energy: the same 1% the Evrard test asks of the scheme


def run_sedov(workdir, n_side, ranks=1, times=TIMES, setup=SETUP):
    """Runs the blast on n_side^3 particles in `workdir`; returns a list of dicts (time,
    radius, exact, error, peak density) per snapshot and the energy log."""
    ics = hydro_tests.sedov_ics(n_side)
    hydro_tests.write_gas(workdir / "sedov_ics", ics, box=1.0)
    params = read_parameters(ROOT / "paramfiles/examples/sedov.param")
    params.update(InitCondFile="sedov_ics.hdf5", OutputDir="out", TimeMax=repr(times[-1]),
                  TimeOfFirstSnapshot=repr(times[0]), TimeBetSnapshot=repr(times[1] - times[0]))
    proc = run_gcturb(write_parameters(workdir / "sedov.param", params), ranks=ranks, setup=setup)
    results = []
    for path in sorted((workdir / "out").glob("snapshot_*.hdf5")):
        header, parts = snapshot.read_snapshot(str(path))
        t = float(header["Time"])
        if t <= 0:
            continue
        gas = parts[0]
        radius, peak = hydro_tests.shock_radius(gas["Coordinates"], gas["Density"], gas["Masses"])
        exact = hydro_tests.sedov_radius(t)
        results.append(dict(time=t, radius=radius, exact=exact, error=radius / exact - 1, peak=peak))
    return results, np.loadtxt(workdir / "out/energy.txt", ndmin=2), proc


def report(results, energy):
    lines = [f"{'t':>6} {'R_shock':>8} {'R_exact':>8} {'error':>8} {'peak rho':>9}"]
    for r in results:
        lines.append(f"{r['time']:6.3f} {r['radius']:8.4f} {r['exact']:8.4f} {r['error']:+8.3%} {r['peak']:9.3f}")
    total = energy[:, 1] + energy[:, 2] + energy[:, 3]
    lines.append(f"total energy: {total[0]:.6f} -> {total[-1]:.6f} "
                 f"(max change {np.abs(total / total[0] - 1).max():.3%})")
    return "\n".join(lines)


def test_sedov_constant():
    # Kamm & Timmes (2007), and every table since: xi = 1.15167 for gamma = 5/3 (spherical),
    # 1.03275 for 7/5; the RK4 integration of the self-similar equations must give them.
    assert hydro_tests.sedov_xi(5.0 / 3.0) == pytest.approx(1.15167, abs=2e-4)
    assert hydro_tests.sedov_xi(1.4) == pytest.approx(1.03275, abs=2e-4)


def test_blast_energy_deposit():
    ics = hydro_tests.sedov_ics(16, energy=1.0, u_background=0.0)
    assert np.sum(ics["mass"] * ics["u"]) == pytest.approx(1.0, rel=1e-12)
    hot = ics["u"] > 0
    # DesNumNgb = 64 particles in the kernel on average; the lattice gives a few fewer or more.
    assert 40 <= hot.sum() <= 90


@pytest.fixture(scope="module")
def blast(tmp_path_factory):
    return run_sedov(tmp_path_factory.mktemp("sedov"), 32, ranks=2)


def test_shock_radius(blast):
    results, energy, _ = blast
    print("\nSedov 32^3, 2 ranks\n" + report(results, energy))
    assert [round(r["time"], 6) for r in results] == list(TIMES)
    for r in results:
        assert abs(r["error"]) < TOLERANCE, f"t = {r['time']}: shock at {r['radius']:.4f}, exact {r['exact']:.4f}"
        # a strong shock compresses 4x at most (gamma = 5/3): SPH smooths the peak below it
        assert 1.5 < r["peak"] < 4.0 + 0.2


def test_blast_energy(blast):
    _, energy, _ = blast
    total = energy[:, 1] + energy[:, 2] + energy[:, 3]
    assert total[0] == pytest.approx(1.0, rel=1e-3)  # E, plus the cold gas's 1e-6
    assert np.abs(total / total[0] - 1).max() < ENERGY_TOLERANCE
