"""Restarts as Gadget-2 users run them: start flag 1 (restart files) and 2 (a snapshot).

The references are runs that never stopped. With GravitySolver direct the forces do not
depend on the number of ranks or the particle order (gravity/direct_summation.cpp), and
snapshots are in double precision, so every comparison here is exact: a restart that loses or
changes any bit of the state shows up."""
import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.plummer import plummer

COMMON = {"InitCondFile": "ics.hdf5", "SofteningHalo": 0.05, "GravitySolver": "direct",
          "TimeBetSnapshot": 0.25, "TimeMax": 1.0}


def setup_run(directory, **overrides):
    """ICs (a 64-body Plummer sphere) and run.param in `directory`; returns the param path."""
    directory.mkdir(parents=True, exist_ok=True)
    pos, vel, mass = plummer(64, seed=3)
    write_ics(directory / "ics", pos, vel, mass)
    return write_parameters(directory / "run.param", dict(COMMON, **overrides))


def snapshot_state(path):
    """(time, {field: array in ID order}) of one snapshot."""
    with h5py.File(path) as f:
        g = f["PartType1"]
        order = np.argsort(g["ParticleIDs"][:])
        return f["Header"].attrs["Time"], {k: g[k][:][order] for k in g}


def assert_same_snapshots(out_a, out_b, names):
    for name in names:
        ta, a = snapshot_state(out_a / name)
        tb, b = snapshot_state(out_b / name)
        assert ta == tb, name
        for field in a:
            assert np.array_equal(a[field], b[field]), f"{name}: {field} differs"


SNAPSHOTS = [f"snapshot_{n:03d}.hdf5" for n in range(5)]
_references = {}


def reference(tmp_path_factory, ranks, **overrides):
    """The run to TimeMax 1 that never stopped (cached per rank count and settings)."""
    key = (ranks, tuple(sorted(overrides.items())))
    if key not in _references:
        directory = tmp_path_factory.mktemp("reference")
        run_gcturb(setup_run(directory, **overrides), ranks=ranks)
        _references[key] = directory / "out"
    return _references[key]


# Across rank counts only with direct summation; the octree's sums follow the particle order,
# which a restart on the same ranks keeps (the decomposition is in the files).
@pytest.mark.parametrize("first_ranks,second_ranks,solver",
                         [(1, 1, "direct"), (2, 2, "direct"), (2, 1, "direct"), (1, 2, "direct"), (2, 2, "tree")])
def test_run_to_half_and_restart_equals_run_to_end_bit_for_bit(tmp_path, tmp_path_factory, first_ranks,
                                                              second_ranks, solver):
    ref = reference(tmp_path_factory, second_ranks, GravitySolver=solver)
    params = setup_run(tmp_path, GravitySolver=solver)
    write_parameters(tmp_path / "half.param", dict(COMMON, TimeMax=0.5, GravitySolver=solver))
    run_gcturb(tmp_path / "half.param", ranks=first_ranks)
    out = tmp_path / "out"
    assert sorted(p.name for p in out.glob("restart.*")) == [f"restart.{r}" for r in range(first_ranks)]
    energy_half = (out / "energy.txt").read_text()
    first_snapshots = {n: (out / n).read_bytes() for n in SNAPSHOTS[:3]}

    proc = run_gcturb(params, ranks=second_ranks, args=(1,))
    assert "warning" not in proc.stdout + proc.stderr, "TimeMax may change on a restart"
    assert_same_snapshots(ref, out, SNAPSHOTS)
    # The logs are appended, not truncated: the whole energy.txt equals the reference's.
    energy = (out / "energy.txt").read_text()
    assert energy.startswith(energy_half)
    assert energy == (ref / "energy.txt").read_text()
    info = (out / "info.txt").read_text()
    assert info.count("running on") == 2 and "continuing from the restart files at step 50, t = 0.5" in info
    if first_ranks != second_ranks:
        assert f"written by {first_ranks} ranks; they are redistributed over {second_ranks}" in info
    # What the first run wrote is still there, unchanged; the previous restart set is kept.
    assert {n: (out / n).read_bytes() for n in SNAPSHOTS[:3]} == first_snapshots
    assert (out / "restart.0.bak").exists()


def test_time_limit_stop_writes_restart_files_and_restart_continues(tmp_path, tmp_path_factory):
    # Adaptive steps: the stop must not change the step sequence either.
    adaptive = {"MaxSizeTimestep": 0.02, "MinSizeTimestep": 0.0}
    ref = reference(tmp_path_factory, 1, **adaptive)
    # Gadget-2's ResubmitOn: the command runs once the restart files are in place.
    script = tmp_path / "resubmit.sh"
    script.write_text("#!/bin/sh\ntest -f out/restart.0 && touch resubmitted\n")
    script.chmod(0o755)
    params = setup_run(tmp_path, TimeLimitCPU=1e-9, ResubmitOn=1, ResubmitCommand="./resubmit.sh", **adaptive)
    run_gcturb(params)
    out = tmp_path / "out"
    info = (out / "info.txt").read_text()
    assert "85% of TimeLimitCPU" in info and "wrote restart files out/restart.0 at step 1," in info
    assert not (out / "snapshot_001.hdf5").exists()
    assert (tmp_path / "resubmitted").exists()
    # TimeLimitCPU may change on a restart (Gadget-2 takes it from the new parameter file).
    write_parameters(params, dict(COMMON, **adaptive))
    proc = run_gcturb(params, args=(1,))
    assert "warning" not in proc.stdout + proc.stderr
    assert_same_snapshots(ref, out, SNAPSHOTS)
    assert (out / "energy.txt").read_text() == (ref / "energy.txt").read_text()


def test_flag_2_starts_from_the_last_or_a_given_snapshot_and_numbers_outputs_on(tmp_path, tmp_path_factory):
    ref = reference(tmp_path_factory, 1)
    setup_run(tmp_path, TimeMax=0.5)
    run_gcturb(tmp_path / "run.param")
    out = tmp_path / "out"
    lines_before = (out / "energy.txt").read_text().splitlines()
    write_parameters(tmp_path / "run.param", COMMON)

    # The last snapshot (002, t = 0.5): double precision holds the whole state a leapfrog
    # needs (the forces are recomputed from the positions), so the run continues exactly.
    proc = run_gcturb(tmp_path / "run.param", args=(2,))
    assert "start from snapshot out/snapshot_002 at t = 0.5" in proc.stdout
    assert sorted(p.name for p in out.glob("snapshot_*")) == SNAPSHOTS
    assert_same_snapshots(ref, out, SNAPSHOTS)
    lines = (out / "energy.txt").read_text().splitlines()
    assert lines[:len(lines_before)] == lines_before, "energy.txt is appended to"

    # A given number: from snapshot 001 at t = 0.25; the later snapshots, which this run
    # writes again, are moved aside, not overwritten.
    old = {n: (out / n).read_bytes() for n in SNAPSHOTS[2:]}
    proc = run_gcturb(tmp_path / "run.param", args=(2, 1))
    assert "start from snapshot out/snapshot_001 at t = 0.25" in proc.stdout
    for n, data in old.items():
        assert (out / f"{n}.bak-1").read_bytes() == data
    assert_same_snapshots(ref, out, SNAPSHOTS)


def test_flag_2_without_snapshots_is_refused(tmp_path):
    params = setup_run(tmp_path)
    (tmp_path / "out").mkdir()
    proc = run_gcturb(params, args=(2,), check=False)
    assert proc.returncode != 0
    assert "holds no snapshot snapshot_NNN" in proc.stderr, proc.stderr


def test_changed_key_that_must_not_change_warns_and_keeps_the_old_value(tmp_path, tmp_path_factory):
    ref = reference(tmp_path_factory, 1)
    params = setup_run(tmp_path, TimeMax=0.5)
    run_gcturb(params)
    write_parameters(params, dict(COMMON, SofteningHalo=0.1))
    proc = run_gcturb(params, args=(1,))
    line = next(i for i, l in enumerate(params.read_text().splitlines(), 1) if l.startswith("SofteningHalo"))
    assert "warning: " in proc.stdout
    assert f"run.param:{line}: SofteningHalo is '0.1' here but '0.05' in the restart files" in proc.stdout
    assert_same_snapshots(ref, tmp_path / "out", SNAPSHOTS)


@pytest.fixture
def run_with_two_restart_sets(tmp_path):
    """A run of 5 steps that wrote restart files at every step: restart.0 and restart.0.bak."""
    params = setup_run(tmp_path, TimeMax=0.05, CpuTimeBetRestartFile=1e-9)
    run_gcturb(params)
    out = tmp_path / "out"
    assert (out / "restart.0").exists() and (out / "restart.0.bak").exists()
    return params, out


def restart_is_refused(params, out, expected, setup="generic"):
    """Flag 1 fails with `expected` and the file's name, and changes nothing in OutputDir."""
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = run_gcturb(params, args=(1,), setup=setup, check=False)
    assert proc.returncode != 0
    assert "restart file out/restart.0: " + expected in proc.stderr, proc.stderr
    assert proc.stderr.count("gcturb: error") == 1
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before, "a refused restart must leave OutputDir as it was"
    return proc


@pytest.mark.parametrize("damage", ["flip", "truncate", "missing"])
def test_damaged_restart_file_is_refused_naming_it_and_the_backup_set_stays(run_with_two_restart_sets, damage):
    params, out = run_with_two_restart_sets
    path = out / "restart.0"
    data = path.read_bytes()
    if damage == "flip":
        path.write_bytes(data[:len(data) // 2] + bytes([data[len(data) // 2] ^ 0x10]) + data[len(data) // 2 + 1:])
        expected = "corrupt"
    elif damage == "truncate":
        path.write_bytes(data[:len(data) - 1000])
        expected = "truncated"
    else:
        path.unlink()
        expected = "no such file"
    proc = restart_is_refused(params, out, expected)
    assert "restart.0.bak" in proc.stderr, "the message says where the previous set is"
    # The previous set still works: rename it and continue.
    (out / "restart.0.bak").rename(path)
    run_gcturb(params, args=(1,))


def test_restart_by_another_build_is_refused_naming_both(run_with_two_restart_sets):
    params, out = run_with_two_restart_sets
    proc = restart_is_refused(params, out, "written by a gcturb built with other modules (SETUP=generic",
                              setup="nsc_orbits")
    assert "this binary is built with SETUP=nsc_orbits" in proc.stderr


def test_restart_set_mixed_from_two_writes_is_refused(tmp_path):
    params = setup_run(tmp_path, TimeMax=0.05, CpuTimeBetRestartFile=1e-9)
    run_gcturb(params, ranks=2)
    out = tmp_path / "out"
    (out / "restart.1.bak").replace(out / "restart.1")  # as if the run died between the renames
    proc = run_gcturb(params, ranks=2, args=(1,), check=False)
    assert proc.returncode != 0
    assert "restart file out/restart.1 (step 4, t = 0.04) is not of the same set as out/restart.0" in proc.stderr, \
        proc.stderr


DRIVING = {"TurbEnergyIn": 0.01, "DensityDepenTurb": 1, "TurbCubeSize": 0.5, "TurbCubesX": 4, "TurbCubesY": 4,
           "TurbCubesZ": 4, "TurbLibraryCubes": 4, "TurbLibraryPoints": 16, "TurbKMax": 8,
           "TurbStepsBetweenInjections": 2}


# SPH's own state (the entropy set from u, the predicted v and A, the viscosity limiter's
# step) and the turbulence driver's cadence (sign, injection index, random draws) are in the
# restart files: a gas sphere run to 0.2 in one go and as 0.1 + a flag-1 restart, on one rank,
# ends bit for bit the same. driven_cloud: isothermal, self-gravity, driven every 2 steps;
# hydro: adiabatic SPH (the entropy formulation), no gravity.
@pytest.mark.parametrize("setup,extra", [("driven_cloud", DRIVING), ("hydro", {})])
def test_sph_run_restarts_bit_for_bit(tmp_path, setup, extra):
    from analysis import snapshot
    rng = np.random.default_rng(5)
    pos = rng.uniform(-1, 1, (1200, 3))
    pos = pos[np.sum(pos**2, axis=1) < 1][:300]
    n = len(pos)
    values = {"InitCondFile": "ics.hdf5", "GravitySolver": "direct", "SofteningGas": 0.02, "DesNumNgb": 32,
              "MaxSizeTimestep": 0.01, "MinSizeTimestep": 0.01, "TimeBetSnapshot": 0.1, "TimeMax": 0.2, **extra}
    runs = {}
    for name in ("whole", "restarted"):
        d = tmp_path / name
        d.mkdir()
        gas = dict(Coordinates=pos, Velocities=np.zeros((n, 3)), Masses=np.full(n, 1.0 / n),
                   ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=np.full(n, 0.04))
        snapshot.write_snapshot(str(d / "ics"), {0: gas}, fmt=3, double_precision=True)
        params = write_parameters(d / "run.param", values)
        if name == "restarted":
            run_gcturb(write_parameters(d / "half.param", dict(values, TimeMax=0.1)), setup=setup)
            run_gcturb(params, setup=setup, args=(1,))
        else:
            run_gcturb(params, setup=setup)
        runs[name] = d / "out"
    with h5py.File(runs["whole"] / "snapshot_002.hdf5") as a, h5py.File(runs["restarted"] / "snapshot_002.hdf5") as b:
        assert a["Header"].attrs["Time"] == b["Header"].attrs["Time"] == pytest.approx(0.2)
        for field in ("Coordinates", "Velocities", "Density", "SmoothingLength", "InternalEnergy"):
            assert np.array_equal(a["PartType0"][field][:], b["PartType0"][field][:]), field
    if extra:
        turb = (runs["whole"] / "turb.txt").read_text()
        assert turb.count("\n") > 10 and turb == (runs["restarted"] / "turb.txt").read_text()
