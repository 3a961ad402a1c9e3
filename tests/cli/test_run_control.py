"""How a run starts, stops and what it writes (files and time integration): parameter errors,
start flags, IC errors, TimeMax = TimeBegin, fixed steps taken exactly, output times, the log
files."""
import time

import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.plummer import plummer
from analysis import snapshot


def small_ics(directory, n=64, fmt=3, seed=3):
    """A small Plummer sphere as ICs in `directory`; returns (InitCondFile, pos, vel, mass)."""
    pos, vel, mass = plummer(n, seed=seed)
    return (write_ics(directory / "ics", pos, vel, mass, fmt=fmt), pos, vel, mass)


def test_typo_in_a_key_fails_before_any_work_naming_file_line_key(tmp_path):
    # The ICs named do not exist: the run must stop on the parameter file before it looks at
    # them. (How fast it stops is measured, not asserted: this machine's load decides how
    # long MPI takes to start; the closing note quotes the time on an idle machine.)
    params = write_parameters(tmp_path / "typo.param", {"InitCondFile": "no-such-ics.hdf5", "TimeMaxx": 2.0},
                              drop=("TimeMax",))
    start = time.monotonic()
    proc = run_gcturb(params, check=False)
    print(f"refused in {time.monotonic() - start:.2f} s (wall, including MPI start-up)")
    assert proc.returncode != 0
    line = next(i for i, l in enumerate(params.read_text().splitlines(), 1) if l.startswith("TimeMaxx"))
    assert f"typo.param:{line}: TimeMaxx: unknown key (did you mean TimeMax?)" in proc.stderr, proc.stderr
    assert "no-such-ics" not in proc.stderr
    assert not (tmp_path / "out").exists(), "a failed parameter check must write nothing into OutputDir"


def test_typo_under_mpirun_reports_once(tmp_path):
    params = write_parameters(tmp_path / "typo.param", {"ErrTolIntAcuracy": 0.02})
    proc = run_gcturb(params, ranks=2, check=False)
    assert proc.returncode != 0
    assert proc.stderr.count("ErrTolIntAcuracy") >= 1
    assert proc.stderr.count("gcturb: error") == 1, proc.stderr


@pytest.mark.parametrize("args", [("3",), ("1", "5"), ("2", "x")])
def test_unknown_start_flags_are_refused_clearly(tmp_path, args):
    # Flags 1 and 2 themselves: tests/cli/test_restart.py.
    small_ics(tmp_path)
    params = write_parameters(tmp_path / "run.param", {"InitCondFile": "ics.hdf5"})
    proc = run_gcturb(params, args=args, check=False)
    assert proc.returncode != 0
    assert "unknown start flag" in proc.stderr or "too many arguments" in proc.stderr or \
        "is not a number" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


def test_bad_ic_is_refused_and_nothing_written(tmp_path):
    pos, vel, mass = plummer(32, seed=1)
    pos[5, 1] = np.nan
    write_ics(tmp_path / "ics", pos, vel, mass)
    params = write_parameters(tmp_path / "run.param", {"InitCondFile": "ics.hdf5"})
    proc = run_gcturb(params, check=False)
    assert proc.returncode != 0
    assert "ics.hdf5" in proc.stderr and "finite" in proc.stderr.lower(), proc.stderr
    assert not (tmp_path / "out").exists()


def test_truncated_format1_ic_is_refused(tmp_path):
    small_ics(tmp_path, fmt=1)
    data = (tmp_path / "ics").read_bytes()
    (tmp_path / "ics").write_bytes(data[: len(data) - 100])
    params = write_parameters(tmp_path / "run.param", {"InitCondFile": "ics", "ICFormat": 1})
    proc = run_gcturb(params, check=False)
    assert proc.returncode != 0
    assert "ics" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


def test_time_max_equal_to_begin_computes_forces_once_and_writes_that_snapshot(tmp_path):
    _, pos, vel, mass = small_ics(tmp_path, n=100)
    params = write_parameters(tmp_path / "run.param", {
        "InitCondFile": "ics.hdf5", "TimeBegin": 0.5, "TimeMax": 0.5, "TimeOfFirstSnapshot": 0.5,
        "SofteningHalo": 0.05, "OutputAcceleration": 1, "OutputPotential": 1, "GravitySolver": "direct"})
    run_gcturb(params)
    snaps = sorted((tmp_path / "out").glob("snapshot_*"))
    assert [s.name for s in snaps] == ["snapshot_000.hdf5"]
    with h5py.File(snaps[0]) as f:
        assert f["Header"].attrs["Time"] == 0.5
        ids = f["PartType1/ParticleIDs"][:]
        acc = f["PartType1/Acceleration"][:]
        phi = f["PartType1/Potential"][:]
    # Compare with an independent direct sum (Plummer softening differs from the spline only
    # inside h = 2.8 epsilon; these particles are far apart except a few pairs: use the spline).
    order = np.argsort(ids)
    ref_acc, ref_phi = spline_direct_sum(pos, mass, 2.8 * 0.05)
    got = acc[order]
    err = np.linalg.norm(got - ref_acc, axis=1) / np.linalg.norm(ref_acc, axis=1)
    assert err.max() < 1e-6
    assert np.allclose(phi[order], ref_phi, rtol=1e-6)


def spline_direct_sum(pos, mass, h):
    """Gadget-2's spline-softened forces and potentials (G = 1), written out independently."""
    n = len(mass)
    acc = np.zeros((n, 3))
    phi = np.zeros(n)
    for i in range(n):
        d = pos[i] - pos
        r = np.linalg.norm(d, axis=1)
        r[i] = h  # the self term, removed below; keeps the formulas finite
        u = r / h
        g = np.where(r >= h, 1 / r**3,
                     np.where(u < 0.5, (32 / 3 + u * u * (32 * u - 38.4)) / h**3,
                              (64 / 3 - 48 * u + 38.4 * u * u - 32 / 3 * u**3 - 1 / 15 / u**3) / h**3))
        w = np.where(r >= h, 1 / r,
                     np.where(u < 0.5, -(-2.8 + u * u * (16 / 3 + u * u * (6.4 * u - 9.6))) / h,
                              -(-3.2 + 1 / 15 / u + u * u * (32 / 3 + u * (-16 + u * (9.6 - 32 / 15 * u)))) / h))
        g[i] = 0
        acc[i] = -(mass[:, None] * g[:, None] * d).sum(axis=0)
        phi[i] = -(mass * w)[np.arange(n) != i].sum()
    return acc, phi


def test_fixed_step_is_exactly_the_given_value(tmp_path):
    small_ics(tmp_path)
    # The thesis's case: TimeMax 100 with 1e-3 steps, which its Gadget-2 rounded to 7.63e-4.
    # Here: TimeMax 0.1 with 1e-3 (100 steps; a power-of-two timeline would also round it).
    params = write_parameters(tmp_path / "run.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": 0.1, "MaxSizeTimestep": 0.001, "MinSizeTimestep": 0.001,
        "TimeBetSnapshot": 0.05, "TimeOfFirstSnapshot": 0.0, "SofteningHalo": 0.05})
    run_gcturb(params)
    info = (tmp_path / "out/info.txt").read_text()
    steps = [l for l in info.splitlines() if l.startswith("Begin Step")]
    assert len(steps) == 100
    dts = [float(l.split("Systemstep:")[1]) for l in steps]
    assert all(abs(dt - 0.001) < 1e-15 for dt in dts), set(dts)
    assert "fixed time step 0.001" in info
    times = []
    for s in sorted((tmp_path / "out").glob("snapshot_*.hdf5")):
        with h5py.File(s) as f:
            times.append(f["Header"].attrs["Time"])
    assert times == pytest.approx([0.0, 0.05, 0.1], abs=1e-14)


def test_adaptive_steps_end_on_output_times(tmp_path):
    small_ics(tmp_path)
    params = write_parameters(tmp_path / "run.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": 0.3, "MaxSizeTimestep": 0.02, "MinSizeTimestep": 0.0,
        "TimeBetSnapshot": 0.07, "TimeOfFirstSnapshot": 0.01, "SofteningHalo": 0.05})
    run_gcturb(params)
    times = []
    for s in sorted((tmp_path / "out").glob("snapshot_*.hdf5")):
        with h5py.File(s) as f:
            times.append(f["Header"].attrs["Time"])
    assert times == pytest.approx([0.01, 0.08, 0.15, 0.22, 0.29], abs=1e-12)


def test_output_list(tmp_path):
    small_ics(tmp_path)
    (tmp_path / "outputs.txt").write_text("0.0\n0.013 % comment\n0.05\n0.5\n")
    params = write_parameters(tmp_path / "run.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": 0.1, "OutputListOn": 1, "OutputListFilename": "outputs.txt",
        "MaxSizeTimestep": 0.01, "MinSizeTimestep": 0.0, "SofteningHalo": 0.05})
    run_gcturb(params)
    names = sorted(p.name for p in (tmp_path / "out").glob("snapshot_*"))
    assert names == ["snapshot_000.hdf5", "snapshot_001.hdf5", "snapshot_002.hdf5"]


def test_logs_and_used_values_are_written(tmp_path):
    small_ics(tmp_path)
    params = write_parameters(tmp_path / "run.param", {"InitCondFile": "ics.hdf5", "TimeMax": 0.05,
                                                       "SofteningHalo": 0.05, "EnergyFile": "energies.txt"})
    proc = run_gcturb(params)
    out = tmp_path / "out"
    for name in ("info.txt", "energies.txt", "timings.txt", "cpu.txt", "parameters-usedvalues"):
        assert (out / name).stat().st_size > 0, name
    used = (out / "parameters-usedvalues").read_text()
    assert "ErrTolForceAcc" in used and "energies.txt" in used  # defaults filled in, values as given
    assert "s/step" in proc.stdout and "to TimeMax" in proc.stdout
    assert not list(out.glob("*tmp*")), "no temporary file is left behind"


def test_snapshots_are_the_same_in_one_or_three_files_and_any_rank_count(tmp_path):
    small_ics(tmp_path, n=300)
    results = {}
    for files, ranks in ((1, 1), (3, 2)):
        d = tmp_path / f"f{files}"
        d.mkdir()
        (d / "ics.hdf5").write_bytes((tmp_path / "ics.hdf5").read_bytes())
        params = write_parameters(d / "run.param", {
            "InitCondFile": "ics.hdf5", "TimeMax": 0.05, "TimeBetSnapshot": 0.05, "SofteningHalo": 0.05,
            "NumFilesPerSnapshot": files, "GravitySolver": "direct"})
        run_gcturb(params, ranks=ranks)
        results[files] = snapshot.read_snapshot(str(d / "out/snapshot_001"))[1]
    one, three = results[1], results[3]
    o1 = np.argsort(one[1]["ParticleIDs"])
    o3 = np.argsort(three[1]["ParticleIDs"])
    assert np.array_equal(one[1]["Coordinates"][o1], three[1]["Coordinates"][o3])
