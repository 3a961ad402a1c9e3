"""Restarts with individual time steps (IndividualTimesteps 1, TimestepLimiter 1): a restart set
written at the end of any step, synchronised or not, and the set written at TimeMax continue
bit for bit (docs/formats.md, "Restart files"): every output file equals the one of the run
that never stopped.

The run: SETUP=driven_cloud (self-gravitating isothermal SPH, GravitySolver direct, the
turbulence driving every 2 x SourceTimestep 0.0125, at its own times), 300 gas particles in a sphere of radius 1
concentrated to the centre (rho ~ 1/r), Gaussian velocities of dispersion 1 (shocks: the
limiter wakes gas up), MaxSizeTimestep 0.05, TimeMax 0.1, snapshots every 0.05, a restart set
at every step (CpuTimeBetRestartFile 1e-9); bins 0 to 5 are occupied, 39 steps. A run is
stopped by GCTURB_TEST_RESTART_KILL (io/restart_set.hpp) at the start of write W, so that the
newest set is that of step W - 1, and continued with start flag 1:
- W = 5: t = 0.00625, before the first full synchronisation, so before the turbulence log is
  opened; the run is first continued to TimeMax and then again from that set, as after a
  crash past it (turb.txt must be cut back to nothing and begin with its header);
- W = 25: t = 0.0625, a step after which 2 of the 300 particles move, after the first
  injection and with wake-ups (their SPH heating enters energy.txt);
- "time_max": a run to TimeMax 0.05, continued to 0.1 (no step begins at TimeMax, so the
  continued run chooses the bins, limiter included, and logs their lines).
On 2 ranks every file is compared exactly: snapshots (every dataset and the header),
energy.txt, timebins.txt, timings.txt, turb.txt and cpu.txt's step lines.

From 2 ranks to 1 and 3 ranks (W = 25, and the TimeMax set to 3 ranks) the SPH sums change
their order with the rank count (sph/ghosts.hpp), so the state agrees to round-off only
(measured 8.3e-15 to 1 rank, 2.6e-15 to 3, of the largest value; tolerance 1e-10 as for
the 2-rank Sod tube of test_individual_timesteps.py); the logs (the active count and bins of every step, energy.txt's
10 digits, the injections) are still identical. Bit for bit across rank counts: gravity
alone (GravitySolver direct does not depend on the rank count or the particle order), a
64-body Plummer sphere with individual steps (MaxSizeTimestep 0.2, to 0.4), stopped at write
12 on 2 ranks and continued on 1 and 3.

Today's code before this test: the heating column of energy.txt (a woken particle's rate was
the GasSet's entry of another particle, or none after a restart), the first bins after the
TimeMax set (no neighbour pairs for the limiter) and turb.txt's header (W = 5) differ.
"""
import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from analysis import snapshot
from ics.plummer import plummer

DRIVING = {"TurbEnergyIn": 0.01, "DensityDepenTurb": 1, "TurbCubeSize": 0.5, "TurbCubesX": 4, "TurbCubesY": 4,
           "TurbCubesZ": 4, "TurbLibraryCubes": 4, "TurbLibraryPoints": 16, "TurbKMax": 8,
           "TurbStepsBetweenInjections": 2}
INDIVIDUAL = {"MaxSizeTimestep": 0.05, "MinSizeTimestep": 1e-7, "IndividualTimesteps": 1, "TimeMax": 0.1,
              "TimeBetSnapshot": 0.05, "CpuTimeBetRestartFile": 1e-9, "GravitySolver": "direct"}
GAS = {"InitCondFile": "ics.hdf5", "SofteningGas": 0.02, "DesNumNgb": 32, **INDIVIDUAL, **DRIVING,
       "SourceTimestep": 0.0125}
STARS = {"InitCondFile": "ics.hdf5", "SofteningHalo": 0.05, **INDIVIDUAL, "MaxSizeTimestep": 0.2, "TimeMax": 0.4,
         "TimeBetSnapshot": 0.2}
SNAPSHOTS = [f"snapshot_{n:03d}.hdf5" for n in range(3)]
LOGS = ("energy.txt", "timebins.txt", "timings.txt", "turb.txt")
ROUND_OFF = 1e-10


def write_gas(d, n=300, seed=5):
    """The driven cloud's ICs: n gas particles in the unit sphere, rho ~ 1/r, Gaussian velocities."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0, 1, n) ** 0.5
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    gas = dict(Coordinates=direction * r[:, None], Velocities=rng.normal(0, 1.0, (n, 3)), Masses=np.full(n, 1.0 / n),
               ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.full(n, 0.04))
    snapshot.write_snapshot(str(d / "ics"), {0: gas}, fmt=3, double_precision=True)


def write_stars(d):
    pos, vel, mass = plummer(64, seed=3)
    write_ics(d / "ics", pos, vel, mass)


def prepare(d, values, write):
    d.mkdir(parents=True)
    write(d)
    return write_parameters(d / "run.param", values)


def stop_at_write(params, write, setup, ranks=2):
    """Runs until the start of restart write `write` (both ranks die there): the newest set is
    that of the step before."""
    proc = run_gcturb(params, ranks=ranks, setup=setup, check=False,
                      env={"GCTURB_TEST_RESTART_KILL": f"{write}:" + ",".join(["0"] * ranks)})
    assert proc.returncode != 0, "the run should have been killed"


def particles(path, ptype):
    """Header attributes and every dataset of one particle type, in ID order."""
    with h5py.File(path) as f:
        g = f[f"PartType{ptype}"]
        order = np.argsort(g["ParticleIDs"][:])
        return dict(f["Header"].attrs), {k: g[k][:][order] for k in g}


def cpu_steps(out):
    """cpu.txt's step lines without their seconds and the rank count."""
    return [line.split(", CPUs")[0] for line in (out / "cpu.txt").read_text().splitlines() if line.startswith("Step")]


def assert_same_outputs(ref, out, ptype, exact=True):
    """Every output of `out` as `ref`'s; with exact False (a continuation on another rank
    count) the snapshots' reals to round-off and timings.txt without its work-load balance
    lines, which measure how the work is spread over the ranks. Returns the largest difference
    of those reals, relative to max(1, |largest value|)."""
    largest = 0.0
    for name in SNAPSHOTS:
        header_a, a = particles(ref / name, ptype)
        header_b, b = particles(out / name, ptype)
        assert header_a.keys() == header_b.keys() and all(np.array_equal(header_a[k], header_b[k]) for k in header_a)
        for field in a:
            if exact or a[field].dtype.kind != "f":
                assert np.array_equal(a[field], b[field]), f"{name}: {field} differs"
            else:
                difference = np.abs(a[field] - b[field]).max() / max(1.0, np.abs(a[field]).max())
                largest = max(largest, difference)
                assert difference < ROUND_OFF, f"{name}: {field}"
    def lines(path):
        text = path.read_text().splitlines()
        return text if exact else [l for l in text if not l.startswith("work-load balance:")]
    for log in LOGS:
        if (ref / log).exists():
            assert lines(out / log) == lines(ref / log), log
    assert cpu_steps(out) == cpu_steps(ref)
    return largest


@pytest.fixture(scope="module")
def gas_reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("whole")
    run_gcturb(prepare(d / "run", GAS, write_gas), ranks=2, setup="driven_cloud")
    return d / "run" / "out"


def stopped_gas_run(tmp_path, stop):
    """The run stopped at `stop` (a write number, or "time_max"); returns its run.param."""
    params = prepare(tmp_path / "run", GAS, write_gas)
    if stop == "time_max":
        run_gcturb(write_parameters(tmp_path / "run" / "half.param", dict(GAS, TimeMax=0.05)), ranks=2,
                   setup="driven_cloud")
    else:
        stop_at_write(params, stop, "driven_cloud")
    if stop == 5:
        # As after a crash past the set: on to TimeMax (turb.txt gets its lines), then back to
        # the set of step 4, written before the turbulence log was opened.
        out = params.parent / "out"
        saved = {p.name: p.read_bytes() for p in out.glob("restart-*")}
        run_gcturb(params, ranks=2, setup="driven_cloud", args=(1,))
        assert (out / "turb.txt").read_text().count("\n") == 5  # header, injections at 0.025 ... 0.1
        for p in out.glob("restart-*"):
            p.unlink()
        for name, data in saved.items():
            (out / name).write_bytes(data)
    return params


@pytest.mark.parametrize("stop", [5, 25, "time_max"])
def test_restart_at_any_step_continues_bit_for_bit(gas_reference, tmp_path, stop):
    params = stopped_gas_run(tmp_path, stop)
    proc = run_gcturb(params, ranks=2, setup="driven_cloud", args=(1,))
    assert "warning" not in proc.stdout + proc.stderr
    out = params.parent / "out"
    info = (out / "info.txt").read_text()
    if stop == 25:
        # not a full synchronisation: the step after the set moves part of the gas only
        assert "step 24, t = 0.0625)" in info
        lines = (gas_reference / "timings.txt").read_text().splitlines()
        assert "Nf= 2 " in lines[lines.index("Step= 25  t= 0.0640625  dt= 0.0015625") + 1]
    assert_same_outputs(gas_reference, out, 0)
    assert (out / "turb.txt").read_text().startswith("# time injection")
    # what is compared is there: the SPH heating (column 33) and the injected energy (30)
    energy = np.loadtxt(gas_reference / "energy.txt")
    assert energy[-1, 32] > 0 and energy[-1, 29] > 0


@pytest.mark.parametrize("stop,ranks", [(25, 1), (25, 3), ("time_max", 3)])
def test_restart_on_other_rank_counts(gas_reference, tmp_path, stop, ranks):
    params = stopped_gas_run(tmp_path, stop)
    run_gcturb(params, ranks=ranks, setup="driven_cloud", args=(1,))
    out = params.parent / "out"
    assert f"written by 2 ranks; they are redistributed over {ranks}" in (out / "info.txt").read_text()
    largest = assert_same_outputs(gas_reference, out, 0, exact=False)
    print(f"largest relative difference of the snapshots: {largest:.2g}")


@pytest.fixture(scope="module")
def stars_reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("stars_whole")
    run_gcturb(prepare(d / "run", STARS, write_stars), ranks=2)
    return d / "run" / "out"


@pytest.mark.parametrize("ranks", [1, 3])
def test_gravity_alone_restarts_bit_for_bit_on_other_rank_counts(stars_reference, tmp_path, ranks):
    lines = (stars_reference / "timings.txt").read_text().splitlines()
    active = [int(line.split()[1]) for line in lines if line.startswith("Nf=")]
    assert min(active) < 64 and len(active) > 12, "the bodies should be in several bins"
    params = prepare(tmp_path / "run", STARS, write_stars)
    stop_at_write(params, 12, "generic")
    run_gcturb(params, ranks=ranks, args=(1,))
    assert_same_outputs(stars_reference, params.parent / "out", 1)
