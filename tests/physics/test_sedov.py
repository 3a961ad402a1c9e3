"""The Sedov-Taylor blast (E = 1, rho = 1, gamma = 5/3) in a periodic
unit box, on a glass (ics/glass.py) or a cubic lattice, the energy in the central particles by
kernel weighting (ics/hydro_tests.py sedov), the example parameter file
paramfiles/examples/sedov.param, snapshots at t = 0.02, 0.04, 0.06: R = 0.24-0.37, so the
shock (with its kernel foot, R + 2h < 0.45 at 64^3) stays inside the box's half width, where
it meets the blasts of the periodic images at t = 0.1, and R/h = 8-13 at 64^3; earlier the
blast is under-resolved (R/h = 6 at t = 0.01) and still remembers the deposit (h = 0.04).

Two shock radii from the mass-weighted mean SPH density in spherical shells half a spacing
wide (ics.hydro_tests.shock_radius): the density peak and the outer half-jump R_half (where
the profile falls to (peak + rho0)/2 outside the peak, the Sod test's shock position). Each
is also applied to the exact solution smoothed as SPH smooths it (the kernel at the adaptive
h of eq. 2.4, ics.hydro_tests.smoothed_sedov_shock), which gives the estimator's own bias at
this resolution: the swept-up mass sits in a shell a few percent of R thick behind the
shock, so the peak lies inside R (-3.3% to -2.6% at 64^3) and R_half outside (+1.7% to
+0.8%); both biases fall with h/R. The criterion (shock radius within 3% of
R(t) = xi (E t^2/rho)^(1/5), xi = 1.1517) uses R_half: its bias is the smaller, shrinks the
faster with resolution, and the definition is the Sod test's. At 64^3 it holds on the glass
(+2.0%, +1.8%, +2.5%) and fails on the lattice at t = 0.06 (+1.6%, +1.6%, +3.1%), checked by
`bench/hydro/full_size.py sedov [--ics lattice]` (13-14 minutes each on the shared machine).

make test runs the 32^3 glass (30 s of CPU), where R/h = 4-6.5 and R_half's bias alone is
+5.6% at t = 0.02: there the 3% applies to what the solver controls, R_half minus the
smoothed exact R_half, and the run must also conserve energy, stay below the strong-shock
compression 4, bracket R(t) between its two estimators and be isotropic (the lattice is not:
its R_half is 4.3% smaller along the diagonals at t = 0.02, 32^3).
"""

import numpy as np
import pytest

from support import ROOT, read_parameters, run_gcturb, write_parameters
from ics import hydro_tests
from analysis import snapshot

SETUP = "hydro"
TIMES = (0.02, 0.04, 0.06)
TOLERANCE = 0.03       # the shock radius within 3% of the self-similar one
ENERGY_TOLERANCE = 0.01  # total energy: the same 1% the Evrard test asks of the scheme
ENERGY_FIT_TOLERANCE = 0.06  # E from the fit of R(t) over the snapshots (test_blast_energy_from_shock_radii)
ESTIMATORS = ("peak_radius", "half_radius")


def measure(path):
    """Both shock radii of one snapshot (ics.hydro_tests.shock_radius), the exact radius,
    the mean h of the particles at the peak, and what the estimators give for the exact
    solution as SPH particles of this mass smooth it (ics.hydro_tests.smoothed_sedov_shock)."""
    header, parts = snapshot.read_snapshot(str(path))
    t, gas = float(header["Time"]), parts[0]
    found = hydro_tests.shock_radius(gas["Coordinates"], gas["Density"], gas["Masses"])
    exact = hydro_tests.sedov_radius(t)
    r = np.linalg.norm(gas["Coordinates"] - 0.5, axis=1)
    shell = np.abs(r - found["peak_radius"]) < 0.25 / len(r) ** (1.0 / 3.0)
    h = float(np.mean(gas["SmoothingLength"][shell]))
    smoothed = hydro_tests.smoothed_sedov_shock(t, float(np.mean(gas["Masses"])))
    anisotropy = hydro_tests.shock_anisotropy(gas["Coordinates"], gas["Density"], gas["Masses"])
    return dict(time=t, exact=exact, h=h, peak=found["peak"], smoothed_peak=smoothed["peak"], anisotropy=anisotropy,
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
    """The criterion: the shock radius (R_half) within TOLERANCE of R(t) at the times."""
    return ([round(r["time"], 6) for r in results] == list(times)
            and all(abs(r["half_radius_error"]) < TOLERANCE for r in results))


def energy_change(energy):
    total = energy[:, 1] + energy[:, 2] + energy[:, 3]
    return total, float(np.abs(total / total[0] - 1).max())


def report(results, energy):
    """The table: per snapshot R(t), both estimators with their errors and the
    bias each has on the kernel-smoothed exact solution, the peak density (SPH and smoothed
    exact), h at the peak; then the total energy."""
    lines = [f"{'t':>5} {'R(t)':>6} {'R_peak':>6} {'error':>7} {'(bias)':>7} {'R_half':>6} {'error':>7} "
             f"{'(bias)':>7} {'rho_pk':>6} {'(exact)':>7} {'h':>6} {'R/h':>5} {'diag/ax':>7}"]
    for r in results:
        lines.append(f"{r['time']:5.3f} {r['exact']:6.4f} {r['peak_radius']:6.4f} {r['peak_radius_error']:+7.2%} "
                     f"{r['peak_radius_bias']:+7.2%} {r['half_radius']:6.4f} {r['half_radius_error']:+7.2%} "
                     f"{r['half_radius_bias']:+7.2%} {r['peak']:6.3f} {r['smoothed_peak']:7.3f} {r['h']:6.4f} "
                     f"{r['exact'] / r['h']:5.1f} {r['anisotropy']:+7.2%}")
    total, change = energy_change(energy)
    lines.append(f"(bias: the estimator on the exact solution smoothed as SPH smooths it, adaptive h;\n"
                 f" diag/ax: R_half within 20 degrees of the diagonals over that about the axes, minus 1)\n"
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


def test_shock_estimators_on_known_profiles():
    # A kernel-smoothed step (rho 4 inside R, 1 outside, R/h = 50): the outer half-jump is
    # the step to O((h/R)^2) (the sphere's curvature), within 0.1%.
    R, h = 0.3, 0.006
    s = np.linspace(R - 3 * h, R + 2 * h, 201)
    step = []
    for x in s:
        r = np.linspace(max(x - h, 0), x + h, 4001)
        step.append(hydro_tests.smoothed_density(x, r, np.where(r < R, 4.0, 1.0), h))
    assert hydro_tests.profile_shock(s, np.array(step))["half_radius"] == pytest.approx(R, rel=1e-3)
    # A parabola sampled off its vertex: the peak estimator returns the vertex exactly.
    x = np.linspace(0.1, 0.2, 11)
    found = hydro_tests.profile_shock(x, 3.0 - 50.0 * (x - 0.1537) ** 2)
    assert found["peak_radius"] == pytest.approx(0.1537, rel=1e-12)
    # The Sedov shell smoothed as SPH smooths it at 64^3: the biases of the module docstring,
    # which make the peak fail the 3% criterion for a perfect solver and R_half pass it.
    exact = hydro_tests.sedov_radius(0.02)
    smoothed = hydro_tests.smoothed_sedov_shock(0.02, 1.0 / 64**3, samples=61)
    assert -0.04 < smoothed["peak_radius"] / exact - 1 < -0.025
    assert 0.01 < smoothed["half_radius"] / exact - 1 < 0.025


def test_blast_energy_deposit():
    ics = hydro_tests.sedov_ics(16, energy=1.0, u_background=0.0)
    assert np.sum(ics["mass"] * ics["u"]) == pytest.approx(1.0, rel=1e-12)
    hot = ics["u"] > 0
    # DesNumNgb = 64 particles in the kernel on average; the lattice gives a few fewer or more.
    assert 40 <= hot.sum() <= 90


@pytest.fixture(scope="module")
def blast(tmp_path_factory):
    return run_sedov(tmp_path_factory.mktemp("sedov"), 32, ranks=2, glass=True)


def test_shock_moves_out(blast):
    results, energy, _ = blast
    print("\nSedov 32^3 glass, 2 ranks\n" + report(results, energy))
    assert [round(r["time"], 6) for r in results] == list(TIMES)
    for name in ESTIMATORS:
        radii = [r[name] for r in results]
        assert radii == sorted(radii), name
    for r in results:
        # a strong shock compresses 4x at most (gamma = 5/3); the kernel smooths the peak below
        assert 1.0 < r["peak"] < 4.0
        # the kernel puts the peak inside R(t) and the outer half-jump outside it (the signs of
        # the estimators' biases on the smoothed exact solution), each within h of R(t)
        assert r["exact"] - r["h"] < r["peak_radius"] < r["exact"] < r["half_radius"] < r["exact"] + r["h"]


def test_shock_radius_against_smoothed_exact(blast):
    # the 3%, on R_half less the bias a perfect solver would have at 32^3 (measured at the three
    # times: -0.2%, -1.1%, -0.9%); a blast energy off by 16% moves R by 3%, which the energy
    # fit below catches
    results, _, _ = blast
    for r in results:
        assert abs(r["half_radius_error"] - r["half_radius_bias"]) < TOLERANCE, r


def fitted_energy(results):
    """The blast energy the shock radii imply: R = xi (E t^2/rho)^(1/5) fitted to R_half less
    its smoothing bias at every snapshot, with the slope 2/5 fixed (least squares in log R):
    E = rho (R / xi)^5 / t^2 at the geometric mean of the times."""
    xi = hydro_tests.sedov_xi()
    logs = [5 * np.log(r["half_radius"] / (1 + r["half_radius_bias"]) / xi) - 2 * np.log(r["time"]) for r in results]
    return float(np.exp(np.mean(logs)))


def test_blast_energy_from_shock_radii(blast):
    # R ~ E^(1/5), so the 3% on each radius above lets E be 16% off (the 16% more energy of a
    # planted bug in the deposit gives R_half less its bias +1.9%, +1.4%, +2.3%: it passes
    # there); the fit over the three times asks E to 6% (1.2% in R). Measured (32^3 glass,
    # 2 ranks): E_fit = 0.964 with the code, 1.093 with E 16% too large in the ICs.
    # test_blast_energy checks the energy the run was given; this, that it drives the shock.
    results, _, _ = blast
    assert abs(fitted_energy(results) - 1.0) < ENERGY_FIT_TOLERANCE, [
        (r["time"], r["half_radius_error"], r["half_radius_bias"]) for r in results]


def test_glass_blast_is_spherical(blast):
    # within 2%: measured 0.1-0.7% on the glass; the lattice at 32^3 gives -4.3% at t = 0.02
    results, _, _ = blast
    for r in results:
        assert abs(r["anisotropy"]) < 0.02, r


def test_blast_energy(blast):
    _, energy, _ = blast
    total, change = energy_change(energy)
    assert total[0] == pytest.approx(1.0, rel=1e-3)  # E, plus the cold gas's 1e-6
    assert change < ENERGY_TOLERANCE
