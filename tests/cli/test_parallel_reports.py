"""What a run reports about its parallel layout: timings.txt's work-load balance (the largest
rank's share of the step's gravity interactions and SPH pairs over the mean), the note when
a rank's threads must share fewer cores than there are threads, and the communication counts
of bench/comm/comm_count.c per phase (docs/architecture.md, "Communication per step").

The CMZ scene (SETUP=cmz) at 5,000 particles, 4 fixed steps of 1 kyr, on 1 and 2 ranks."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from support import binary, read_parameters, run_gcturb, write_parameters

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench" / "comm"))
from run import PHASES, counted_mpirun, read_balances, read_counts  # noqa: E402

KYR = 0.001022712  # code time units
STEPS = 4


def parameters(d, ics):
    values = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    values.update({"InitCondFile": str(ics), "OutputDir": "out", "TimeMax": repr(STEPS * KYR),
                   "TimeBetSnapshot": repr(100 * KYR), "TimeOfFirstSnapshot": repr(100 * KYR),
                   "TimeBetStatistics": repr(100 * KYR), "TurbLibraryPoints": 16, "TurbKMax": 16})
    d.mkdir()
    return write_parameters(d / "run.param", values)


@pytest.fixture(scope="module")
def ics(tmp_path_factory):
    root = tmp_path_factory.mktemp("parallel")
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--scale", "0.005", "-o", str(root / "ics.hdf5")],
                   check=True, capture_output=True)
    return root / "ics.hdf5"


def balances(out):
    values = read_balances(out / "timings.txt")  # raises on a line not of the form G  SPH pairs S
    assert sorted(values) == list(range(1, STEPS + 1)), values
    return [values[s] for s in sorted(values)]


@pytest.fixture(scope="module")
def two_ranks(ics):
    """The run on 2 ranks with the counting library preloaded: its OutputDir and counts."""
    d = ics.parent / "np2"
    params = parameters(d, ics)
    cmd = counted_mpirun(2, d / "comm") + [str(binary("cmz")), str(params)]
    proc = subprocess.run(cmd, cwd=d, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    return d / "out", [read_counts(d / f"comm.{r}.txt") for r in range(2)]


def test_work_load_balance_is_one_on_one_rank(ics, tmp_path):
    run_gcturb(parameters(tmp_path / "np1", ics), setup="cmz", env={"OMP_NUM_THREADS": "1"})
    assert balances(tmp_path / "np1" / "out") == [(1.0, 1.0)] * STEPS


def test_work_load_balance_of_two_ranks_is_measured(two_ranks):
    # The decomposition balances the gravity cost; neither count comes out exactly equal on
    # the two ranks (timings.txt wrote 1 on every rank count before it was measured).
    for gravity, sph in balances(two_ranks[0]):
        assert 1 < gravity < 1.3 and 1 < sph < 1.5, (gravity, sph)


def test_counts_every_step_with_sent_equal_to_received_per_phase(two_ranks):
    _, counts = two_ranks
    assert [sorted(c) for c in counts] == [list(range(1, STEPS + 1))] * 2
    last = [c[STEPS][1] for c in counts]
    for phase in PHASES:  # logical traffic: every byte sent to another rank is received by it
        sent = sum(c[phase]["sent"] for c in last)
        received = sum(c[phase]["received"] for c in last)
        assert sent == received, (phase, sent, received)
    # The phases that move data on 2 ranks: each step's domain update, SPH halo and tree import.
    first, final = (c[1][1] for c in counts), (c[STEPS][1] for c in counts)
    for a, b in zip(first, final):
        for phase in ("domain", "halo", "tree"):
            assert b[phase]["received"] > a[phase]["received"] > 0, phase
        assert b["pm"]["calls"] == 0  # no mesh in the cmz build


@pytest.mark.skipif(shutil.which("taskset") is None, reason="needs taskset (util-linux)")
def test_threads_beyond_the_cores_of_the_affinity_are_noted(ics, tmp_path):
    params = parameters(tmp_path / "one_core", ics)
    for threads, noted in (("2", True), ("1", False)):
        cmd = ["taskset", "-c", "0", str(binary("cmz")), str(params)]
        proc = subprocess.run(cmd, cwd=params.parent, capture_output=True, text=True, timeout=600,
                              env={**os.environ, "OMP_NUM_THREADS": threads})
        assert proc.returncode == 0, proc.stderr[-3000:]
        info = (params.parent / "out" / "info.txt").read_text()
        assert f"running on 1 MPI ranks x {threads} thread" in info
        assert ("may run on only 1 core" in info) == noted, info
        assert ("--bind-to none" in proc.stdout + proc.stderr) == noted
        shutil.rmtree(params.parent / "out")


def test_counts_of_calls_with_known_parts(tmp_path):
    # tests/cli/comm_count_probe.c on 3 ranks: the parts for the rank itself are not traffic.
    probe = tmp_path / "probe"
    subprocess.run(["mpicc", "-O1", "-o", str(probe), str(Path(__file__).with_name("comm_count_probe.c"))], check=True)
    ranks = 3
    cmd = counted_mpirun(ranks, tmp_path / "comm") + [str(probe)]
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)
    for r in range(ranks):
        counts = read_counts(tmp_path / f"comm.{r}.txt")[1][1]
        others = [s for s in range(ranks) if s != r]
        assert counts["halo"]["sent"] == 4 * 10 * (r + 1) * (ranks - 1)
        assert counts["halo"]["received"] == sum(4 * 10 * (s + 1) for s in others)
        assert counts["halo"]["messages"] == ranks - 1 and counts["halo"]["calls"] == 1
        assert counts["tree"]["sent"] == 8 * (r + 1) * (ranks - 1)
        assert counts["tree"]["received"] == sum(8 * (s + 1) for s in others)
        assert counts["domain"]["sent"] == (4 * 7 * (ranks - 1) if r == 0 else 0)
        assert counts["domain"]["received"] == (0 if r == 0 else 4 * 7)
        assert counts["other"]["calls"] == 0
