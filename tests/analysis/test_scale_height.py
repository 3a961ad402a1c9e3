"""analysis.scale_height (thesis Fig. 2.10): a disk in solid-body rotation at Omega with
c_s^2 in U and a two-level vertical layer (half the mass at |z| = 1 pc, half at 3 pc; 400
particles in each of the nine bins, a whole number of the four-particle pattern) has
H = c_s/Omega in every bin, RMS height sqrt(5) pc and half-mass height 2 pc exactly; the same
disk's velocities in a frame rotating at Omega (FRAME=rotating) give the same Omega, and a flat
rotation curve v_c gives Omega = v_c/R. Round-off tolerances (1e-9): any slip (frame not
added, R in place of R^2, kpc/pc) is a factor, not a digit."""
import json

import numpy as np
import pytest

from analysis import scale_height
from helpers import write_gas

N, OMEGA, CS = 3600, 0.1, 0.64    # km/s/pc (100 km/s/kpc), km/s


def disk(frame_omega=0.0):
    k = np.arange(N)
    r = 10.0 + 90.0 * (k + 0.5) / N
    phi = 2.399963229728653 * k
    z = np.where(k % 2 == 0, 1.0, 3.0) * np.where(k % 4 < 2, 1.0, -1.0)
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    v = (OMEGA - frame_omega) * r
    vel = np.column_stack([-v * np.sin(phi), v * np.cos(phi), 0 * r])
    return pos, vel


def run(f, stem, *extra):
    assert scale_height.main([f, "--rmin", "10", "--rmax", "100", "--bins", "9", "--output", stem, *extra]) == 0
    return json.load(open(stem + ".json"))["rows"]


def test_solid_body_disk(tmp_path):
    pos, vel = disk()
    rows = run(write_gas(tmp_path / "d", pos, 1.0, vel=vel, u=CS ** 2), str(tmp_path / "sh"))
    for r in rows:
        assert r["omega_km_s_kpc"] == pytest.approx(1e3 * OMEGA, rel=1e-9)
        assert r["H_pc"] == pytest.approx(CS / OMEGA, rel=1e-9)
        assert r["z_rms_pc"] == pytest.approx(np.sqrt(5.0), rel=1e-9)
        assert r["z_half_pc"] == pytest.approx(2.0, rel=1e-9)


def test_rotating_frame_and_rotation_curve(tmp_path):
    pos, vel = disk(frame_omega=0.06)
    f = write_gas(tmp_path / "rot", pos, 1.0, vel=vel, u=CS ** 2, code={"BuildFlags": "FRAME=rotating"},
                  parameters={"OmegaBar": 60.0})
    for r in run(f, str(tmp_path / "rot")):
        assert r["omega_km_s_kpc"] == pytest.approx(1e3 * OMEGA, rel=1e-9)
    curve = tmp_path / "vc.csv"
    curve.write_text("# R_pc, v_c_km_s\n1,150\n500,150\n")
    for r in run(f, str(tmp_path / "vc"), "--rotation-curve", str(curve)):
        assert r["H_pc"] == pytest.approx(CS / (150.0 / r["R_pc"]), rel=1e-9)
