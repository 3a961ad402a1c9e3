"""analysis.ring on a uniform annulus R1 <= r <= R2 (known edges, mass, thickness) with a dense
central blob that --range keeps out."""
import json

import numpy as np
import pytest

from analysis import common, ring
from helpers import write_gas

N, MP, R1, Z = 36_000, 10.0, 100.0, 2.0
BIN = 2.0     # pc: the threshold edges are located to within a bin width


def annulus(r2, n=N):
    k = np.arange(n)
    r = np.sqrt(R1 ** 2 + (k + 0.5) / n * (r2 ** 2 - R1 ** 2))
    phi = 2.399963229728653 * k
    z = np.where(k % 2 == 0, Z, -Z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def snapshot_with_blob(path, r2, time=0.0):
    k = np.arange(500)
    blob = np.column_stack([3.0 * np.cos(k), 3.0 * np.sin(k), np.zeros(500)])   # r = 3 pc, 5000 Msun
    return write_gas(path, np.concatenate([annulus(r2), blob]), MP, time=time)


def rows(stem):
    return json.load(open(stem + ".json"))["rows"]


def interior_sigma(stem):
    """Mean Sigma along +x over the bins inside the ring [102, 148] pc."""
    a = np.loadtxt(stem + "_profile.csv", delimiter=",", skiprows=2)
    k = (a[:, 0] >= R1 + BIN) & (a[:, 1] <= 150.0 - BIN)
    return a[k, 2].mean()


SIGMA0 = N * MP / (np.pi * (150.0 ** 2 - R1 ** 2))


def test_threshold_edges_mass_and_thickness(tmp_path):
    f = snapshot_with_blob(tmp_path / "ring", 150.0)
    stem = str(tmp_path / "r")
    assert ring.main([f, "--range", "20", "300", "--bin-width", str(BIN), "--output", stem]) == 0
    r = rows(stem)[0]
    assert r["r_min_pc"] == pytest.approx(R1, abs=BIN)
    assert r["r_max_pc"] == pytest.approx(150.0, abs=BIN)
    # an edge off by at most a bin moves at most 2 pi R Sigma0 BIN of mass
    assert r["ring_mass_msun"] == pytest.approx(N * MP, abs=2 * np.pi * (R1 + 150.0) * SIGMA0 * BIN)
    # the wedge's area normalisation: ~1000 quasi-uniform particles, 1e-4 measured
    assert interior_sigma(stem) == pytest.approx(SIGMA0, rel=5e-3)
    assert r["H_rms_pc"] == pytest.approx(Z) and r["H_half_pc"] == pytest.approx(Z)
    # without --range the blob (Sigma ~ 1e3 x the ring's) is the peak, and the "ring" is it
    assert ring.main([f, "--bin-width", str(BIN), "--output", stem]) == 0
    assert rows(stem)[0]["r_max_pc"] < 10


def test_mass_between_and_strip(tmp_path):
    f = snapshot_with_blob(tmp_path / "ring", 150.0)
    stem = str(tmp_path / "s")
    assert ring.main([f, "--strip", "6", "--range", "20", "300", "--bin-width", str(BIN),
                      "--mass-between", "99", "151", "--output", stem]) == 0
    r = rows(stem)[0]
    assert r["ring_mass_msun"] == pytest.approx(N * MP, rel=1e-12)
    assert r["r_min_pc"] == pytest.approx(R1, abs=BIN) and r["r_max_pc"] == pytest.approx(150.0, abs=BIN)
    assert interior_sigma(stem) == pytest.approx(SIGMA0, rel=5e-3)   # the strip's W dr area


def test_quantile_edges(tmp_path):
    """In a wedge the mass below r grows as r^2 - R1^2: r_q = sqrt(R1^2 + q (R2^2 - R1^2))."""
    f = snapshot_with_blob(tmp_path / "ring", 150.0)
    stem = str(tmp_path / "q")
    assert ring.main([f, "--range", "20", "300", "--edges", "quantile", "--quantiles", "0.1", "0.9",
                      "--wedge", "20", "--output", stem]) == 0
    r = rows(stem)[0]
    want = lambda q: np.sqrt(R1 ** 2 + q * (150.0 ** 2 - R1 ** 2))
    # ~2000 quasi-uniform particles in the wedge: quantiles good to ~0.1 pc (0.03 measured)
    assert r["r_min_pc"] == pytest.approx(want(0.1), abs=0.1)
    assert r["r_max_pc"] == pytest.approx(want(0.9), abs=0.1)


def test_spreading_ring_over_time(tmp_path):
    files = [snapshot_with_blob(tmp_path / "b", 170.0, time=2.0), snapshot_with_blob(tmp_path / "a", 150.0, time=1.0)]
    stem = str(tmp_path / "t")
    assert ring.main(files + ["--range", "20", "300", "--bin-width", str(BIN), "--output", stem]) == 0
    a, b = rows(stem)
    assert a["time_myr"] < b["time_myr"]
    assert a["r_max_pc"] == pytest.approx(150.0, abs=BIN) and b["r_max_pc"] == pytest.approx(170.0, abs=BIN)
    t = np.loadtxt(stem + ".csv", delimiter=",", skiprows=3)
    assert t.shape == (2, 11) and t[0, 0] == pytest.approx(1.0 * common.PARSEC_CM / 1e5 / common.MYR_S)


def test_bad_options(tmp_path):
    f = snapshot_with_blob(tmp_path / "ring", 150.0)
    with pytest.raises(common.AnalysisError, match="no gas along"):
        ring.main([f, "--range", "400", "500", "--output", str(tmp_path / "x")])
    with pytest.raises(common.AnalysisError, match="--fraction"):
        ring.main([f, "--fraction", "1.5"])


def test_eight_runs_in_one_figure(tmp_path):
    """--runs (Fig. 3.3): eight run directories of Table 3.1's names, each two snapshots of an
    annulus 100 pc..R2 with its own R2; every run's edges come back (to a bin, as above), and the
    style follows the snapshot (/Parameters/OmegaBar 63: fast; DRIVING=1: turbulence) where it
    says, else the name."""
    names = ["SBLSP", "SBHSP", "SBLT", "SBHT", "FBLSP", "FBHSP", "FBLT", "FBHT"]
    dirs = []
    for k, name in enumerate(names):
        d = tmp_path / name
        d.mkdir()
        fast, turb = name.startswith("FB"), name.endswith("T")
        code = {"BuildFlags": "SETUP=ring DRIVING=%d" % turb} if k % 2 == 0 else None   # odd: by name
        parameters = {"OmegaBar": 63.0 if fast else 40.0} if k % 2 == 0 else None
        for t in (0.0, 1.0):
            write_gas(d / ("snapshot_%03d" % t), annulus(120.0 + 10 * k, n=6000), MP, time=t, code=code,
                      parameters=parameters)
        dirs.append(str(d))
    stem = str(tmp_path / "fig3_3")
    assert ring.main(["--runs", *dirs, "--range", "50", "300", "--bin-width", str(BIN), "--output", stem]) == 0
    runs = json.load(open(stem + ".json"))["runs"]
    assert [r["run"] for r in runs] == names
    for k, run in enumerate(runs):
        assert run["fast_bar"] == names[k].startswith("FB") and run["turbulence"] == names[k].endswith("T")
        assert len(run["rows"]) == 2
        for r in run["rows"]:
            assert r["r_min_pc"] == pytest.approx(R1, abs=BIN)
            assert r["r_max_pc"] == pytest.approx(120.0 + 10 * k, abs=BIN)
    assert len(np.loadtxt(stem + "_runs.csv", delimiter=",", skiprows=2)) == 16


def test_labels_name_the_runs(tmp_path):
    """--labels: runs whose snapshots sit in directories of one name (Gadget's OutputDir output)
    are told apart by the labels, which also give the style where the snapshots do not."""
    dirs = []
    for run in ("SBLT", "FBLSP"):
        d = tmp_path / run / "output"
        d.mkdir(parents=True)
        write_gas(d / "snapshot_000", annulus(200.0, n=6000), MP, time=0.0)
        dirs.append(str(d))
    stem = str(tmp_path / "fig")
    assert ring.main(["--runs", *dirs, "--labels", "SBLT", "FBLSP", "--range", "50", "300", "--output", stem]) == 0
    runs = json.load(open(stem + ".json"))["runs"]
    assert [(r["run"], r["fast_bar"], r["turbulence"]) for r in runs] == [("SBLT", False, True), ("FBLSP", True, False)]
    with pytest.raises(common.AnalysisError, match="--labels: 1 names for 2"):
        ring.main(["--runs", *dirs, "--labels", "SBLT", "--output", stem])
