"""analysis.angular_momentum: a uniform disk (radius A) on circular orbits at constant speed V
has j_z = r V: mean 2 A V / 3 and mass fraction M(<j) = (j / (A V))^2."""
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import angular_momentum
from helpers import PC_MSUN_KMS, ROOT_DIR, write_gas

A, V, N = 100.0, 200.0, 100_000   # pc, km/s


def disk(sense=1.0, scale_v=1.0):
    k = np.arange(N)
    r = A * np.sqrt((k + 0.5) / N)               # exact quantiles of a uniform disk
    phi = 2.399963229728653 * k                    # golden angle: even in azimuth
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.zeros(N)])
    vel = sense * scale_v * V * np.column_stack([-np.sin(phi), np.cos(phi), np.zeros(N)])
    return pos, vel


UNIT_ARGS = ["--unit-length-cm", str(PC_MSUN_KMS["UnitLength_in_cm"]), "--unit-mass-g",
             str(PC_MSUN_KMS["UnitMass_in_g"]), "--unit-velocity-cm-per-s", "1e5"]


def test_uniform_disk(tmp_path):
    pos, vel = disk()
    f1 = write_gas(tmp_path / "d0", pos, 1.0, vel=vel, fmt=1, time=0.0)      # format 1: units from the options
    pos2, vel2 = disk(scale_v=0.5)
    f2 = write_gas(tmp_path / "d1", pos2, 1.0, vel=vel2, fmt=3, time=2.0)    # HDF5: units from /Units
    stem = str(tmp_path / "am")
    assert angular_momentum.main([f1, f2, "--output", stem] + UNIT_ARGS) == 0
    rows = json.load(open(stem + ".json"))["rows"]
    assert rows[0]["j_mean_z_km_s_pc"] == pytest.approx(2 * A * V / 3, rel=1e-4)
    assert rows[0]["j_mean_km_s_pc"] == pytest.approx(2 * A * V / 3, rel=1e-4)
    assert rows[0]["l_sum_km_s_pc"] == pytest.approx(N * 2 * A * V / 3, rel=1e-4)
    assert rows[1]["j_mean_z_km_s_pc"] == pytest.approx(A * V / 3, rel=1e-4)
    dist = np.loadtxt(stem + "_dist.csv", delimiter=",", skiprows=2)
    lower, frac = dist[:, 0], dist[:, 1]
    assert np.all(np.diff(lower) == pytest.approx(20.0))
    want = (np.clip(lower + 20, 0, A * V) / (A * V)) ** 2 - (np.clip(lower, 0, A * V) / (A * V)) ** 2
    assert np.abs(frac - want).max() < 2.0 / N
    assert frac.sum() == pytest.approx(1.0)


def test_counter_rotating_particles_cancel(tmp_path):
    pos, vel = disk()
    vel[1::2] *= -1                  # every other particle counter-rotates
    f = write_gas(tmp_path / "c", pos, 1.0, vel=vel)
    stem = str(tmp_path / "c")
    assert angular_momentum.main([f, "--output", stem, "--component", "magnitude"]) == 0
    row = json.load(open(stem + ".json"))["rows"][0]
    assert abs(row["j_mean_z_km_s_pc"]) < 0.02 * A * V
    assert np.loadtxt(stem + "_dist.csv", delimiter=",", skiprows=2)[:, 0].min() >= 0


def test_help_and_errors(tmp_path):
    run = lambda *a: subprocess.run([sys.executable, "-m", "analysis.angular_momentum", *a], cwd=ROOT_DIR,
                                    capture_output=True, text=True, timeout=60)
    r = run("--help")
    assert r.returncode == 0 and "--bin-width" in r.stdout
    r = run(str(tmp_path / "missing"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "garbage"
    bad.write_bytes(b"not a snapshot at all")
    r = run(str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_rotating_frame_velocities_are_made_inertial(tmp_path):
    # A disk at rest in a frame rotating at Omega = V/A (FRAME=rotating, /Parameters/OmegaBar):
    # inertially it rotates rigidly, j_z = Omega r^2, mean Omega A^2 / 2.
    pos, _ = disk()
    omega_km_s_kpc = 1000.0 * V / A
    f = write_gas(tmp_path / "rot", pos, 1.0, vel=np.zeros((N, 3)), code={"BuildFlags": "SETUP=x FRAME=rotating"},
                  parameters={"OmegaBar": omega_km_s_kpc})
    stem = str(tmp_path / "am")
    assert angular_momentum.main([f, "--output", stem]) == 0
    assert json.load(open(stem + ".json"))["rows"][0]["j_mean_z_km_s_pc"] == pytest.approx(V * A / 2, rel=1e-4)
    assert angular_momentum.main([f, "--output", stem, "--frame-omega", "0"]) == 0
    assert json.load(open(stem + ".json"))["rows"][0]["j_mean_z_km_s_pc"] == pytest.approx(0.0, abs=1e-9)


def test_both_frames(tmp_path):
    """--frame rotating: j_z(rotating) = j_z(inertial) - Omega R^2 for the frame rotating at
    Omega. A disk at rest in a FRAME=rotating snapshot (Omega = V/A) has mean j_z 0 in that frame
    and Omega A^2/2 = V A/2 inertially; an inertial snapshot of the uniform disk (mean 2 A V/3)
    with /Parameters/OmegaBar = Omega has 2 A V/3 - V A/2 = A V/6 in the bar's frame. 1e-4: the
    disk's quantiles are exact to 1/N = 1e-5."""
    pos, vel = disk()
    omega_km_s_kpc = 1000.0 * V / A
    rot = write_gas(tmp_path / "rot", pos, 1.0, vel=np.zeros((N, 3)), code={"BuildFlags": "FRAME=rotating"},
                    parameters={"OmegaBar": omega_km_s_kpc})
    inertial = write_gas(tmp_path / "in", pos, 1.0, vel=vel, parameters={"OmegaBar": omega_km_s_kpc})
    stem = str(tmp_path / "am")
    assert angular_momentum.main([rot, inertial, "--output", stem, "--frame", "rotating"]) == 0
    r0, r1 = json.load(open(stem + ".json"))["rows"]
    assert r0["j_mean_z_km_s_pc"] == pytest.approx(0.0, abs=1e-6 * A * V)
    assert r0["j_mean_z_inertial_km_s_pc"] == pytest.approx(V * A / 2, rel=1e-4)
    assert r1["j_mean_z_km_s_pc"] == pytest.approx(A * V / 6, rel=1e-4)
    assert r1["j_mean_z_inertial_km_s_pc"] == pytest.approx(2 * A * V / 3, rel=1e-4)
    assert r1["j_mean_z_rotating_km_s_pc"] == r1["j_mean_z_km_s_pc"]
