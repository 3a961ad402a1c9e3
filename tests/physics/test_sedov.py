"""Issue 4, acceptance 2: the Sedov-Taylor blast (E = 1, rho = 1, gamma = 5/3) in a periodic
unit box, cubic lattice, the energy in the central particles by kernel weighting
(ics/hydro_tests.py sedov), the example parameter file paramfiles/examples/sedov.param,
snapshots at t = 0.01, 0.03, 0.05.

The shock radius is the radius of the density peak in spherical shells half a lattice
spacing wide (ics.hydro_tests.shock_radius); the issue asks for it within 3% of
R(t) = xi (E t^2/rho)^(1/5), xi = 1.1517 from the self-similar solution. A kernel estimate
of the exact profile, whose swept-up mass sits in a thin shell behind the shock, already
peaks inside R by a part of h (ics.hydro_tests.smoothed_sedov_peak: -3.5% at 64^3, t =
0.01), so each snapshot also reports the solver's own offset, the SPH peak minus the peak of
the exact solution smoothed with the kernel at the h of the peak shell.

Neither measure is within 3% at 32^3 (the lattice's anisotropy adds a few percent at
t = 0.03), so make test runs 32^3 for what must hold at any resolution (energy conserved,
a compression below the strong-shock limit 4, the shock moving out) and the 3% criterion
is checked at 64^3 by `bench/hydro/acceptance.py sedov`.
"""

import numpy as np
import pytest

from support import ROOT, read_parameters, run_gcturb, write_parameters
from ics import hydro_tests
from analysis import snapshot

SETUP = "hydro"
TIMES = (0.02, 0.04, 0.06)
TOLERANCE = 0.03       # issue 4: the shock radius within 3% of the self-similar one
ENERGY_TOLERANCE = 0.01  # total energy: the same 1% the Evrard test asks of the scheme
ESTIMATORS = ("peak_radius", "half_radius")


def measure(path):
    """Both shock radii of one snapshot (ics.hydro_tests.shock_radius), the exact radius,
    the mean h of the particles at the peak, and what the estimators give for the exact
    solution smoothed with the kernel at that h (ics.hydro_tests.smoothed_sedov_shock)."""
    header, parts = snapshot.read_snapshot(str(path))
    t, gas = float(header["Time"]), parts[0]
    found = hydro_tests.shock_radius(gas["Coordinates"], gas["Density"], gas["Masses"])
    exact = hydro_tests.sedov_radius(t)
    r = np.linalg.norm(gas["Coordinates"] - 0.5, axis=1)
    shell = np.abs(r - found["peak_radius"]) < 0.25 / len(r) ** (1.0 / 3.0)
    h = float(np.mean(gas["SmoothingLength"][shell]))
    smoothed = hydro_tests.smoothed_sedov_shock(t, h)
    return dict(time=t, exact=exact, h=h, peak=found["peak"], smoothed_peak=smoothed["peak"],
                **{name: found[name] for name in ESTIMATORS},
                **{f"{name}_error": found[name] / exact - 1 for name in ESTIMATORS},
                **{f"{name}_bias": smoothed[name] / exact - 1 for name in ESTIMATORS})


def run_sedov(workdir, n_side, ranks=1, times=TIMES, setup=SETUP, glass=False, extra=None):
    """Runs the blast on n_side^3 particles (lattice or glass) in `workdir`, with the
    parameters `extra` on top of the example's; returns the measures of each snapshot after
    t = 0, the energy log and the process."""
    ics = hydro_tests.sedov_ics(n_side, glass=glass)
    hydro_tests.write_gas(workdir / "sedov_ics", ics, box=1.0)
    params = read_parameters(ROOT / "paramfiles/examples/sedov.param")
    params.update(InitCondFile="sedov_ics.hdf5", OutputDir="out", TimeMax=repr(times[-1]),
                  TimeOfFirstSnapshot=repr(times[0]), TimeBetSnapshot=repr(times[1] - times[0]))
    params.update(extra or {})
    proc = run_gcturb(write_parameters(workdir / "sedov.param", params), ranks=ranks, setup=setup)
    results = [measure(p) for p in sorted((workdir / "out").glob("snapshot_*.hdf5"))]
    return [r for r in results if r["time"] > 0], np.loadtxt(workdir / "out/energy.txt", ndmin=2), proc


def passes(results, times=TIMES):
    """Issue 4's criterion: the shock radius (R_half) within TOLERANCE of R(t) at the times."""
    return ([round(r["time"], 6) for r in results] == list(times)
            and all(abs(r["half_radius_error"]) < TOLERANCE for r in results))


def energy_change(energy):
    total = energy[:, 1] + energy[:, 2] + energy[:, 3]
    return total, float(np.abs(total / total[0] - 1).max())


def report(results, energy):
    """The table of the issue: per snapshot R(t), both estimators with their errors and the
    bias each has on the kernel-smoothed exact solution, the peak density (SPH and smoothed
    exact), h at the peak; then the total energy."""
    lines = [f"{'t':>5} {'R(t)':>6} {'R_peak':>6} {'error':>7} {'(bias)':>7} {'R_half':>6} {'error':>7} "
             f"{'(bias)':>7} {'rho_pk':>6} {'(exact)':>7} {'h':>6} {'R/h':>5}"]
    for r in results:
        lines.append(f"{r['time']:5.3f} {r['exact']:6.4f} {r['peak_radius']:6.4f} {r['peak_radius_error']:+7.2%} "
                     f"{r['peak_radius_bias']:+7.2%} {r['half_radius']:6.4f} {r['half_radius_error']:+7.2%} "
                     f"{r['half_radius_bias']:+7.2%} {r['peak']:6.3f} {r['smoothed_peak']:7.3f} {r['h']:6.4f} "
                     f"{r['exact'] / r['h']:5.1f}")
    total, change = energy_change(energy)
    lines.append(f"(bias: the estimator on the exact solution smoothed with the kernel at that h)\n"
                 f"total energy: {total[0]:.6f} -> {total[-1]:.6f} (max change {change:.3%})")
    return "\n".join(lines)


def test_sedov_constant():
    # Kamm & Timmes (2007), and every table since: xi = 1.15167 for gamma = 5/3 (spherical),
    # 1.03275 for 7/5; the RK4 integration of the self-similar equations must give them.
    assert hydro_tests.sedov_xi(5.0 / 3.0) == pytest.approx(1.15167, abs=2e-4)
    assert hydro_tests.sedov_xi(1.4) == pytest.approx(1.03275, abs=2e-4)


def test_kernel_smoothing_of_a_profile():
    # the kernel estimate of uniform density is that density; of rho = r, r + h^2-order terms
    r = np.linspace(0.3, 0.5, 2001)
    assert hydro_tests.smoothed_density(0.4, r, np.ones_like(r), 0.1) == pytest.approx(1.0, rel=1e-9)
    assert hydro_tests.smoothed_density(0.4, r, r, 0.1) == pytest.approx(0.4, rel=0.01)


def test_blast_energy_deposit():
    ics = hydro_tests.sedov_ics(16, energy=1.0, u_background=0.0)
    assert np.sum(ics["mass"] * ics["u"]) == pytest.approx(1.0, rel=1e-12)
    hot = ics["u"] > 0
    # DesNumNgb = 64 particles in the kernel on average; the lattice gives a few fewer or more.
    assert 40 <= hot.sum() <= 90


@pytest.fixture(scope="module")
def blast(tmp_path_factory):
    return run_sedov(tmp_path_factory.mktemp("sedov"), 32, ranks=2)


def test_shock_moves_out(blast):
    results, energy, _ = blast
    print("\nSedov 32^3, 2 ranks\n" + report(results, energy))
    assert [round(r["time"], 6) for r in results] == list(TIMES)
    radii = [r["peak_radius"] for r in results]
    assert radii == sorted(radii)
    for r in results:
        # a strong shock compresses 4x at most (gamma = 5/3); the kernel smooths the peak below
        assert 1.0 < r["peak"] < 4.0
        # the peak lies behind the exact shock, and within a smoothing length of it
        assert r["exact"] - r["h"] < r["peak_radius"] < r["exact"]


def test_blast_energy(blast):
    _, energy, _ = blast
    total = energy[:, 1] + energy[:, 2] + energy[:, 3]
    assert total[0] == pytest.approx(1.0, rel=1e-3)  # E, plus the cold gas's 1e-6
    assert np.abs(total / total[0] - 1).max() < ENERGY_TOLERANCE
