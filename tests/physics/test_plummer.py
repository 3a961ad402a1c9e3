"""A Plummer sphere of 4096 particles in virial equilibrium for 10 crossing times, with
direct-summation gravity and with the tree, each on 2 ranks.

Direct summation must not depend on the rank count: the force on a particle is summed over the
others in the order of their IDs whatever the decomposition, and every other step acts on one
particle at a time. The runs on 1 and 4 ranks cover the first 2 crossing times (~180 steps, in
which particles cross the whole sphere and so change rank; two snapshots) and must equal the
2-rank run there bit for bit; a difference of summation order shows at the first step already."""
import math

import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.plummer import plummer

N = 4096
CROSSING_TIME = 2 * math.sqrt(2)  # Henon units
CROSSINGS = 10
SOFTENING = 0.03                  # Plummer-equivalent, 1/30 of the virial radius
DT = 1 / 32                       # fixed: ~90 steps per crossing time
SNAPSHOT_EVERY = 2 * CROSSING_TIME
LONG_RANKS = 2                    # the CROSSINGS runs, direct summation and tree
SHORT_RANKS = (1, 4)              # direct summation over SHORT_CROSSINGS, against LONG_RANKS
SHORT_CROSSINGS = 2


def lagrangian_radii(pos, mass, fractions=(0.1, 0.5, 0.9)):
    centre = (pos * mass[:, None]).sum(axis=0) / mass.sum()
    r = np.sort(np.linalg.norm(pos - centre, axis=1))
    cumulative = np.arange(1, len(r) + 1) / len(r)
    return np.interp(fractions, cumulative, r)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    results = {}
    pos, vel, mass = plummer(N, seed=7)
    for run in ("direct", "tree", *SHORT_RANKS):
        d = tmp_path_factory.mktemp(f"plummer_{run}")
        write_ics(d / "ics", pos, vel, mass)
        t_max = CROSSINGS * CROSSING_TIME
        if run in SHORT_RANKS:  # a whole number of steps, so that it ends on the step that
            t_max = math.ceil(SHORT_CROSSINGS * CROSSING_TIME / DT) * DT  # writes the last snapshot
        params = write_parameters(d / "plummer.param", {
            "InitCondFile": "ics.hdf5", "TimeMax": repr(t_max),
            "MaxSizeTimestep": repr(DT), "MinSizeTimestep": repr(DT),
            "TimeBetSnapshot": repr(SNAPSHOT_EVERY), "TimeOfFirstSnapshot": 0.0,
            "TimeBetStatistics": repr(CROSSING_TIME / 4),
            "SofteningHalo": SOFTENING,
            "GravitySolver": "tree" if run == "tree" else "direct",
        })
        run_gcturb(params, ranks=run if run in SHORT_RANKS else LONG_RANKS)
        snaps = []
        for path in sorted((d / "out").glob("snapshot_*.hdf5")):
            with h5py.File(path) as f:
                order = np.argsort(f["PartType1/ParticleIDs"][:])
                snaps.append((f["Header"].attrs["Time"], f["PartType1/Coordinates"][:][order],
                              f["PartType1/Velocities"][:][order], f["PartType1/Masses"][:][order]))
        results[run] = (snaps, np.loadtxt(d / "out/energy.txt"))
    return results


@pytest.mark.parametrize("run", ["direct", "tree"])
def test_virial_equilibrium(runs, run):
    _, energy = runs[run]
    kinetic, potential = energy[:, 3], energy[:, 2]
    ratio = 2 * kinetic / np.abs(potential)
    print(f"2K/|W| over {CROSSINGS} crossing times: min {ratio.min():.4f}, max {ratio.max():.4f}")
    assert energy[-1, 0] == pytest.approx(CROSSINGS * CROSSING_TIME)
    assert np.abs(ratio - 1).max() < 0.05
    total = kinetic + potential
    print(f"relative energy change: {np.abs(total / total[0] - 1).max():.3g}")
    assert np.abs(total / total[0] - 1).max() < 5e-3


@pytest.mark.parametrize("run", ["direct", "tree"])
def test_lagrangian_radii_steady(runs, run):
    snaps, _ = runs[run]
    assert len(snaps) == int(CROSSINGS * CROSSING_TIME / SNAPSHOT_EVERY) + 1
    initial = lagrangian_radii(snaps[0][1], snaps[0][3])
    worst = 0.0
    for time, pos, _, mass in snaps[1:]:
        change = lagrangian_radii(pos, mass) / initial - 1
        print(f"t = {time:7.3f}: 10/50/90% radii change {np.round(change, 4)}")
        worst = max(worst, np.abs(change).max())
    # Two-body relaxation at N = 4096 takes ~60 crossing times; 10 of them move the
    # Lagrangian radii by a few per cent at most (sampling noise of the 10% radius is ~3%).
    assert worst < 0.08


def test_rank_counts_agree_bit_for_bit(runs):
    reference, _ = runs["direct"]
    for ranks in SHORT_RANKS:
        snaps, _ = runs[ranks]
        assert len(snaps) == int(SHORT_CROSSINGS * CROSSING_TIME / SNAPSHOT_EVERY) + 1
        for (t0, p0, v0, _), (t1, p1, v1, _) in zip(reference, snaps):
            assert t0 == t1
            assert np.array_equal(p0, p1), f"positions at t = {t0} differ between {LONG_RANKS} and {ranks} ranks"
            assert np.array_equal(v0, v1), f"velocities at t = {t0} differ between {LONG_RANKS} and {ranks} ranks"
