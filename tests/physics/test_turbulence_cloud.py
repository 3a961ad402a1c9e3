"""The driven cloud, small version (the full one: bench/turbulence/driven_cloud.py, whose
code this runs): a uniform isothermal self-gravitating cloud (G = M = R = 1, c_s^2 = 0.04,
500 particles) collapses without driving, and is held near its initial density with driving
at F = sqrt(G rho), dE_in = 0.01 every 0.01 (SETUP=driven_cloud). Measured to 0.9 t_ff: the
half-mass density rises 11.5x without driving and stays within 1.00-1.27x with it."""
import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("driven_cloud", ROOT / "bench/turbulence/driven_cloud.py")
cloud = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cloud)


def test_driving_holds_a_collapsing_cloud(tmp_path):
    cloud.make_ics(tmp_path, 500, 4)
    t_max = 1.0  # 0.9 t_ff: the collapse's steps are still long
    collapse, none = cloud.run(tmp_path, "collapse", t_max, 2e-3, False, 300)
    driven, injections = cloud.run(tmp_path, "driven", t_max, 0.01, True, 300)
    assert none == 0 and injections == 100
    assert collapse[-1, 0] == driven[-1, 0] == t_max
    # Without driving: the half-mass density grows more than 5x by 0.9 t_ff (a uniform
    # pressureless sphere's diverges at t_ff; the thermal support slows it).
    assert collapse[-1, 2] / collapse[0, 2] > 5
    # With driving: within a factor 1.5 of the start at every snapshot.
    ratio = driven[:, 2] / driven[0, 2]
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio
