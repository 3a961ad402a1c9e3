"""The sources at their own times with individual time steps (src/run/sources.cpp; docs/physics.md,
"Sources with individual time steps"): a turbulence injection at time T acts at T on every gas
particle, whatever its bin, as an impulse on its velocity of that time (predicted from its
mid-step for a particle inside its step), and the exact-energy solve uses those velocities.

The run: SETUP=driven_cloud, the 300-particle cloud of test_restart_individual_timesteps.py
(self-gravitating isothermal SPH, GravitySolver direct, shocks, bins 1 to 5), 2 ranks,
MaxSizeTimestep 0.05 and T = 5/64 of it (0.00390625): a boundary of bin 6 and finer only, so
T lies inside every particle's step. Run A injects every T, run B every 2 T; until T they are
the same run, and both write a snapshot at T, A's after its injection (8-byte reals). So B's
snapshot is A's state just before the kick, and:
- the positions are identical, and every gas particle's velocity changed (all 300 are in the
  tiling), though no particle's step ended at T (no step of timings.txt ends there);
- 1/2 sum m (|v_A|^2 - |v_B|^2) = dE_in of the turbulence log, to 1e-12 relative (exact mode);
- the log's injections are at k T exactly (to 1e-12 of T).
The code before this test injected at the full synchronisations only; with the exact-energy
solve on the mid-step velocities the energy is off by sum m a.dv (t - t_mid); with the
impulse only on the particles whose step ends at T no particle changes (tests/mutation).

A kick much larger than the signal speeds (dE_in x 400: |dv| up to 9, c_s = 0.2) wakes the
particles whose bin is then more than 2 above the Courant step of their raised signal speed:
the system step ends at T with no force computation (timings.txt: Nf 0) and the woken begin
steps finer than any bin before (the limiter then spreads the small bins to their neighbours
at the next step end). This checks the mechanism only: on this cloud the energy budget of
energy.txt closes no better with the wake-up than without (residual 0.19 of the 100 injected
either way, 0.17 with the global step, 0.026 with a fixed step of bin 8), as the kicks'
integration error dominates.
"""
import h5py
import numpy as np
import pytest

from support import run_gcturb, write_parameters
from test_restart_individual_timesteps import GAS, write_gas

T = 0.05 * 5 / 64
BASE = {**GAS, "TurbStepsBetweenInjections": 0, "TimeMax": 0.1, "TimeOfFirstSnapshot": T, "TimeBetSnapshot": 1.0,
        "CpuTimeBetRestartFile": 1e9, "OutputInDoublePrecision": 1, "TurbAmplitudeMode": "exact"}
REL = 1e-12


def run(d, extra):
    d.mkdir(parents=True)
    write_gas(d)
    run_gcturb(write_parameters(d / "run.param", {**BASE, **extra}), ranks=2, setup="driven_cloud")
    return d / "out"


def gas(path):
    with h5py.File(path) as f:
        g = f["PartType0"]
        order = np.argsort(g["ParticleIDs"][:])
        return {k: g[k][:][order] for k in ("Coordinates", "Velocities", "Masses")}, f["Header"].attrs["Time"]


def injections(out):
    rows = [line.split() for line in (out / "turb.txt").read_text().splitlines() if not line.startswith("#")]
    return np.array([[float(x) for x in row[:7]] for row in rows])


def timings(out):
    """(time, active) of every step of timings.txt."""
    steps, time = [], None
    for line in (out / "timings.txt").read_text().splitlines():
        if line.startswith("Step="):
            time = float(line.split()[3])
        elif line.startswith("Nf="):
            steps.append((time, int(line.split()[1])))
    return steps


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    d = tmp_path_factory.mktemp("sources")
    return run(d / "a", {"TurbTimeBetweenInjections": T}), run(d / "b", {"TurbTimeBetweenInjections": 2 * T})


def test_injection_at_its_own_time_on_every_particle(pair):
    a_out, b_out = pair
    (a, time_a), (b, time_b) = gas(a_out / "snapshot_000.hdf5"), gas(b_out / "snapshot_000.hdf5")
    assert time_a == pytest.approx(T, rel=REL) and time_b == pytest.approx(T, rel=REL)
    assert np.array_equal(a["Coordinates"], b["Coordinates"])
    kicked = np.any(a["Velocities"] != b["Velocities"], axis=1)
    log = injections(a_out)
    assert log[:, 0] == pytest.approx(T * np.arange(1, len(log) + 1), rel=REL)
    assert len(log) == int(0.1 / T) and kicked.sum() == log[0, 6] == 300
    # T is inside every particle's step: no step ends there
    steps = timings(a_out)
    assert not [s for s in steps if s[0] == pytest.approx(T, rel=REL)], steps


def test_energy_injected_is_the_kinetic_energy_of_the_velocities_of_then(pair):
    a_out, b_out = pair
    (a, _), (b, _) = gas(a_out / "snapshot_000.hdf5"), gas(b_out / "snapshot_000.hdf5")
    m = a["Masses"]
    added = 0.5 * np.sum(m * (np.sum(a["Velocities"] ** 2, axis=1) - np.sum(b["Velocities"] ** 2, axis=1)))
    target, injected = injections(a_out)[0, 4:6]
    assert injected == pytest.approx(target, rel=REL)
    assert added == pytest.approx(target, rel=REL), (added, target)


def test_a_strong_kick_wakes_particles(tmp_path):
    out = run(tmp_path / "strong", {"TurbTimeBetweenInjections": T, "TurbEnergyIn": 400 * GAS["TurbEnergyIn"],
                                    "TimeMax": 2.5 * T})
    steps = timings(out)
    bins = [line for line in (out / "timings.txt").read_text().splitlines() if line.startswith("bins:")]
    finest = [max(int(entry.split(":")[0]) for entry in line.split(";")[1].split()) for line in bins]
    at_t = [k for k, (time, _) in enumerate(steps) if time == pytest.approx(T, rel=REL)]
    # the system step ends at T without forces, and the woken begin steps finer than any bin before
    assert len(at_t) == 1 and steps[at_t[0]][1] == 0, steps
    assert finest[at_t[0]] > max(finest[: at_t[0]]), bins
