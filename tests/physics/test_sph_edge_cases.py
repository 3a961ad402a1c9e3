"""Fewer gas particles than DesNumNgb, and all gas at one point,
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
def test_fewer_gas_particles_than_des_num_ngb_are_refused(tmp_path, ranks):
    # Three particles far apart: no kernel can hold DesNumNgb = 64 neighbours, every h would
    # stop at its cap (twice the gas's bounding-box diagonal) and the densities resolve nothing.
    # Refused at start-up, naming the key's line, the value and the gas count, before OutputDir
    # is made (tests/cli/test_input_fuzz.py refuses DesNumNgb = N_gas + 1 the same way).
    pos = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [0.0, 7.0, 3.0]])
    gas_ics(tmp_path, pos)
    param = params(tmp_path, DesNumNgb=64)
    proc = run_gcturb(param, ranks=ranks, setup="hydro", check=False)
    assert proc.returncode != 0
    line = next(i for i, l in enumerate(param.read_text().splitlines(), 1) if l.split()[:1] == ["DesNumNgb"])
    assert f"{param}:{line}: DesNumNgb 64 is larger than the 3 gas particles of " in proc.stderr, proc.stderr[-2000:]
    assert "ics.hdf5" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_periodic_box_with_self_gravity_needs_the_pm_mesh(tmp_path):
    gas_ics(tmp_path, np.random.default_rng(1).random((50, 3)))
    proc = run_gcturb(params(tmp_path, PeriodicBoundariesOn=1, BoxSize=1.0), setup="generic", check=False)
    assert proc.returncode != 0
    assert "PeriodicBoundariesOn" in proc.stdout + proc.stderr
    assert "self-gravity" in proc.stdout + proc.stderr
    assert "PMGRID" in proc.stdout + proc.stderr
