"""Results do not depend on the thread count (docs/architecture.md, "Threads within a rank"):
the CMZ scene (SETUP=cmz: the Zhao bar in its rotating frame, P_ext, the gas softening from h,
the driving) at 20,000 particles, above the length from which the integrator's and the force
pipeline's loops over particles run on the threads (kThreadedLoopFrom, src/core/threads.hpp),
with individual steps, the limiter and an injection every 2 kyr, 64 kyr from the ICs:
1, 2 and 3 threads give the same snapshots bit for bit (every dataset, in double precision),
the same timebins.txt, energy.txt and turb.txt. A thread that drops the last particle of its
range of the injection's interpolation is caught here (tests/mutation, kick-threads-drop-
range-end).

The run has steps with a few particles active, steps with a tenth, and full ones (asserted),
so the loops over the active set and the forces kept by the inactive are both exercised."""
import subprocess
from pathlib import Path

import numpy as np
import pytest

from support import binary, read_parameters, run_gcturb, write_parameters
from test_rank_count_invariance import differing  # snapshots 000-002, every dataset

ROOT = Path(__file__).resolve().parents[2]
KYR = 0.001022712  # code time units (0.9778 Myr)


def run(d, threads):
    values = read_parameters(ROOT / "paramfiles/cmz/cmz_fiducial_quick.param")
    values.update({"InitCondFile": "../ics.hdf5", "OutputDir": "out", "IndividualTimesteps": 1,
                   "TimestepLimiter": 1, "MaxSizeTimestep": repr(16 * KYR), "MinSizeTimestep": repr(KYR / 16),
                   "NoStopBelowMinTimestep": 1, "SourceTimestep": repr(KYR), "TimeMax": repr(64 * KYR),
                   "TimeBetSnapshot": repr(32 * KYR), "TimeBetStatistics": repr(64 * KYR),
                   "TurbLibraryPoints": 16, "TurbKMax": 16, "OutputInDoublePrecision": 1})
    d.mkdir()
    run_gcturb(write_parameters(d / "run.param", values), setup="cmz", env={"OMP_NUM_THREADS": str(threads)},
               timeout=600)
    return d / "out"


@pytest.fixture(scope="module")
def one_thread(tmp_path_factory):
    root = tmp_path_factory.mktemp("threads")
    subprocess.run([str(binary("cmz", "gcturb-ics")), "cmz", "--scale", "0.02", "-o", str(root / "ics.hdf5")],
                   check=True, capture_output=True)
    out = run(root / "t1", 1)
    fractions = [float(line.split("(")[1].split(")")[0]) for line in (out / "timings.txt").read_text().splitlines()
                 if line.startswith("bins:")]
    assert min(fractions) < 0.01 and any(0.05 < f < 0.5 for f in fractions) and max(fractions) == 1, fractions
    assert len(np.loadtxt(out / "turb.txt", ndmin=2)) >= 30, "the driving should have kicked every 2 kyr"
    return root, out


@pytest.mark.parametrize("threads", [2, 3])
def test_same_bits_on_any_thread_count(one_thread, threads):
    root, reference = one_thread
    out = run(root / f"t{threads}", threads)
    assert differing(reference, out) == []
    for name in ("timebins.txt", "energy.txt", "turb.txt"):
        assert (out / name).read_text() == (reference / name).read_text(), name
