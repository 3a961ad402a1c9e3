"""scripts/thesis_comparison.py on three synthetic runs whose answers are known in closed form.

Each snapshot is a uniform annulus or disk of equal-mass particles at z = +-20 pc on circular
orbits at speed V in the bar's frame (FRAME=rotating, OmegaBar 40 km/s/kpc), with densities at
the exact quantiles of a lognormal, mass-weighted ln n ~ N(m, s^2). Then
  n_ave = exp(m + s^2/2) (mass-weighted mean), the fit of eq. 2.17 about the volume-weighted
  mean n0 = exp(m - s^2/2) has mu = s^2/2 and sigma = s;
  M(<30 pc)/M_gas = (30^2 - a^2)/(b^2 - a^2) for an annulus a..b (cylinders: the z offsets must
  not count);
  l = sum j_z = N V <R> in the rotating frame, plus Omega N <R^2> in the inertial one.
The third run stops a snapshot earlier, so the table is at its last time (1 Myr; the late rates
are from the snapshot at 0.5 Myr), and the
energy.txt of each run holds a different ratio after that time, so the row must be read at t_c.
"""
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.special import ndtri

from helpers import write_gas

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import thesis_comparison  # noqa: E402

N = 4000
M_PART = 1500.0                       # Msun
OMEGA = 40.0                          # km/s/kpc
MYR = 3.0856775814913673e13 / 3.15576e13   # code time unit (pc per km/s) in Myr
ERG = 1.98841e33 * 1e10               # code energy unit (Msun km^2/s^2) in erg
DT = 0.001022712                      # 1000 yr in code time
PROTON_MASS_G, PC_CM = 1.67262192369e-24, 3.0856775814913673e18

# per run: snapshots (t in Myr, inner and outer radius in pc, V km/s, m = mean of ln n, s),
# and energy.txt's kick energy over the nominal at 1 Myr and at 2 Myr
ANNULUS0 = (0.0, 30.0, 100.0, 100.0, np.log(2e4), 0.5)
HALF = (0.5, 10.0, 100.0, 98.0, np.log(1e4), 0.7)
RUNS = {
    "cmz_long_exact_seed1": ([ANNULUS0, HALF, (1.0, 0.0, 100.0, 95.0, np.log(5e3), 1.0),
                              (2.0, 0.0, 100.0, 90.0, np.log(3e3), 1.2)], (1.0, 1.0)),
    "cmz_long_thesis_seed1": ([ANNULUS0, HALF, (1.0, 0.0, 80.0, 110.0, np.log(2e4), 0.8),
                               (2.0, 0.0, 90.0, 100.0, np.log(1e4), 0.7)], (37.0, 50.0)),
    "cmz_long_exact_seed2": ([ANNULUS0, HALF, (1.0, 0.0, 100.0, 97.0, np.log(4e3), 0.9)], (1.0, 1.0)),
}
LABELS = {"cmz_long_exact_seed1": "exact s1", "cmz_long_thesis_seed1": "thesis s1",
          "cmz_long_exact_seed2": "exact s2"}


def write_snapshot(path, t_myr, r_in, r_out, v, m, s, rng):
    u = (np.arange(N) + 0.5) / N
    r = np.sqrt(r_in ** 2 + (r_out ** 2 - r_in ** 2) * u)        # exact quantiles of a uniform annulus
    phi = 2.399963229728653 * np.arange(N)
    z = np.where(np.arange(N) % 2 == 0, 20.0, -20.0)
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    vel = v * np.column_stack([-np.sin(phi), np.cos(phi), np.zeros(N)])
    n = np.exp(m + s * ndtri(rng.permutation(u)))                  # lognormal quantiles, in random order
    rho = n * 2.0 * PROTON_MASS_G * PC_CM ** 3 / 1.98841e33       # Msun/pc^3 for mu = 2
    return write_gas(path, pos, M_PART, vel=vel, rho=rho, time=t_myr / MYR,
                     code={"BuildFlags": "SETUP=cmz FRAME=rotating"}, parameters={"OmegaBar": OMEGA})


def l_sums(r_in, r_out, v):
    """(inertial, rotating) sum of j_z of the annulus: N V <R> + N Omega <R^2>, and N V <R>."""
    mean_r = 2.0 / 3.0 * (r_out ** 3 - r_in ** 3) / (r_out ** 2 - r_in ** 2)
    mean_r2 = 0.5 * (r_in ** 2 + r_out ** 2)
    return N * (v * mean_r + OMEGA / 1000.0 * mean_r2), N * v * mean_r


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    rng = np.random.default_rng(7)
    for name, (snaps, ratios) in RUNS.items():
        out = root / name / "output"
        out.mkdir(parents=True)
        for k, spec in enumerate(snaps):
            write_snapshot(out / ("snapshot_%03d" % k), *spec, rng)
        # exact s2 as a run with individual steps: its injections count SourceTimestep
        steps = ("IndividualTimesteps 1\nMaxSizeTimestep %r\nSourceTimestep %r\n" % (32 * DT, DT)
                 if name == "cmz_long_exact_seed2" else "MaxSizeTimestep %r\n" % DT)
        (out / "parameters-usedvalues").write_text("TurbStepsBetweenInjections 2\n%sTimeMax %r\n" % (steps, 50 / MYR))
        rows = np.zeros((5, 34))
        rows[:, 0] = np.arange(5) * 0.5 / MYR                       # 0, 0.5, ..., 2 Myr
        injections = np.arange(5) * 250                              # one per 2 steps of 1000 yr
        rows[:, 29] = np.where(np.arange(5) <= 2, ratios[0], ratios[1]) * injections * 1e47 / ERG
        np.savetxt(out / "energy.txt", rows)
        log = np.zeros((3, 15))
        log[:, 0] = np.array([0.5, 1.0, 1.5]) / MYR
        log[:, 10:13] = [[1e9, 2e9, -3e8], [1e9, 2e9, -2e8], [1e9, 2e9, -7e8]]   # dL x, y, z (Msun pc km/s)
        np.savetxt(out / "turb.txt", log, header=" time injection sign ...")
    md = root / "table.md"
    md.write_text("# Thesis comparison\n\n## Intro\n\nkept\n\n## %s\n\nold rows\n\n## Reading the table\n\nkept too\n"
                  % thesis_comparison.SECTION)
    js = root / "table.json"
    assert thesis_comparison.main(["--runs", str(root), "--markdown", str(md), "--json", str(js)]) == 0
    return json.loads(js.read_text()), md.read_text()


def row_at(data, name, t):
    return next(r for r in data["runs"][LABELS[name]]["rows"] if abs(r["time_myr"] - t) < 1e-6)


def test_latest_common_time_is_the_shortest_runs_end(result):
    """The table is at the time every run has reached: 1 Myr, the end of exact s2."""
    data, md = result
    assert data["t_common_myr"] == pytest.approx(1.0, rel=1e-9)
    assert "t_c = 1 Myr of 50" in md


@pytest.mark.parametrize("name", list(RUNS))
def test_density_statistics(result, name):
    """n_ave = exp(m + s^2/2) and the median exp(m) to 0.5%, the fit's mu = s^2/2 and sigma = s to
    0.01: the quantile sampling of N = 4000 stops the tails at |z| = 3.5, which lowers the
    mean by 0.15% at s = 1.2 (measured), and the 0.1-wide bins shift the fit by <= 0.002."""
    data, _ = result
    for t, _, _, _, m, s in RUNS[name][0]:
        r = row_at(data, name, t)
        assert r["n_ave_cm3"] == pytest.approx(np.exp(m + s * s / 2), rel=0.005)
        assert r["n_median_cm3"] == pytest.approx(np.exp(m), rel=0.005)
        assert r["fit_mu"] == pytest.approx(s * s / 2, abs=0.01)
        assert r["fit_sigma"] == pytest.approx(s, abs=0.01)


@pytest.mark.parametrize("name", list(RUNS))
def test_cavity_filling_in_cylinders(result, name):
    """M(<30 pc)/M_gas = (30^2 - a^2)/(b^2 - a^2) for an annulus a..b (0 for the one from 30 pc),
    within one particle: the z = +-20 pc offsets would put about half of them outside a sphere."""
    data, _ = result
    for t, r_in, r_out, _, _, _ in RUNS[name][0]:
        r = row_at(data, name, t)
        want = max(0.0, (30.0 ** 2 - r_in ** 2) / (r_out ** 2 - r_in ** 2))
        assert r["cavity_filling"] == pytest.approx(want, abs=1.0 / N)
        assert r["m30_msun"] == pytest.approx(want * N * M_PART, abs=M_PART)


@pytest.mark.parametrize("name", list(RUNS))
def test_angular_momentum_in_both_frames(result, name):
    """l and its change since t = 0 in the inertial frame (Omega R^2 added back) and in the bar's
    frame, to 1e-3 of l: the quantile sums of <R> differ from the integral by 4e-7 (measured);
    the two frames' l differ by Omega <R^2>/(V <R>) = 2-4% here, and their changes since t = 0
    by 0.03-0.7 percentage points."""
    data, _ = result
    l0_in, l0_rot = l_sums(*RUNS[name][0][0][1:4])
    for t, r_in, r_out, v, _, _ in RUNS[name][0]:
        r = row_at(data, name, t)
        l_in, l_rot = l_sums(r_in, r_out, v)
        assert r["l_inertial"] == pytest.approx(l_in, rel=1e-3)
        assert r["l_rotating"] == pytest.approx(l_rot, rel=1e-3)
        assert r["dl_inertial"] == pytest.approx(l_in / l0_in - 1, abs=1e-3)
        assert r["dl_rotating"] == pytest.approx(l_rot / l0_rot - 1, abs=1e-3)
        assert r["l_thesis_scale"] == pytest.approx(l_in * 1e6 / N, rel=1e-3)


def test_injected_energy_read_at_the_common_time(result):
    """energy.txt's kick energy at t_c = 1 Myr over 500 injections x 1e47 erg: 1 for the exact
    runs, 37 for the thesis-mode run (50 at its last row, which must not be taken)."""
    data, _ = result
    for name, (_, ratios) in RUNS.items():
        e = data["runs"][LABELS[name]]["energy"]
        assert e["injections"] == 500
        assert e["ratio"] == pytest.approx(ratios[0], rel=1e-6)
        assert e["t_reached_myr"] == pytest.approx(2.0, rel=1e-9)


def test_kicks_angular_momentum_to_the_common_time(result):
    """The turbulence log's z angular momentum summed over the injections up to t_c = 1 Myr
    (-5e8 Msun km/s pc; the one at 1.5 Myr, -7e8, must be left out) over L_z(0) = m l(0),
    to 1e-3 of the quotient (the quantile sums of l, as above)."""
    data, _ = result
    for name, (snaps, _) in RUNS.items():
        lz0 = M_PART * l_sums(*snaps[0][1:4])[0]
        run = data["runs"][LABELS[name]]
        assert run["kicks_dLz_over_Lz0"] == pytest.approx(-5e8 / lz0, rel=1e-3)


def test_late_rates_from_half_the_common_time(result):
    """The late rates are taken from the last snapshot at or before t_c/2 (0.5 Myr here) to t_c:
    the change of l over l(0) per Myr, and the kicks' -2e8 Msun km/s pc between the two over
    L_z(0) per Myr (1e-3: the quantile sums of l, as above)."""
    data, _ = result
    for name, (snaps, _) in RUNS.items():
        run = data["runs"][LABELS[name]]
        l0, l_half, l1 = (l_sums(*snaps[k][1:4])[0] for k in range(3))
        assert run["late_window_myr"] == pytest.approx([0.5, 1.0])
        assert run["late_dl_per_myr"] == pytest.approx((l1 - l_half) / l0 / 0.5, abs=1e-3)
        assert run["late_kicks_dLz_per_myr"] == pytest.approx(-2e8 / (M_PART * l0) / 0.5, rel=1e-3)


def test_markdown_rows_and_seed_spread(result):
    """The section is replaced and the others kept; the n_ave row has each run's value at t_c,
    the seed spread |exact s1 - exact s2| and the thesis's range 1e3-1e4 applied."""
    data, md = result
    assert "kept\n" in md and "kept too" in md and "old rows" not in md
    line = next(x for x in md.splitlines() if x.startswith("| n_ave = mass-weighted mean n"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    s1, th, s2 = (row_at(data, n, 1.0)["n_ave_cm3"] for n in RUNS)
    assert [float(c) for c in cells[2:6]] == pytest.approx([s1, th, s2, abs(s1 - s2)], rel=2e-3)
    assert cells[6] == "exact s1 yes; thesis s1 no; exact s2 yes"
    line = next(x for x in md.splitlines() if x.startswith("| cavity filling"))
    assert line.endswith("exact s1 fills; thesis s1 fills; exact s2 fills |")
    assert md.count("\n| 2 |") == 1 and md.count("\n| 1 |") == 1     # the time series: one row per time


def test_a_branch_continues_its_run(tmp_path):
    """A run stopped after 1 Myr and continued from its 0.5-Myr snapshot in a branch (TimeBegin
    0.5 Myr): the series takes the run's snapshots up to 0.5 Myr and the branch's after (not the
    run's own 1-Myr one); the kick energy adds the run's count at 0.5 Myr to the branch's, which
    starts at 0; the kicks' angular momentum sums the run's injections up to 0.5 Myr and the
    branch's after. A name without snapshots is skipped."""
    rng = np.random.default_rng(3)
    run, branch = tmp_path / "run" / "output", tmp_path / "run_from001" / "output"
    for d in (run, branch):
        d.mkdir(parents=True)
    for k, spec in enumerate([ANNULUS0, HALF, (1.0, 0.0, 100.0, 50.0, np.log(5e3), 1.0)]):
        write_snapshot(run / ("snapshot_%03d" % k), *spec, rng)
    for k, spec in enumerate([(1.0, 0.0, 100.0, 95.0, np.log(5e3), 1.0), (1.5, 0.0, 100.0, 90.0, np.log(3e3), 1.2)]):
        write_snapshot(branch / ("snapshot_%03d" % k), *spec, rng)
    (run / "parameters-usedvalues").write_text("TimeBegin 0\n")
    (branch / "parameters-usedvalues").write_text("TimeBegin %r\n" % (0.5 / MYR))
    for d, times, injected in ((run, [0.0, 0.5, 1.0], [0.0, 10.0, 20.0]), (branch, [0.5, 1.0, 1.5], [0.0, 3.0, 6.0])):
        rows = np.zeros((3, 34))
        rows[:, 0] = np.array(times) / MYR
        rows[:, 29] = injected
        np.savetxt(d / "energy.txt", rows)
    for d, times, dlz in ((run, [0.25, 0.5, 0.75], [1.0, 2.0, 4.0]), (branch, [0.75, 1.25], [8.0, 16.0])):
        log = np.zeros((len(times), 15))
        log[:, 0] = np.array(times) / MYR
        log[:, 12] = dlz
        np.savetxt(d / "turb.txt", log)
    segs = thesis_comparison.segments(tmp_path, ("run", "run_from001", "missing"))
    assert [d.name for d, _, _ in segs] == ["run", "run_from001"]
    assert segs[1][1] == pytest.approx(0.5, rel=1e-12)
    series = thesis_comparison.run_series(segs)
    assert [r["time_myr"] for r in series] == pytest.approx([0.0, 0.5, 1.0, 1.5], abs=1e-9)
    assert series[2]["l_inertial"] == pytest.approx(l_sums(0.0, 100.0, 95.0)[0], rel=1e-3)  # the branch's
    units = thesis_comparison.run_units(tmp_path / "run")
    for t, want in ((0.5, 10.0), (1.0, 13.0), (1.5, 16.0)):
        e, last = thesis_comparison.injected_energy(segs, t, units.myr, 1.0)
        assert e == pytest.approx(want) and last == pytest.approx(1.5)
    scale = units.msun * units.pc * units.km_s
    for t, want in ((0.5, 3.0), (1.0, 11.0), (1.5, 27.0)):
        assert thesis_comparison.kick_angular_momentum(segs, t, units) == pytest.approx(want * scale)


def test_far_gas_came_from_the_centre(tmp_path):
    """far_gas at t = 2 Myr: particles 1 and 3 are beyond 1 kpc and were inside 10 pc at an
    earlier snapshot, particle 2 is beyond 1 kpc and never was, particle 4 stays at 20 pc; the
    snapshot at 1 Myr stores the particles in another order (matched by ParticleIDs). At 1 Myr
    only particle 2 is beyond 1 kpc; particle 3's 3 pc at that last snapshot is not "before"."""
    out = tmp_path / "run" / "output"
    out.mkdir(parents=True)
    radii = {0.0: [5.0, 1500.0, 50.0, 20.0], 1.0: [400.0, 1600.0, 3.0, 20.0], 2.0: [2000.0, 1700.0, 1200.0, 20.0]}
    for k, (t, r) in enumerate(radii.items()):
        order = [2, 0, 3, 1] if t == 1.0 else [0, 1, 2, 3]
        pos = np.column_stack([np.asarray(r)[order], np.zeros(4), np.zeros(4)])
        write_gas(out / ("snapshot_%03d" % k), pos, M_PART, rho=np.ones(4), time=t / MYR,
                  ids=np.asarray(order) + 1)
    segs = thesis_comparison.segments(tmp_path, "run")
    assert thesis_comparison.far_gas(segs, 2.0) == (3, 2)
    assert thesis_comparison.far_gas(segs, 1.0) == (1, 0)
