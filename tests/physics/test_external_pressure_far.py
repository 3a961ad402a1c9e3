"""A gas particle far outside the gas, with the external pressure (docs/physics.md, "External
pressure"): the cmz setup (Zhao bar, rotating frame, self-gravity, isothermal 100 K gas,
P_ext = 1e-10 erg/cm^3, driving), 5 clouds of 300 particles (the regression case's clouds) plus
one particle at 1e5 pc and one at 1e7 pc, both at rest in the inertial frame; 20 steps of 1000 yr.

An isolated particle has a huge h and rho ~ M_gas / h^3: the thesis's P_ext term f P_ext /
rho^2 sum_j m_j grad W then pushes it with ~P_ext h^2 / M_gas (measured with
ExternalPressureDensityFloor 0: 2.9e6 and 8.5e8 km/s after 20 steps, and the clouds, the
reaction, at 5.9e5 km/s). With the floor rho >= 0.01 rho_ext the push is at most
f P_ext M_gas max|grad W| / (0.01 rho_ext)^2 ~ 1e-7 (km/s)^2/pc at h = 1e5 pc: the far
particles feel gravity alone. Their bound: 1 km/s in inertial speed. Gravity adds the bar's
pull, ~0.95 (km/s)^2/pc at 1e5 pc over 0.02 time units: 0.019 km/s measured (6e-4 km/s at 1e7
pc), so the bound is 50 times the measured speed and 6 orders of magnitude below the thesis
formula's.

The clouds must be unaffected: their velocities after 20 steps equal those of the same run
without the far particles to 1e-3 km/s (measured 2.5e-7 km/s, from the far particles' gravity
and their pair terms; the velocity scale is 180 km/s). MaxNumNgbDeviation is 0.001 here: with
the default +-2 the converged h depends on the search bracket, which the far particles widen,
and moves the clouds by 0.45 km/s whatever P_ext does.

Run time: about 4 s (two 20-step runs of 1500 particles on one rank)."""
import numpy as np
import pytest

from support import ROOT, binary, read_parameters, run_gcturb, write_parameters
from analysis import snapshot

SETUP = "cmz"
STEPS = 20
FAR = (1e5, 1e7)          # pc, on the x axis
OMEGA_BAR = 40.0 * 1e-3   # OmegaBar 40 km/s/kpc in km/s/pc (1 / code time)
FAR_SPEED_BOUND = 1.0     # km/s, inertial speed of the far particles (see above)
CLOUDS_DV = 1e-3          # km/s, the clouds against the run without the far particles


def make_ics(workdir, far):
    """The regression case's clouds (gcturb-ics cmz, 5 clouds) plus gas particles at rest in the
    inertial frame at x = far (h 0: the program finds it)."""
    import subprocess
    subprocess.run([str(binary(SETUP, "gcturb-ics")), "cmz", "--clouds", "5", "--scale", "0.03",
                    "--cube-points", "8", "-o", str(workdir / "clouds")], check=True, capture_output=True)
    header = snapshot.read_header(str(workdir / "clouds.hdf5"))
    _, parts = snapshot.read_snapshot(str(workdir / "clouds.hdf5"))
    gas = {k: parts[0][k] for k in ("Coordinates", "Velocities", "Masses", "InternalEnergy", "SmoothingLength",
                                    "ParticleIDs")}
    for r in far:
        extra = {"Coordinates": [[r, 0.0, 0.0]], "Velocities": [[0.0, -OMEGA_BAR * r, 0.0]],
                 "Masses": gas["Masses"][:1], "InternalEnergy": gas["InternalEnergy"][:1], "SmoothingLength": [0.0],
                 "ParticleIDs": [gas["ParticleIDs"].max() + 1]}
        gas = {k: np.concatenate([v, np.asarray(extra[k], dtype=v.dtype)]) for k, v in gas.items()}
    snapshot.write_snapshot(str(workdir / "ics"), {0: gas}, fmt=3, double_precision=True, units=header.get("Units"))
    return int(gas["ParticleIDs"].max()) - len(far)


def run(workdir, far, extra=None):
    workdir.mkdir(parents=True, exist_ok=True)
    last_cloud_id = make_ics(workdir, far)
    p = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = float(p["MaxSizeTimestep"])
    p.update(InitCondFile="ics.hdf5", OutputDir="out", TimeMax=repr(STEPS * dt), TimeBetSnapshot=repr(STEPS * dt),
             TimeBetStatistics=repr(dt), TurbLibraryPoints="16", GravitySolver="direct", MaxNumNgbDeviation="0.001",
             **(extra or {}))
    run_gcturb(write_parameters(workdir / "far.param", p), setup=SETUP, env={"OMP_NUM_THREADS": "1"})
    _, parts = snapshot.read_snapshot(str(workdir / f"out/snapshot_{1:03d}.hdf5"))
    gas = parts[0]
    order = np.argsort(gas["ParticleIDs"])
    return {k: np.asarray(v)[order] for k, v in gas.items()}, last_cloud_id


def inertial_speed(gas):
    x, v = gas["Coordinates"], gas["Velocities"]
    return np.linalg.norm(v + OMEGA_BAR * np.stack([-x[:, 1], x[:, 0], np.zeros(len(x))], axis=1), axis=1)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("pext_far")
    return run(d / "far", FAR), run(d / "clouds", ())


def test_far_particle_stays_put(runs):
    (gas, last_cloud), _ = runs
    far = gas["ParticleIDs"] > last_cloud
    speed = inertial_speed(gas)[far]
    print(f"\nfar particles at {FAR} pc: inertial speed after {STEPS} steps {speed} km/s, h {gas['SmoothingLength'][far]}"
          f" pc (bound {FAR_SPEED_BOUND} km/s)")
    assert np.all(np.isfinite(speed))
    assert np.all(speed < FAR_SPEED_BOUND), f"far particles at {speed} km/s: P_ext flings an isolated particle"


def test_clouds_unaffected(runs):
    (gas, last_cloud), (alone, _) = runs
    clouds = gas["ParticleIDs"] <= last_cloud
    assert np.array_equal(gas["ParticleIDs"][clouds], alone["ParticleIDs"])
    dv = np.linalg.norm(gas["Velocities"][clouds] - alone["Velocities"], axis=1)
    print(f"\nclouds with and without the far particles: max |dv| {dv.max():.3g} km/s (tolerance {CLOUDS_DV})")
    assert dv.max() < CLOUDS_DV
