"""RankCountInvariant 1 (docs/architecture.md, "Results independent of the rank count"): a
driven, self-gravitating SPH run with the tree gives the same snapshots bit for bit on 1, 2, 3
and 4 ranks and with 1 or 2 threads, and a restart set written on 2 ranks continues on 3
ranks to the same bits.

The run: SETUP=driven_cloud (isothermal SPH, tree gravity with Gadget-2's relative
criterion after the first step, the turbulence driving with F = sqrt(G rho) and the exact
amplitude solve, TreeRemoveNetForce 1), 400 gas particles in a sphere of radius 1
concentrated to the centre (rho ~ 1/r) with Gaussian velocities of dispersion 1 (shocks, at
least two time bins occupied), IndividualTimesteps 1 with the limiter, MaxSizeTimestep 0.01
to TimeMax 1.8: 200 steps or more, 90 injections (every 2 x SourceTimestep 0.01); snapshots at 0, 0.9 and 1.8, in double
precision. Every dataset of every snapshot is compared exactly,
and timebins.txt (the bins' occupation at every step) too; the energy log's sums
(diagnostics, plain MPI sums) are not compared.

Without RankCountInvariant the same runs differ after the first step (the tree's essential
trees and the SPH sums depend on the rank count: densities differ by up to 9e-16 relative
after one step), and chaos amplifies that: test_without_it_rank_counts_differ shows that the comparison can
fail. The last test runs the CMZ scene itself on 1 and 3 ranks."""
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

import test_restart_individual_timesteps
from support import binary, read_parameters, run_gcturb, write_parameters

DRIVING = {"TurbEnergyIn": 0.01, "DensityDepenTurb": 1, "TurbCubeSize": 0.5, "TurbCubesX": 4, "TurbCubesY": 4,
           "TurbCubesZ": 4, "TurbLibraryCubes": 4, "TurbLibraryPoints": 16, "TurbKMax": 8,
           "TurbStepsBetweenInjections": 2, "TurbRemoveCubeMean": 1}
RUN = {"InitCondFile": "ics.hdf5", "SofteningGas": 0.02, "DesNumNgb": 32, "MaxSizeTimestep": 0.01,
       "MinSizeTimestep": 1e-7, "IndividualTimesteps": 1, "TimestepLimiter": 1, "TimeMax": 1.8,
       "TimeBetSnapshot": 0.9, "OutputInDoublePrecision": 1, "GravitySolver": "tree", "RankCountInvariant": 1,
       "CpuTimeBetRestartFile": 1e-9, "SourceTimestep": 0.01, **DRIVING}
SNAPSHOTS = [f"snapshot_{n:03d}.hdf5" for n in range(3)]
ROOT = Path(__file__).resolve().parents[2]


def write_gas(d):
    test_restart_individual_timesteps.write_gas(d, n=400, seed=8)


def run(d, ranks, values=RUN, env=None, args=(), check=True):
    if not d.exists():
        d.mkdir(parents=True)
        write_gas(d)
    params = write_parameters(d / "run.param", values)
    return run_gcturb(params, ranks=ranks, setup="driven_cloud", env=env, args=args, check=check, timeout=600)


def particles(path):
    with h5py.File(path) as f:
        g = f["PartType0"]
        order = np.argsort(g["ParticleIDs"][:])
        return {k: g[k][:][order] for k in g}


def differing(ref, out):
    """The datasets of the snapshots that differ between two output directories."""
    bad = []
    for name in SNAPSHOTS:
        a, b = particles(ref / name), particles(out / name)
        bad += [f"{name}: {k}" for k in a if not np.array_equal(a[k], b[k])]
    return bad


def bins(out):
    return (out / "timebins.txt").read_text()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("one_rank") / "run"
    run(d, 1, env={"OMP_NUM_THREADS": "1"})
    out = d / "out"
    steps = (out / "timings.txt").read_text().count("Step=")
    assert steps >= 200, f"{steps} steps"
    assert sum(line.split()[2] != "0" for line in bins(out).splitlines()) > 20, "the small bin should be used"
    assert len(np.loadtxt(out / "turb.txt", ndmin=2)) > 10, "the driving should have kicked"
    return out


@pytest.mark.parametrize("ranks,threads", [(1, 2), (2, 1), (3, 1), (4, 1)])
def test_same_bits_on_any_rank_count(reference, tmp_path, ranks, threads):
    run(tmp_path / "run", ranks, env={"OMP_NUM_THREADS": str(threads)})
    out = tmp_path / "run" / "out"
    assert differing(reference, out) == []
    assert bins(out) == bins(reference)


def test_restart_from_2_ranks_on_3(reference, tmp_path):
    d = tmp_path / "run"
    proc = run(d, 2, env={"GCTURB_TEST_RESTART_KILL": "150:0,0"}, check=False)
    assert proc.returncode != 0, "the run should have been killed at restart write 150"
    run(d, 3, args=(1,))
    out = d / "out"
    assert "written by 2 ranks; they are redistributed over 3" in (out / "info.txt").read_text()
    assert differing(reference, out) == []


def test_without_it_rank_counts_differ(reference, tmp_path):
    run(tmp_path / "run", 2, values=dict(RUN, RankCountInvariant=0))
    assert differing(reference, tmp_path / "run" / "out") != []


def test_cmz_scene_same_bits_on_1_and_3_ranks(tmp_path):
    """The CMZ scene (SETUP=cmz: the Zhao bar in its rotating frame, P_ext, the gas softening
    from h, the driving on 64^3 cubes; paramfiles/cmz/cmz_fiducial_quick.param) at 3000
    particles (gcturb-ics cmz --scale 0.003), 50 fixed steps: the same bits on 1 and 3 ranks."""
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--scale", "0.003", "-o", str(tmp_path / "ics.hdf5")],
                   check=True, capture_output=True)
    values = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    dt = float(values["MaxSizeTimestep"])
    values.update({"InitCondFile": "ics.hdf5", "OutputDir": "out", "TimeMax": repr(50 * dt),
                   "TimeBetSnapshot": repr(25 * dt), "TimeBetStatistics": repr(50 * dt), "TurbLibraryPoints": 16,
                   "TurbKMax": 16, "OutputInDoublePrecision": 1, "RankCountInvariant": 1})
    outs = []
    for ranks in (1, 3):
        d = tmp_path / f"r{ranks}"
        d.mkdir()
        (d / "ics.hdf5").symlink_to(tmp_path / "ics.hdf5")
        run_gcturb(write_parameters(d / "run.param", values), ranks=ranks, setup="cmz", timeout=600)
        outs.append(d / "out")
    assert len(np.loadtxt(outs[0] / "turb.txt", ndmin=2)) == 25
    assert differing(*outs) == []
