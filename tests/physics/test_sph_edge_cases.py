"""A gas particle with no neighbours in reach, and all gas at one point,
give a clear error or a handled case through the program, never NaN (SETUP=hydro)."""
import numpy as np
import pytest

from analysis import snapshot
from support import run_gcturb, write_parameters


def gas_ics(d, pos, u=1.0, mass=1.0):
    n = len(pos)
    parts = {0: dict(Coordinates=pos, Velocities=np.zeros_like(pos), Masses=np.full(n, mass),
                     ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.full(n, u))}
    snapshot.write_snapshot(str(d / "ics"), parts, fmt=3, double_precision=True)


def params(d, **extra):
    values = {"InitCondFile": "ics.hdf5", "TimeMax": 0.05, "TimeBetSnapshot": 0.05, "TimeOfFirstSnapshot": 0.05,
              "MaxSizeTimestep": 0.01, "MinSizeTimestep": 0.01, "SofteningGas": 0.01}
    values.update(extra)
    return write_parameters(d / "run.param", values)


def final_gas(d):
    _, parts = snapshot.read_snapshot(str(sorted((d / "out").glob("snapshot_*.hdf5"))[-1]))
    return parts[0]


@pytest.mark.parametrize("ranks", (1, 2))
def test_all_gas_at_one_point_is_an_error_naming_it(tmp_path, ranks):
    gas_ics(tmp_path, np.zeros((100, 3)))
    proc = run_gcturb(params(tmp_path), ranks=ranks, setup="hydro", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "shares its position with 99 other gas particles" in text, text[-2000:]
    assert "MinGasHsmlFractional" in text


def test_all_gas_at_one_point_with_a_floor_on_h_runs(tmp_path):
    # MinGasHsmlFractional x 2.8 x SofteningGas = 0.028: h sits on the floor, rho is the sum
    # of the coincident masses at r = 0, and no pair at r = 0 exerts a force.
    gas_ics(tmp_path, np.zeros((100, 3)))
    run_gcturb(params(tmp_path, MinGasHsmlFractional=1.0), setup="hydro")
    gas = final_gas(tmp_path)
    assert np.allclose(gas["SmoothingLength"], 0.028)
    w0 = 8 / np.pi / 0.028 ** 3  # cubic spline W(0, h) (Gadget-2 normalisation, support h)
    assert np.allclose(gas["Density"], 100 * w0, rtol=1e-12)
    assert np.all(gas["Velocities"] == 0) and np.all(np.isfinite(gas["InternalEnergy"]))


@pytest.mark.parametrize("ranks", (1, 2))
def test_particles_with_no_neighbours_in_reach_are_handled(tmp_path, ranks):
    # Three particles far apart: fewer than DesNumNgb - 2 neighbours at any h. Each keeps the
    # largest useful h (twice the gas's bounding-box diagonal) and a finite density; the log says so.
    pos = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 7.0, 3.0]])
    gas_ics(tmp_path, pos)
    proc = run_gcturb(params(tmp_path), ranks=ranks, setup="hydro")
    assert "isolated" in proc.stdout
    gas = final_gas(tmp_path)
    for block in ("Density", "SmoothingLength", "InternalEnergy", "Velocities", "Coordinates"):
        assert np.all(np.isfinite(gas[block])), block
    x = gas["Coordinates"]  # (they repel each other a little: the extent at the last step)
    assert np.allclose(gas["SmoothingLength"], 2 * np.linalg.norm(x.max(axis=0) - x.min(axis=0)), rtol=1e-12)
    assert np.all(gas["Density"] > 0)


def test_periodic_box_with_self_gravity_needs_the_pm_mesh(tmp_path):
    gas_ics(tmp_path, np.random.default_rng(1).random((50, 3)))
    proc = run_gcturb(params(tmp_path, PeriodicBoundariesOn=1, BoxSize=1.0), setup="generic", check=False)
    assert proc.returncode != 0
    assert "PeriodicBoundariesOn" in proc.stdout + proc.stderr
    assert "self-gravity" in proc.stdout + proc.stderr
    assert "PMGRID" in proc.stdout + proc.stderr
