"""analysis.viscosity on a synthetic series whose Mdot, Sigma, thickness, Omega and c_s are
known exactly: both methods of thesis Table 3.2 to round-off.

Each snapshot: an annulus of NA particles at 30 pc (inside the 3 pc annulus) in solid-body
rotation at Omega, half at |z| = 1 pc and half at |z| = 3 pc (H_rms = sqrt(5) pc, half-mass
height 2 pc with the midpoint quantile); n_in(t) particles at 5 pc growing by RATE per code
time (Mdot through R_mdot = 20 pc), taken from a reservoir at 60 pc."""
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import common
from analysis import viscosity
from helpers import ROOT_DIR, write_gas

NA, NTOT, MP, R, DR = 2000, 6000, 5.0, 30.0, 3.0
OMEGA = 0.1           # km/s/pc = 100 km/s/kpc
CS = 0.64             # km/s
RATE = 250            # particles per code time (pc / (km/s))
CODE_TIME_YR = common.PARSEC_CM / 1e5 / common.YEAR_S


def series(tmp_path, frame_omega=0.0, u=CS ** 2, code=None, parameters=None, times=(3, 0, 2, 1), annulus_r=R):
    """annulus_r: where the annulus's particles sit (R + 4 DR: none in the annulus at R)."""
    files = []
    for t in times:       # written out of time order: the command sorts by time
        k = np.arange(NTOT)
        n_in = 1000 + RATE * t
        r = np.where(k < NA, annulus_r + DR * 0.4 * np.sin(k), np.where(k < NA + n_in, 5.0, 60.0))
        phi = k * 2.399963229728653
        z = np.where(k < NA, np.where(k % 2 == 0, 1.0, 3.0) * np.where(k % 4 < 2, 1.0, -1.0), 0.0)
        pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
        v_phi = (OMEGA - frame_omega) * r
        vel = np.column_stack([-v_phi * np.sin(phi), v_phi * np.cos(phi), 0 * r])
        files.append(write_gas(tmp_path / ("s%d" % t), pos, MP, vel=vel, time=float(t), u=u, code=code,
                               parameters=parameters))
    return files


def expected(cs=CS):
    sigma = NA * MP / (2 * np.pi * R * DR)                                   # Msun/pc^2
    mdot = RATE * MP / CODE_TIME_YR                                          # Msun/yr
    nu_mdot = (mdot * common.SOLAR_MASS_G / common.YEAR_S
               / (3 * np.pi * sigma * common.SOLAR_MASS_G / common.PARSEC_CM ** 2))
    nu = lambda h_pc: cs * 1e5 * h_pc * common.PARSEC_CM
    return {"sigma_msun_pc2": sigma, "mdot_msun_per_yr": mdot, "nu_mdot_cm2_s": nu_mdot, "c_s_km_s": cs,
            "omega_km_s_kpc": OMEGA * 1e3, "H_cs_over_omega_pc": cs / OMEGA, "H_rms_pc": np.sqrt(5.0),
            "H_half_pc": 2.0, "nu_cs_H_omega_cm2_s": nu(cs / OMEGA), "nu_cs_H_rms_cm2_s": nu(np.sqrt(5.0)),
            "nu_cs_H_half_cm2_s": nu(2.0)}


def run(files, stem, *extra):
    assert viscosity.main(files + ["--radius", str(R), "--mdot-radius", "20", "--annulus", str(DR),
                                   "--output", stem] + list(extra)) == 0
    return json.load(open(stem + ".json"))


def check(row, want):
    for key, value in want.items():
        assert row[key] == pytest.approx(value, rel=1e-9), key


def test_both_methods_isothermal(tmp_path):
    files = series(tmp_path, code={"BuildFlags": "SETUP=x EOS=isothermal FRAME=inertial"})
    out = run(files, str(tmp_path / "v"))
    check(out["table"][0], expected())
    assert out["time_myr"] == sorted(out["time_myr"])
    # the CSV table carries the same numbers
    t = np.genfromtxt(str(tmp_path / "v.csv"), delimiter=",", names=True, skip_header=2)
    assert float(t["nu_mdot_cm2_s"]) == pytest.approx(expected()["nu_mdot_cm2_s"], rel=1e-7)


def test_adiabatic_u_rotating_frame_and_window(tmp_path):
    """EOS=adiabatic: c_s^2 = gamma (gamma - 1) u; FRAME=rotating: OmegaBar is added back."""
    u = CS ** 2 / (5 / 3 * 2 / 3)
    files = series(tmp_path, frame_omega=0.04, u=u, code={"BuildFlags": "EOS=adiabatic FRAME=rotating"},
                   parameters={"OmegaBar": 40.0})
    out = run(files, str(tmp_path / "a"), "--window", "0.5", "2.5")   # t = 1, 2 code units: 0.98, 1.96 Myr
    assert out["table"][0]["snapshots_in_window"] == 2
    check(out["table"][0], expected())


def test_given_cs_and_omega(tmp_path):
    files = series(tmp_path, times=(0, 1))
    out = run(files, str(tmp_path / "g"), "--cs", "2", "--omega", "50", "--alpha", "0.5")
    row = out["table"][0]
    assert row["H_cs_over_omega_pc"] == pytest.approx(2.0 / 0.05, rel=1e-12)
    assert row["nu_cs_H_rms_cm2_s"] == pytest.approx(0.5 * 2e5 * np.sqrt(5) * common.PARSEC_CM, rel=1e-9)


def test_errors(tmp_path):
    files = series(tmp_path, times=(0, 1))
    with pytest.raises(common.AnalysisError, match="no snapshot in --window"):
        run(files, str(tmp_path / "e"), "--window", "50", "60")
    with pytest.raises(common.AnalysisError, match="one per --radius"):
        viscosity.main(files + ["--radius", "10", "20", "--mdot-radius", "1", "2", "3"])
    r = subprocess.run([sys.executable, "-m", "analysis.viscosity", str(tmp_path / "missing.hdf5"), "--radius", "3"],
                       cwd=ROOT_DIR, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr


def within_last_digit(value, printed, digits):
    """value agrees with a number the thesis prints with `digits` significant digits, to one
    unit of the last digit (the thesis sometimes truncates: 4.27e23 is printed 4.2e23)."""
    unit = 10 ** (np.floor(np.log10(printed)) - digits + 1)
    return abs(value - printed) < unit


@pytest.mark.parametrize("mdot,sigma,printed,digits", [
    (0.004, 300, 4.2e23, 2),     # thesis section 2.6 (eq. 2.12)
    (0.05, 60, 2.6e25, 2),       # Table 3.2, method 2: SBLT, SBHT, FBLT, FBHT
    (0.03, 80, 1.2e25, 2),
    (0.001, 50, 6.4e23, 2),
    (0.006, 100, 2e24, 1),
])
def test_thesis_method_2_values(mdot, sigma, printed, digits):
    assert within_last_digit(viscosity.nu_from_mdot(mdot, sigma), printed, digits)


@pytest.mark.parametrize("cs,h,printed,digits", [
    (0.6, 0.2, 3.7e22, 2),       # section 2.6: H = c_s/Omega ~ 0.2 pc (the numbers take c_s = 0.6 km/s)
    (0.6, 2.0, 3.7e23, 2),       # ... and the measured thickness ~2 pc
    (0.6, 80, 1.5e25, 2),        # Table 3.2, method 1 (c_s = 0.6 km/s, Table 3.1): SBLT, SBHT, FBLT, FBHT
    (0.6, 100, 2e25, 1),
    (0.6, 20, 4e24, 1),
    (0.6, 30, 6e24, 1),
])
def test_thesis_method_1_values(cs, h, printed, digits):
    assert within_last_digit(viscosity.nu_cm2_s(1.0, cs, h), printed, digits)


def test_snapshots_without_gas_at_the_radius_are_skipped(tmp_path, capsys):
    """A snapshot in the window with no gas in the annulus (its gas moved 12 pc outwards) would
    give NaN c_s, Omega and H: it is left out of their averages and counted; Sigma = 0 there
    is a measurement and stays in its average; Mdot (M(<20 pc)) is unchanged."""
    files = series(tmp_path, times=(0, 2, 3)) + series(tmp_path, times=(1,), annulus_r=R + 4 * DR)
    out = run(files, str(tmp_path / "s"))
    row = out["table"][0]
    assert row["snapshots_in_window"] == 4 and row["snapshots_without_gas"] == 1
    want = expected()
    want["sigma_msun_pc2"] *= 3 / 4
    want["nu_mdot_cm2_s"] /= 3 / 4
    check(row, want)
    assert "1 of 4 snapshot(s) in the window have no gas in the annulus" in capsys.readouterr().err
    # The same snapshot outside the window changes nothing.
    row = run(files, str(tmp_path / "w"), "--window", "1.5", "3.5")["table"][0]
    assert row["snapshots_without_gas"] == 0 and np.isfinite(row["c_s_km_s"])


def test_no_snapshot_with_gas_at_the_radius_is_an_error(tmp_path):
    files = series(tmp_path, times=(0, 1), annulus_r=R + 4 * DR)
    with pytest.raises(common.AnalysisError, match=r"R = 30 pc: none of the 2 snapshot\(s\) in the window has gas"):
        run(files, str(tmp_path / "n"))


def test_nu_min_and_eq_3_3_against_the_thesis_numbers():
    """nu_min = R^2/t_H at R = 200 pc, t_H = 14 Gyr is '8e23 cm^2/s' (thesis §2.7: 8.6e23
    unrounded) and eq. 3.3 with c = 8 km/s, a = 10 pc, f = 0.1 is '8e25 cm^2/s' (8.2e25): the
    thesis gives one digit, so 10%; a unit slip (Myr, kpc) or a lost 1/3 is a factor >= 3."""
    assert viscosity.nu_min_cm2_s(200.0) == pytest.approx(8e23, rel=0.1)
    assert viscosity.nu_lynden_bell_pringle_cm2_s(8.0, 10.0, 0.1) == pytest.approx(8e25, rel=0.1)
    # and to round-off against the closed forms with the constants of src/core/units.hpp
    assert viscosity.nu_min_cm2_s(200.0) == pytest.approx((200 * 3.0856775814913673e18) ** 2 / (14e9 * 3.15576e7),
                                                          rel=1e-12)


def test_nu_min_in_the_table(tmp_path):
    """The command's table carries nu_min at its radius and each nu over it."""
    out = run(series(tmp_path), str(tmp_path / "numin"), "--t-hubble", "7")
    row = out["table"][0]
    nu_min = (R * common.PARSEC_CM) ** 2 / (7e9 * common.YEAR_S)
    assert row["nu_min_cm2_s"] == pytest.approx(nu_min, rel=1e-12)
    assert row["nu_mdot_over_nu_min"] == pytest.approx(expected()["nu_mdot_cm2_s"] / nu_min, rel=1e-6)
    assert out["nu_lbp_cm2_s"] == pytest.approx(8e5 * 10 * common.PARSEC_CM / 0.3, rel=1e-12)
