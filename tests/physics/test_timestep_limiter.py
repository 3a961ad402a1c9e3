"""The time-step limiter of individual steps (TimestepLimiter 1, src/run/timestep_limiter.cpp):
Saitoh & Makino (2009), no gas particle's step more than 4 times its SPH neighbours'
smallest, with the wake-up of Durier & Dalla Vecchia (2012).

The Sedov blast of tests/physics/test_sedov.py on a 16^3 lattice, 2 ranks, snapshots at
t = 0.03 and 0.06, MaxSizeTimestep 0.06: the cold ambient gas (u = 1e-6, Courant step ~10)
sits in the largest bin, which the snapshots cut to 0.03, and the shock runs into it. With
MaxSizeTimestep 0.001 (the example's) the cap keeps the ambient gas in a small bin, and
individual steps without the limiter are already within 0.12% of the global step: no test.
Against the global adaptive step on the same criteria, R_half (ics.hydro_tests.shock_radius):
- limiter: within 1% at both times (measured +0.04%, -0.03%), the total energy to 1% (the
  Sedov test's tolerance; measured 0.29%, global 0.20%);
- TimestepLimiter 0: R_half -1.0%, +1.44% and the energy 10.4%: it must fail both (at 20^3
  the radii are -4.5%, +8.6%, at 24^3 -4.0%, +14%; 16^3 keeps the test at ~25 s).

Then the wake-up's kick correction, the bins on 1 and 2 ranks and the bins' log lines
(timings.txt, timebins.txt; docs/formats.md), on the same blast in warm gas with a pressure
gradient, so that the woken gas is accelerating (below).
"""
import numpy as np
import pytest

from support import ROOT, read_parameters, run_gcturb, write_parameters
from ics import hydro_tests
from analysis import snapshot
from test_sedov import energy_change, run_sedov

TIMES = (0.03, 0.06)
SEDOV = {"MaxSizeTimestep": 0.06}
RADIUS_TOLERANCE = 0.01
ENERGY_TOLERANCE = 0.01


@pytest.fixture(scope="module")
def blasts(tmp_path_factory):
    out = {}
    for name, extra in (("global", {}), ("limiter", {"IndividualTimesteps": 1}),
                        ("no_limiter", {"IndividualTimesteps": 1, "TimestepLimiter": 0})):
        results, energy, _ = run_sedov(tmp_path_factory.mktemp(f"sedov_{name}"), 16, ranks=2, times=TIMES,
                                       extra={**SEDOV, **extra})
        out[name] = dict(radii=[r["half_radius"] for r in results], times=[round(r["time"], 6) for r in results],
                         energy=energy_change(energy)[1])
    return out


def radius_errors(blasts, name):
    return [r / g - 1 for r, g in zip(blasts[name]["radii"], blasts["global"]["radii"])]


def test_limiter_keeps_the_shock_of_the_global_step(blasts):
    errors = radius_errors(blasts, "limiter")
    print(f"R_half vs global: limiter {[f'{e:+.2%}' for e in errors]}, "
          f"without {[f'{e:+.2%}' for e in radius_errors(blasts, 'no_limiter')]}; energy: global "
          f"{blasts['global']['energy']:.3g}, limiter {blasts['limiter']['energy']:.3g}, "
          f"without {blasts['no_limiter']['energy']:.3g}")
    assert blasts["limiter"]["times"] == list(TIMES) == blasts["global"]["times"]
    assert max(abs(e) for e in errors) < RADIUS_TOLERANCE
    assert blasts["limiter"]["energy"] < ENERGY_TOLERANCE


def test_without_limiter_the_same_criteria_fail(blasts):
    # the setup is one where the limiter matters: the same two criteria fail without it
    assert max(abs(e) for e in radius_errors(blasts, "no_limiter")) > RADIUS_TOLERANCE
    assert blasts["no_limiter"]["energy"] > ENERGY_TOLERANCE


# --- Wake-ups of accelerating gas ------------------------------------------------------------
# The blast in warm gas, u = 0.03 (1 + 0.5 sin 2 pi x) (a pressure gradient along x, whose
# acceleration the woken gas carries; c ~ 0.15, Courant steps ~0.1, so the ambient gas sits
# in the largest bin until the shock wakes it), 16^3 lattice, MaxSizeTimestep 0.03, the blast
# moved to (0.6, 0.6, 0.6), 0.1 off the plane where the 2 ranks' domains meet, so that the
# gas near that plane has its neighbours nearer the blast on the other rank.
# - Total momentum |sum m v|_max / sum m |v| at t = 0.03, 0.06: the global step keeps it to
#   round-off (2e-16); individual steps do not, as the forces of a pair act at the two
#   particles' own times (measured 4.2e-6, 1.5e-6; without the limiter 1.6e-4). A wake-up
#   without the kick correction keeps the opening half kick of the long step: 3.5e-5,
#   3.8e-5. Tolerance 1.2e-5, a factor 3 from both.
# - 1 and 2 ranks: the same active counts every step (the bins the limiter chose agree) and
#   the same final state to round-off (measured 9e-15 in v; 1e-10 as for the Sod tube on 2
#   ranks in test_individual_timesteps.py). The limiter that leaves out the pairs with
#   imported neighbours, or does not send their bounds back to the owners, gives other
#   active counts and v off by 0.011.
# - 1 rank with 1 and 2 threads: the same bins and state bit for bit (the limiter's pairs are
#   split over the threads).
MOMENTUM_TOLERANCE = 1.2e-5


def run_warm_blast(d, ranks, extra=None, threads=1):
    ics = hydro_tests.sedov_ics(16)
    ics["u"] += 0.03 * (1 + 0.5 * np.sin(2 * np.pi * ics["pos"][:, 0]))
    ics["pos"] = (ics["pos"] + 0.1) % 1.0  # the blast at (0.6, 0.6, 0.6): off the ranks' boundary
    hydro_tests.write_gas(d / "sedov_ics", ics, box=1.0)
    params = read_parameters(ROOT / "paramfiles/examples/sedov.param")
    params.update(InitCondFile="sedov_ics.hdf5", OutputDir="out", TimeMax=0.06, TimeOfFirstSnapshot=0.03,
                  TimeBetSnapshot=0.03, MaxSizeTimestep=0.03, IndividualTimesteps=1, **(extra or {}))
    run_gcturb(write_parameters(d / "sedov.param", params), ranks=ranks, setup="hydro",
               env={"OMP_NUM_THREADS": str(threads)})
    momentum, final = [], None
    for path in sorted((d / "out").glob("snapshot_*.hdf5")):
        _, parts = snapshot.read_snapshot(str(path))
        gas = parts[0]
        p = gas["Masses"][:, None] * gas["Velocities"]
        momentum.append(float(np.abs(p.sum(axis=0)).max() / np.abs(p).sum()))
        final = gas
    lines = (d / "out/timings.txt").read_text().splitlines()
    forces = [int(line.split()[1]) for line in lines if line.startswith("Nf=")]
    times = [float(line.split()[3]) for line in lines if line.startswith("Step=")]
    bins = [parse_bins(line) for line in lines if line.startswith("bins:")]
    order = np.argsort(final["ParticleIDs"])
    return dict(momentum=momentum, forces=forces, times=times, bins=bins,
                timebins=np.loadtxt(d / "out/timebins.txt", ndmin=2), velocity=final["Velocities"][order],
                density=final["Density"][order])


def parse_bins(line):
    """'bins: active A of N (f); k:n ...' -> (A, N, {k: n})."""
    head, counts = line.split(";")
    words = head.split()
    return int(words[2]), int(words[4]), {int(k): int(n) for k, n in (c.split(":") for c in counts.split())}


@pytest.fixture(scope="module")
def warm_blasts(tmp_path_factory):
    runs = {ranks: run_warm_blast(tmp_path_factory.mktemp(f"warm_np{ranks}"), ranks) for ranks in (1, 2)}
    runs["1x2"] = run_warm_blast(tmp_path_factory.mktemp("warm_np1_threads2"), 1, threads=2)
    return runs


def test_wake_up_conserves_momentum(warm_blasts):
    run = warm_blasts[2]
    print(f"momentum / sum m|v|: {[f'{m:.3g}' for m in run['momentum']]}")
    n = len(run["density"])
    assert any(f < n for f in run["forces"]), "some steps should move part of the gas only"
    assert max(run["momentum"]) < MOMENTUM_TOLERANCE


def test_limited_bins_do_not_depend_on_the_rank_count(warm_blasts):
    one, two = warm_blasts[1], warm_blasts[2]
    assert one["forces"] == two["forces"]
    assert np.abs(one["density"] - two["density"]).max() < 1e-10 * one["density"].max()
    assert np.abs(one["velocity"] - two["velocity"]).max() < 1e-10


def test_limited_bins_do_not_depend_on_the_thread_count(warm_blasts):
    # the limiter's pairs split over 2 threads (each raising bounds in its own copy): the same
    # bins and the same state bit for bit
    one, threads = warm_blasts[1], warm_blasts["1x2"]
    assert one["forces"] == threads["forces"]
    assert np.array_equal(one["timebins"], threads["timebins"])
    assert np.array_equal(one["velocity"], threads["velocity"])


# --- The bins' log lines ---------------------------------------------------------------------
# timings.txt's "bins:" line of each step: the active count is the step's Nf, the counts sum
# to N, and they say which particles the next step moves: on the aligned timeline a particle
# in bin k is active at tick T exactly when T is a multiple of its step, MaxSizeTimestep /
# 2^k = 2^(30-k) ticks, so Nf of step s+1 is the sum of step s's counts over those bins (exact
# integers: counts taken before the limiter or the wake-ups would not give it).
# timebins.txt: one line per full synchronisation (t = 0, 0.03, 0.06), its counts summing to N
# and the same as that step's "bins:" line, and its cost per bin summing to the Nf since the
# line before.
def test_bin_counts_in_the_logs(warm_blasts):
    run = warm_blasts[2]
    n = len(run["density"])
    tick = 0.03 / 2**30
    assert len(run["bins"]) == len(run["forces"]) == len(run["times"])
    for (active, total, counts), nf in zip(run["bins"], run["forces"]):
        assert total == n and sum(counts.values()) == n and active == nf
    for (_, _, counts), t_next, nf_next in zip(run["bins"], run["times"][1:], run["forces"][1:]):
        ticks = round(t_next / tick)
        assert nf_next == sum(c for k, c in counts.items() if ticks % 2 ** (30 - k) == 0), t_next
    rows = run["timebins"]
    assert [round(t, 9) for t in rows[:, 0]] == [0.0, 0.03, 0.06]
    counts, cost = rows[:, 1:32], rows[:, 32:]
    assert (counts.sum(axis=1) == n).all()
    by_time = {round(t, 9): counts for t, (_, _, counts) in zip(run["times"], run["bins"])}
    for row in rows[1:]:
        assert {k: int(c) for k, c in enumerate(row[1:32]) if c} == by_time[round(row[0], 9)]
    # the cost per bin: the force evaluations since the previous line, all bins, are the Nf of
    # those steps; the first interval's are by the bins of the steps that ended in it
    times, forces = np.array(run["times"]), np.array(run["forces"])
    assert cost[0].sum() == 0
    for previous, row, c in zip(rows[:-1, 0], rows[1:, 0], cost[1:]):
        assert c.sum() == forces[(times > previous + 1e-12) & (times <= row + 1e-12)].sum()
    first = [counts for t, (_, _, counts) in zip(run["times"], run["bins"]) if t <= 0.03 + 1e-12]
    occupied = {k for step_counts in first for k in step_counts} | set(np.flatnonzero(counts[0]))
    assert set(np.flatnonzero(cost[1])) <= occupied
