"""Restarts as Gadget-2 users run them: start flag 1 (restart files) and 2 (a snapshot).

The references are runs that never stopped. With GravitySolver direct the forces do not
depend on the number of ranks or the particle order (gravity/direct_summation.cpp), and
snapshots are in double precision, so every comparison here is exact: a restart that loses or
changes any bit of the state shows up."""
import struct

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
    newest = max(int(p.name[len("restart-"):-len(".set")]) for p in out.glob("restart-*.set"))
    assert sorted(p.name for p in out.glob(f"restart-{newest}.*")) == \
        [f"restart-{newest}.{r}" for r in range(first_ranks)] + [f"restart-{newest}.set"]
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
    assert f"restart from set out/restart-{newest}.set" in info
    if first_ranks != second_ranks:
        assert f"written by {first_ranks} ranks; they are redistributed over {second_ranks}" in info
    # What the first run wrote is still there, unchanged; the previous restart set is kept.
    assert {n: (out / n).read_bytes() for n in SNAPSHOTS[:3]} == first_snapshots
    assert sorted(p.name for p in out.glob("restart-*.set")) == [f"restart-{newest}.set", f"restart-{newest + 1}.set"]


def test_time_limit_stop_writes_restart_files_and_restart_continues(tmp_path, tmp_path_factory):
    # Adaptive steps: the stop must not change the step sequence either.
    adaptive = {"MaxSizeTimestep": 0.02, "MinSizeTimestep": 0.0}
    ref = reference(tmp_path_factory, 1, **adaptive)
    # Gadget-2's ResubmitOn: the command runs once the restart files are in place.
    script = tmp_path / "resubmit.sh"
    script.write_text("#!/bin/sh\ntest -f out/restart-1.set && touch resubmitted\n")
    script.chmod(0o755)
    params = setup_run(tmp_path, TimeLimitCPU=1e-9, ResubmitOn=1, ResubmitCommand="./resubmit.sh", **adaptive)
    stopped = run_gcturb(params, check=False)
    assert stopped.returncode == 3, stopped.stderr  # the TimeLimitCPU stop, not a finished run
    out = tmp_path / "out"
    info = (out / "info.txt").read_text()
    assert "85% of TimeLimitCPU" in info and "wrote restart set out/restart-1.set (out/restart-1.0) at step 1," in info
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
    """A run of 5 steps that wrote a restart set at every step; sets 4 and 5 are kept."""
    params = setup_run(tmp_path, TimeMax=0.05, CpuTimeBetRestartFile=1e-9)
    run_gcturb(params)
    out = tmp_path / "out"
    assert sorted(p.name for p in out.glob("restart-*")) == ["restart-4.0", "restart-4.set", "restart-5.0",
                                                            "restart-5.set"]
    return params, out


def restart_is_refused(params, out, expected, setup="generic"):
    """Flag 1 fails with `expected` and the file's name, and changes nothing in OutputDir."""
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    proc = run_gcturb(params, args=(1,), setup=setup, check=False)
    assert proc.returncode != 0
    assert "restart file out/restart-5.0: " + expected in proc.stderr, proc.stderr
    assert proc.stderr.count("gcturb: error") == 1
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before, "a refused restart must leave OutputDir as it was"
    return proc


@pytest.mark.parametrize("damage", ["flip", "truncate", "missing"])
def test_damaged_restart_file_falls_back_to_the_previous_set_naming_it(run_with_two_restart_sets, damage):
    """A damaged file of the newest set (5): flag 1 says which and why, and continues from set 4
    by itself; the run still ends as the one that never stopped. With set 4 damaged too, it
    refuses, naming both files, and changes nothing."""
    params, out = run_with_two_restart_sets
    path = out / "restart-5.0"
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
    older = out / "restart-4.0"
    good_older = older.read_bytes()
    older.write_bytes(good_older[:100])
    proc = restart_is_refused(params, out, expected)
    assert "restart file out/restart-4.0: truncated" in proc.stderr, proc.stderr
    older.write_bytes(good_older)
    proc = run_gcturb(params, args=(1,))
    assert "restart from set out/restart-4.set (out/restart-4.0, step 4, t = 0.04)" in proc.stdout
    assert f"an older one is taken: restart file out/restart-5.0: {expected}" in proc.stdout, proc.stdout
    whole = setup_run(out.parent / "whole", TimeMax=0.05)
    run_gcturb(whole)
    assert_same_snapshots(out.parent / "whole" / "out", out, ["snapshot_000.hdf5"])
    assert (out / "energy.txt").read_text() == (out.parent / "whole" / "out" / "energy.txt").read_text()


def test_restart_by_another_build_is_refused_naming_both(run_with_two_restart_sets):
    params, out = run_with_two_restart_sets
    proc = restart_is_refused(params, out, "written by a gcturb built with other modules (SETUP=generic",
                              setup="nsc_orbits")
    assert "this binary is built with SETUP=nsc_orbits" in proc.stderr


def test_restart_file_of_another_write_is_not_taken_for_one_of_the_set(tmp_path):
    """A file of set 5 replaced by one of set 4 (as if copied by hand): set 5 is passed over
    with a message naming the file; the run continues from set 4."""
    params = setup_run(tmp_path, TimeMax=0.05, CpuTimeBetRestartFile=1e-9)
    run_gcturb(params, ranks=2)
    out = tmp_path / "out"
    (out / "restart-5.1").write_bytes((out / "restart-4.1").read_bytes())
    proc = run_gcturb(params, ranks=2, args=(1,))
    assert "restart file out/restart-5.1: (step 4, t = 0.04) is not of the set its manifest out/restart-5.set " \
           "describes" in proc.stdout, proc.stdout
    assert "restart from set out/restart-4.set" in proc.stdout


# The records each format version added (docs/formats.md, "Restart files"): version 3 the
# watchdog's, version 4 the state of individual steps at TimeMax and the last two particle
# fields (the du/dt rates), version 5 the force evaluations per bin, version 6 the work since
# the last timings.txt line.
ADDED_IN_VERSION = {3: lambda name: name.startswith(b"watchdog."),
                    4: lambda name: name in (b"state.log_step_end", b"state.last_step"),
                    5: lambda name: name == b"state.forces_per_bin",
                    6: lambda name: name == b"state.work"}
ADDED_PARTICLE_FIELDS = {3: 0, 4: 2, 5: 0, 6: 0}


def as_format_version(path, version):
    """Rewrites restart file `path` as gcturb wrote it at format `version` (docs/formats.md,
    "Restart files"): the records of the later versions dropped (the particle fields they added
    and their sizes too), the trailer's length and FNV-1a checksum made anew. Returns the bytes
    of the records dropped other than particle fields."""
    data = path.read_bytes()
    assert data[:8] == b"GCTURBRS" and data[-24:-16] == b"GCTURBEN"
    later = [v for v in ADDED_IN_VERSION if v > version]
    fields = sum(ADDED_PARTICLE_FIELDS[v] for v in later)
    kept, dropped, pos, end = [], 0, 16, len(data) - 24
    records = []
    while pos < end:
        (n,) = struct.unpack_from("=I", data, pos)
        (count,) = struct.unpack_from("=Q", data, pos + 4 + n)
        stop = pos + 4 + n + 8 + count
        records.append((data[pos + 4:pos + 4 + n], data[pos:stop]))
        pos = stop
    assert pos == end  # the records tile the file
    names = [name for name, _ in records]
    n_fields = sum(1 for name in names if name.startswith(b"particles.") and name[10:].isdigit())
    for name, record in records:
        if any(ADDED_IN_VERSION[v](name) for v in later):
            dropped += len(record)
        elif name.startswith(b"particles.") and name[10:].isdigit() and int(name[10:]) >= n_fields - fields:
            pass
        elif name == b"particles.field_sizes" and fields:
            sizes = record[4 + len(name) + 8:]
            kept.append(struct.pack("=I", len(name)) + name + struct.pack("=Q", len(sizes) - 4 * fields) +
                        sizes[:len(sizes) - 4 * fields])
        else:
            kept.append(record)
    body = data[:8] + struct.pack("=I", version) + data[12:16] + b"".join(kept)
    fnv = 14695981039346656037
    for byte in body:
        fnv = ((fnv ^ byte) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    path.write_bytes(body + b"GCTURBEN" + struct.pack("=QQ", len(body), fnv))
    return dropped


def stopped_half_way(tmp_path):
    """The run's parameter file, OutputDir and newest restart set after it ran to t = 0.5."""
    params = setup_run(tmp_path)
    write_parameters(tmp_path / "half.param", dict(COMMON, TimeMax=0.5))
    run_gcturb(tmp_path / "half.param")
    out = tmp_path / "out"
    return params, out, max(int(p.name[len("restart-"):-len(".set")]) for p in out.glob("restart-*.set"))


def as_format_version_2(path):
    """Rewrites restart file `path` as gcturb wrote it before the watchdog's records: format
    version 2; returns the bytes of the watchdog.* (and version-4) records dropped."""
    return as_format_version(path, 2)


def test_restart_set_of_format_version_2_is_still_read(tmp_path, tmp_path_factory):
    """A set written before the restart files carried the watchdog's baseline (format version 2)
    continues: the run ends bit for bit as the one that never stopped (the watchdog only reads
    the state), and info.txt says that the job's first step is not energy-checked."""
    ref = reference(tmp_path_factory, 1)
    params, out, newest = stopped_half_way(tmp_path)
    assert as_format_version_2(out / f"restart-{newest}.0") > 0  # it held watchdog records
    proc = run_gcturb(params, args=(1,))
    assert f"out/restart-{newest}.0 is of restart format version 2, which holds no watchdog baseline" in proc.stdout
    assert_same_snapshots(ref, out, SNAPSHOTS)
    assert (out / "energy.txt").read_text() == (ref / "energy.txt").read_text()


def test_restart_set_of_format_version_3_is_still_read(tmp_path, tmp_path_factory):
    """A set written before the state of individual steps and the du/dt rates were in the
    restart files (format version 3) continues a fixed-step run bit for bit (the rates are
    those of individual steps' half kicks only), the watchdog's baseline included (no note)."""
    ref = reference(tmp_path_factory, 1)
    params, out, newest = stopped_half_way(tmp_path)
    before = (out / f"restart-{newest}.0").stat().st_size
    as_format_version(out / f"restart-{newest}.0", 3)
    assert (out / f"restart-{newest}.0").stat().st_size < before  # it held version-4 records
    proc = run_gcturb(params, args=(1,))
    assert "format version" not in proc.stdout
    assert_same_snapshots(ref, out, SNAPSHOTS)
    assert (out / "energy.txt").read_text() == (ref / "energy.txt").read_text()


DRIVING = {"TurbEnergyIn": 0.01, "DensityDepenTurb": 1, "TurbCubeSize": 0.5, "TurbCubesX": 4, "TurbCubesY": 4,
           "TurbCubesZ": 4, "TurbLibraryCubes": 4, "TurbLibraryPoints": 16, "TurbKMax": 8,
           "TurbStepsBetweenInjections": 2}


# SPH's own state (the entropy set from u, the predicted v and A, the viscosity limiter's
# step) and the turbulence driver's cadence (sign, injection index, random draws) are in the
# restart files: a gas sphere run to 0.2 in one go and as 0.1 + a flag-1 restart, on one rank,
# ends bit for bit the same, and so do energy.txt (with the injected-energy total) and turb.txt.
# driven_cloud: isothermal, self-gravity, driven every 2 steps; hydro: adiabatic SPH (the
# entropy formulation), no gravity.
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
            # To 0.1, on to 0.2 and back to the sets of 0.1, as after a crash: the second flag-1
            # run logs the steps after 0.1 again, and the logs must hold them once.
            run_gcturb(write_parameters(d / "half.param", dict(values, TimeMax=0.1)), setup=setup)
            saved = {p.name: p.read_bytes() for p in (d / "out").glob("restart-*")}
            run_gcturb(params, setup=setup, args=(1,))
            for p in (d / "out").glob("restart-*"):
                p.unlink()
            for file_name, data in saved.items():
                (d / "out" / file_name).write_bytes(data)
            run_gcturb(params, setup=setup, args=(1,))
        else:
            run_gcturb(params, setup=setup)
        runs[name] = d / "out"
    with h5py.File(runs["whole"] / "snapshot_002.hdf5") as a, h5py.File(runs["restarted"] / "snapshot_002.hdf5") as b:
        assert a["Header"].attrs["Time"] == b["Header"].attrs["Time"] == pytest.approx(0.2)
        for field in ("Coordinates", "Velocities", "Density", "SmoothingLength", "InternalEnergy"):
            assert np.array_equal(a["PartType0"][field][:], b["PartType0"][field][:]), field
    # energy.txt too, with the cumulative injected energy (column 30) restored, not restarted at 0.
    energy = (runs["whole"] / "energy.txt").read_text()
    assert energy == (runs["restarted"] / "energy.txt").read_text()
    if extra:
        assert np.loadtxt(runs["whole"] / "energy.txt")[-1, 29] > 0
        turb = (runs["whole"] / "turb.txt").read_text()
        assert turb.count("\n") > 10 and turb == (runs["restarted"] / "turb.txt").read_text()


def test_logs_are_cut_back_to_the_restart_point(tmp_path):
    """A run that went on past its last restart set (here: set 2 of steps 2, taken after the
    later ones are removed) and is continued with flag 1 logs each step once: energy.txt,
    timings.txt and cpu.txt equal the uninterrupted run's line for line (cpu.txt in its step
    lines; its seconds differ), and info.txt says what was cut."""
    whole = setup_run(tmp_path / "whole", TimeMax=0.05)
    run_gcturb(whole)
    params = setup_run(tmp_path / "cut", TimeMax=0.05, CpuTimeBetRestartFile=1e-9)
    run_gcturb(write_parameters(tmp_path / "cut" / "short.param",
                                dict(COMMON, TimeMax=0.02, CpuTimeBetRestartFile=1e-9)))
    out = tmp_path / "cut" / "out"
    saved = {p.name: p.read_bytes() for p in out.glob("restart-*")}
    run_gcturb(params, args=(1,))  # steps 3 to 5 logged, then back to the set of step 2
    for p in out.glob("restart-*"):
        p.unlink()
    for name, data in saved.items():
        (out / name).write_bytes(data)
    proc = run_gcturb(params, args=(1,))
    assert "cut out/energy.txt back from" in proc.stdout
    ref = tmp_path / "whole" / "out"
    for log in ("energy.txt", "timings.txt"):
        assert (out / log).read_text() == (ref / log).read_text(), log
    steps = [l for l in (out / "cpu.txt").read_text().splitlines() if l.startswith("Step")]
    assert steps == [l for l in (ref / "cpu.txt").read_text().splitlines() if l.startswith("Step")]
    assert (out / "info.txt").read_text().count("Begin Step 3,") == 1


KILL_PARAMETERS = dict(TimeMax=0.4, TimeBetSnapshot=0.1, CpuTimeBetRestartFile=1e-9)
KILL_POINTS = 10  # io::KillPoint: 0 before the write ... 9 after the old set is removed (rank 0)
RANK1_POINTS = 6  # the points rank 1 passes: up to the barrier after every file is in


def kill_plan(rng, whole_job, first_write):
    """GCTURB_TEST_RESTART_KILL (io/restart_set.hpp): the write of this job to die in, and the
    point of it where each rank dies; one rank only (the other then dies when mpirun ends the
    job, wherever it waits) or both, each at its own point."""
    write = int(rng.integers(first_write, 4))
    if whole_job:
        points = [int(rng.integers(0, KILL_POINTS)), int(rng.integers(0, RANK1_POINTS))]
    else:
        victim = int(rng.integers(0, 2))
        points = [-1, -1]
        points[victim] = int(rng.integers(0, KILL_POINTS if victim == 0 else RANK1_POINTS))
    return f"{write}:{points[0]},{points[1]}"


def kill_chain(directory, ref, seed, whole_job, kills):
    """One run killed `kills` times (seeded moments) and continued with flag 1 after each, then
    continued to TimeMax; returns the number of kills. Checks every restart and the end."""
    rng = np.random.default_rng(seed)
    params = setup_run(directory, **KILL_PARAMETERS)
    out = directory / "out"
    args, first_write, done = (), 2, 0
    while done < kills:
        plan = kill_plan(rng, whole_job, first_write)
        proc = run_gcturb(params, ranks=2, args=args, check=False, env={"GCTURB_TEST_RESTART_KILL": plan})
        if args:
            assert "restart from set" in proc.stdout, f"after kill {done} ({directory.name}), plan {plan}:\n" \
                                                      f"{proc.stdout[-1500:]}\n{proc.stderr[-1500:]}"
        if proc.returncode == 0:  # reached TimeMax before the planned write: check, start again
            break
        done += 1
        args, first_write = (1,), 1
    proc = run_gcturb(params, ranks=2, args=(1,))
    assert "restart from set" in proc.stdout
    assert_same_snapshots(ref, out, [f"snapshot_{n:03d}.hdf5" for n in range(5)])
    assert (out / "energy.txt").read_text() == (ref / "energy.txt").read_text()
    left = sorted(p.name for p in out.glob("restart-*"))
    assert len(left) == 6 and not any(".tmp-" in n for n in left), left
    return done


@pytest.mark.parametrize("whole_job", [False, True], ids=["one-rank", "all-ranks"])
def test_kill_during_restart_write_always_continues_bit_for_bit(tmp_path, tmp_path_factory, whole_job):
    """At least 20 kills (seeded) at moments inside the restart writes of a 2-rank run that
    writes a set at every step; after each, start flag 1 must find a complete set by itself
    (and is killed again in a later write). The run that finally reaches TimeMax must equal
    the run that never stopped in every field of every snapshot and in energy.txt, bit for
    bit, and leave no temporary or unfinished set behind. Exact comparisons: GravitySolver
    direct does not depend on the particle order (module docstring)."""
    ref = reference(tmp_path_factory, 2, **KILL_PARAMETERS)
    kills, chain = 0, 0
    while kills < 20:
        kills += kill_chain(tmp_path / f"chain{chain}", ref, 10 * whole_job + chain, whole_job, 10)
        chain += 1
