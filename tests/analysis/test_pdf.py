"""analysis.pdf: a particle set whose mass-weighted ln n is Gaussian (mu, sigma): the fit of
eq. 2.17 and the median recover them; n_mean, n_rms and the series table."""
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import common, pdf
from helpers import ROOT_DIR, write_gas

MU_TRUE, SIGMA_TRUE, MMW = 1.3, 0.8, 2.0
N = 200_000


def code_density(n_cm3):
    """rho in Msun/pc^3 of number density n (cm^-3) with mu = 2."""
    return n_cm3 * MMW * common.PROTON_MASS_G * common.PARSEC_CM ** 3 / common.SOLAR_MASS_G


@pytest.fixture(scope="module")
def lognormal(tmp_path_factory):
    d = tmp_path_factory.mktemp("pdf")
    rng = np.random.default_rng(7)
    files = []
    for k, (mu, t) in enumerate(((MU_TRUE, 0.0), (MU_TRUE + 0.5, 1.0))):
        n = np.exp(rng.normal(mu, SIGMA_TRUE, N))      # equal masses: mass-weighted = by number
        pos = rng.uniform(-1, 1, (N, 3))
        files.append(write_gas(d / ("snap_%03d" % k), pos, 1.0, rho=code_density(n), h=0.1, time=t, mu=MMW))
    return d, files


def test_fit_recovers_mu_sigma(lognormal):
    d, files = lognormal
    stem = str(d / "one")
    assert pdf.main([files[0], "--n0", "1", "--output", stem]) == 0
    row = json.load(open(stem + ".json"))["rows"][0]
    print("mu %.4f sigma %.4f median %.4f" % (row["fit_mu"], row["fit_sigma"], row["n_median_cm3"]))
    assert row["fit_converged"]
    assert row["fit_mu"] == pytest.approx(MU_TRUE, abs=0.01)
    assert row["fit_sigma"] == pytest.approx(SIGMA_TRUE, rel=0.01)
    assert row["sigma_eq217"] == pytest.approx(np.sqrt(2) * SIGMA_TRUE, rel=0.01)
    assert row["n_median_cm3"] == pytest.approx(np.exp(MU_TRUE), rel=0.01)
    # lognormal moments: <n>_M = e^(mu + s^2/2), <n^2>_M = e^(2mu + 2 s^2)
    assert row["n_mean_cm3"] == pytest.approx(np.exp(MU_TRUE + SIGMA_TRUE ** 2 / 2), rel=0.01)
    assert row["n_rms_cm3"] == pytest.approx(np.exp(MU_TRUE + SIGMA_TRUE ** 2), rel=0.03)
    table = np.loadtxt(stem + "_pdf.csv", delimiter=",", skiprows=2)
    assert np.nansum(table[:, 1]) == pytest.approx(1.0)


def test_default_n0_is_volume_weighted_mean(lognormal):
    """With n0 = M / sum(m/rho), a lognormal's mass-weighted mean of x is +sigma^2/2."""
    d, files = lognormal
    stem = str(d / "vw")
    assert pdf.main([files[0], "--output", stem]) == 0
    row = json.load(open(stem + ".json"))["rows"][0]
    assert row["n0_cm3"] == pytest.approx(np.exp(MU_TRUE - SIGMA_TRUE ** 2 / 2), rel=0.01)
    assert row["fit_mu"] == pytest.approx(SIGMA_TRUE ** 2 / 2, abs=0.015)


def test_series_table(lognormal):
    d, files = lognormal
    stem = str(d / "series")
    assert pdf.main(files + ["--n0", "1", "--output", stem]) == 0
    t = np.loadtxt(stem + ".csv", delimiter=",", skiprows=3)
    assert t.shape[0] == 2
    assert t[:, 0] == pytest.approx([0.0, 1.0 * 3.0856775814913673e13 / 3.15576e13], rel=1e-6)  # pc/(km/s) in Myr
    assert t[1, 6] - t[0, 6] == pytest.approx(0.5, abs=0.02)
    s = json.load(open(stem + ".json"))["series"]
    assert s["snapshots_in_window"] == 2


def test_errors(tmp_path):
    run = lambda *a: subprocess.run([sys.executable, "-m", "analysis.pdf", *a], cwd=ROOT_DIR,
                                    capture_output=True, text=True, timeout=60)
    r = run("--help")
    assert r.returncode == 0 and "--n0" in r.stdout and "--window" in r.stdout
    nodens = write_gas(tmp_path / "nodens", np.zeros((3, 3)), 1.0)
    r = run(nodens, "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "Density" in r.stderr and "Traceback" not in r.stderr
    r = run(str(tmp_path / "missing"))
    assert r.returncode == 2 and "no such file" in r.stderr
