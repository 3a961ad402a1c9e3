"""The Sod shock tube through the program (SETUP=hydro).

rho 1 / 0.125, P 1 / 0.1, gamma 5/3, at rest, in the periodic 2 x 0.125 x 0.125 box with cubic
lattices of spacing d (x < 1) and 2d (x > 1), d = 1/48 and 1/64, to t = 0.2 with the adaptive
Courant step (CourantFac 0.15), 64 +- 2 neighbours, ArtBulkViscConst 0.75, cubic spline. The
exact solution is tests/physics/sod_setup.py's Riemann solver; errors are per particle over
0.6 < x < 1.4 (the waves of the second interface at x = 0 = 2 do not reach it by t = 0.2).

Not d = 1/32: the right state's h at 64 neighbours, 2.48 x 2/32 = 0.155, exceeds the 0.125 width
of the box, beyond which no kernel can hold 64 neighbours' images (h is capped there and the
run says so). The finer lattice 1/128 costs ~40 s and is in bench/hydro (`make bench`)."""
import numpy as np
import pytest

from support import run_gcturb
from sod_setup import GAMMA, ExactRiemann, errors, read_final, write_sod

RANKS = (1, 2, 4)
COARSE = 48  # the rank-count comparison runs here (cheaper than 1/64)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for cells, ranks in ((64, 1), *((COARSE, r) for r in RANKS)):
        d = tmp_path_factory.mktemp(f"sod{cells}_np{ranks}")
        run_gcturb(write_sod(d, cells), ranks=ranks, setup="hydro", timeout=600)
        header, gas = read_final(d)
        out[cells, ranks] = dict(dir=d, header=header, gas=gas, err=errors(gas))
    return out


def test_reaches_t_end(runs):
    for r in runs.values():
        assert r["header"]["Time"] == pytest.approx(0.2, abs=1e-12)


def test_density_l1_window(runs):
    # A regression window, not a comparison with another code (no other code's run on these
    # ICs is in the repository): gcturb's own 1/64 result, 0.01631 per particle, +- 0.0005
    # about 0.016. Alpha doubled gives 0.01639, inside: the viscosity's strength is tested by
    # tests/physics/test_gresho.py.
    l1 = runs[64, 1]["err"]["l1_rho"]
    assert 0.0155 <= l1 <= 0.0165, l1


def test_velocity_and_pressure_errors_converge(runs):
    # A finer lattice must lower the L1 of v and P (the shock and contact widths scale with h).
    # Not that of rho: most of it is the post-rarefaction plateau (rho ~ 0.52 against 0.48),
    # set by the ratio of h to the spacing of the stretched lattice planes, which 64
    # neighbours fix at every resolution.
    coarse, fine = runs[COARSE, 1]["err"], runs[64, 1]["err"]
    for key in ("l1_v", "l1_p"):
        assert fine[key] < coarse[key], (key, coarse[key], fine[key])


@pytest.mark.parametrize("cells", (COARSE, 64))
def test_shock_and_contact_within_two_h(runs, cells):
    e = runs[cells, 1]["err"]
    assert abs(e["shock"] - e["shock_exact"]) < 2 * e["h_shock"], e
    assert abs(e["contact"] - e["contact_exact"]) < 2 * e["h_contact"], e


def test_energy_and_momentum_conserved(runs):
    # The entropy formulation conserves energy up to the time integration (KDK at Courant
    # 0.15: ~1e-4 here); 1e-3 would flag a missing viscous heating term (a few 1e-3). Pair
    # forces are antisymmetric: momentum to round-off.
    energy = np.loadtxt(runs[64, 1]["dir"] / "out" / "energy.txt")
    total = energy[:, 1] + energy[:, 3]  # thermal + kinetic (no gravity in SETUP=hydro)
    assert abs(total[-1] - total[0]) / total[0] < 1e-3
    gas = runs[64, 1]["gas"]
    p = (gas["Masses"][:, None] * gas["Velocities"]).sum(axis=0)
    scale = (gas["Masses"] * np.linalg.norm(gas["Velocities"], axis=1)).sum()
    assert np.all(np.abs(p) < 1e-10 * scale), p / scale


@pytest.fixture(scope="module")
def half_step(tmp_path_factory):
    """The 1/64 tube again with CourantFac halved (0.075): 9 s on the shared machine."""
    d = tmp_path_factory.mktemp("sod64_half_step")
    run_gcturb(write_sod(d, 64, extra_parameters={"CourantFac": 0.075}), setup="hydro", timeout=600)
    return np.loadtxt(d / "out" / "energy.txt")


def test_energy_error_falls_with_the_step(runs, half_step):
    # KDK with the forces at velocities predicted to the force time with the last (gravity
    # and hydro) accelerations: the energy error falls with the step, 1.17e-4 at CourantFac
    # 0.15 to 7.1e-5 at 0.075 (x 1/1.65). Velocities predicted without the hydro acceleration
    # (half a step stale in the viscosity: first order in dt) give 1.63e-4 and 1.58e-4 (x 1/1.03).
    # Asked: below 1.1e-4 at 0.075 and at least 1.3 x smaller than at 0.15.
    def change(energy):
        total = energy[:, 1] + energy[:, 3]
        return abs(total[-1] - total[0]) / total[0]

    coarse, fine = change(np.loadtxt(runs[64, 1]["dir"] / "out" / "energy.txt")), change(half_step)
    assert fine < 1.1e-4 and fine * 1.3 < coarse, (coarse, fine)


def test_snapshot_carries_the_sph_blocks(runs):
    gas = runs[64, 1]["gas"]
    for block in ("InternalEnergy", "Density", "SmoothingLength"):
        assert np.all(np.isfinite(gas[block])) and np.all(gas[block] > 0), block
    # u = A rho^(gamma-1)/(gamma-1) kept in sync: the shocked gas, between the contact and the
    # shock (more than 2 h from both), carries u* = p* / ((gamma-1) rho*_R) = 1.92, not its
    # initial 1.2; 5%: the smeared post-shock state of SPH at this resolution (P -5%, rho -4%).
    ex = ExactRiemann()
    x = gas["Coordinates"][:, 0]
    shocked = (x > 1.25) & (x < 1.30)
    u_exact = ex.p_star / ((GAMMA - 1) * ex.star_density(ex.r))
    assert shocked.sum() > 10
    assert np.allclose(gas["InternalEnergy"][shocked], u_exact, rtol=0.05), gas["InternalEnergy"][shocked].mean()


@pytest.mark.parametrize("ranks", RANKS[1:])
def test_rank_count_changes_round_off_only(runs, ranks):
    # Every pair is summed on the rank of its first particle whatever the decomposition; only
    # the order of the sums changes (about 1e-16 per step, grown over the ~40 steps to ~1e-13).
    # A missing or doubled ghost changes rho by at least m W / rho ~ 1e-3.
    a, b = runs[COARSE, 1]["gas"], runs[COARSE, ranks]["gas"]
    assert np.array_equal(a["ParticleIDs"], b["ParticleIDs"])
    rel_rho = np.max(np.abs(a["Density"] - b["Density"]) / a["Density"])
    dv = np.max(np.abs(a["Velocities"] - b["Velocities"])) / np.max(np.abs(a["Velocities"]))
    assert rel_rho < 1e-10 and dv < 1e-10, (rel_rho, dv)
