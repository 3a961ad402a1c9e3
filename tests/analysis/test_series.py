"""analysis.series: a one-snapshot command over a synthetic sequence written out of time
order; the table has one row per snapshot in time order with that snapshot's known values."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from analysis import common, series
from helpers import ROOT_DIR, write_gas

N, MP, R1 = 9000, 1.0, 100.0
MYR_PER_CODE_TIME = common.PARSEC_CM / 1e5 / common.MYR_S
# (time in code units, outer ring radius in pc, rotation speed in km/s) in the order written
SNAPSHOTS = [(2.0, 170.0, 30.0), (0.0, 150.0, 10.0), (1.0, 160.0, 20.0)]


def ring(r2, v):
    k = np.arange(N)
    r = np.sqrt(R1 ** 2 + (k + 0.5) / N * (r2 ** 2 - R1 ** 2))
    phi = 2.399963229728653 * k
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros(N)])
    vel = np.column_stack([-v * np.sin(phi), v * np.cos(phi), np.zeros(N)])
    return pos, vel, r


def sequence(tmp_path):
    files, want = [], []
    for t, r2, v in SNAPSHOTS:
        pos, vel, r = ring(r2, v)
        files.append(write_gas(tmp_path / ("snap_%g" % r2), pos, MP, vel=vel, time=t))
        want.append((t * MYR_PER_CODE_TIME, r2, float(np.mean(r * v))))
    return files, sorted(want)


def table(stem):
    with open(stem + ".csv") as f:
        f.readline(), f.readline()
        names = f.readline().strip().split(",")
    return names, np.loadtxt(stem + ".csv", delimiter=",", skiprows=3, ndmin=2)


def test_ring_over_time(tmp_path):
    files, want = sequence(tmp_path)
    stem = str(tmp_path / "rs")
    assert series.main(["--output", stem, "ring", *files, "--wedge", "20", "--range", "20", "300",
                        "--bin-width", "2"]) == 0
    names, t = table(stem)
    assert names[0] == "time_myr" and "r_max_pc" in names and "ring_mass_msun" in names
    assert t[:, 0] == pytest.approx([w[0] for w in want], rel=1e-7)   # the CSV keeps 8 digits
    assert t[:, names.index("r_max_pc")] == pytest.approx([w[1] for w in want], abs=2.0)   # a bin width
    assert t[:, names.index("ring_mass_msun")] == pytest.approx([N * MP] * 3, rel=0.05)
    runs = sorted(os.listdir(stem + "_runs"))
    assert [r for r in runs if r.endswith(".json")] == ["000_snap_150.json", "001_snap_160.json", "002_snap_170.json"]
    out = json.load(open(stem + ".json"))
    assert "r_max_pc" in out["plotted"] and os.path.exists(stem + ".png")


def test_angular_momentum_discarding_runs(tmp_path):
    files, want = sequence(tmp_path)
    stem = str(tmp_path / "am")
    assert series.main(["-o", stem, "--discard-runs", "--columns", "j_mean_z_km_s_pc", "angular_momentum",
                        *files]) == 0
    names, t = table(stem)
    assert t[:, names.index("j_mean_z_km_s_pc")] == pytest.approx([w[2] for w in want], rel=1e-7)
    assert t[:, names.index("particles")] == pytest.approx([N] * 3)
    assert not os.path.exists(stem + "_runs")


def test_flatten_rules():
    data = {"rows": [{"a": 1, "units": {"x": 2}, "_hidden": 3}], "fits": [{"m": 1.5}, {"m": 2.5}],
            "centres": [1.0, 2.0], "name": "s", "ok": True, "nested": {"b": [4.0]}}
    assert series.scalars(data) == {"a": 1.0, "fits.0.m": 1.5, "fits.1.m": 2.5, "ok": 1.0, "nested.b": 4.0}


def test_errors(tmp_path):
    files, _ = sequence(tmp_path)
    with pytest.raises(common.AnalysisError, match="before the command"):
        series.main(["ring", *files, "--output", "x"])
    with pytest.raises(common.AnalysisError, match="--columns"):
        series.main(["-o", str(tmp_path / "c"), "--discard-runs", "--columns", "nope", "angular_momentum", files[0]])
    run = lambda *a: subprocess.run([sys.executable, "-m", "analysis.series", *a], cwd=ROOT_DIR,
                                    capture_output=True, text=True, timeout=60)
    r = run("angular_momentum", str(tmp_path / "missing.hdf5"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    r = run("angular_momentum", files[0], "--no-such-option")
    assert r.returncode == 2 and "unrecognized" in r.stderr


def test_format1_times_from_the_command_unit_options(tmp_path):
    """Format-1 files carry no units: the --unit-* options given to the command set the time."""
    files = []
    for t in (3.0, 1.0):
        pos, vel, _ = ring(150.0, 10.0)
        files.append(write_gas(tmp_path / ("f%g" % t), pos[:100], MP, vel=vel[:100], time=t, fmt=1))
    stem = str(tmp_path / "f1")
    # code time = length / velocity = 2e5 cm / (1e5 cm per Myr) = 2 Myr
    assert series.main(["-o", stem, "--discard-runs", "angular_momentum", *files, "--unit-length-cm", "2e5",
                        "--unit-velocity-cm-per-s", str(1e5 / common.MYR_S), "--unit-mass-g", "1"]) == 0
    names, t = table(stem)
    assert t[:, 0] == pytest.approx([2.0, 6.0], rel=1e-7)
