"""Individual (hierarchical) time steps (IndividualTimesteps 1) through the whole program:
an eccentric Kepler pair (e = 0.8, mass ratio 0.1, softening 0.005, far below the
pericentre distance 0.2) for 5 orbits, ErrTolIntAccuracy 0.01, MaxSizeTimestep 0.05. The
light body's acceleration is ten times the heavy one's, so the two sit in different
power-of-two bins (over half the steps move one body alone), and both change bin twice an
orbit (the criterion varies by 5x between the apsides).

Checked against a fixed step of 2e-4 (157080 steps; its energy error is 5e-6):
- the relative energy error of energy.txt stays below 1e-3 (measured 3.5e-4, the global
  adaptive step on the same criterion gives 5.7e-4);
- the final positions agree with the fixed-step orbit to 2e-3 (measured 6.0e-4: the phase
  error of the larger steps);
- a quarter of ErrTolIntAccuracy (half the steps) cuts the energy error by 4 (second order;
  measured 3.9), between 3 and 5;
- 2 MPI ranks give the same final state to the bit (the step choice and the kicks do not
  depend on the rank count).
A kick with the wrong bin's half step (the opening kick of the old bin) gives an energy
error of 0.35.

Then SPH: the Sod tube (below)."""
import math

import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.two_body import kepler_pair
from sod_setup import errors, read_final, write_sod

PERIOD = 2 * math.pi
ORBITS = 5
INDIVIDUAL = {"MaxSizeTimestep": 0.05, "MinSizeTimestep": 1e-7, "IndividualTimesteps": 1,
              "ErrTolIntAccuracy": 0.01}


def run_pair(d, extra, ranks=1):
    """Energy error, final positions and velocities (by ID), and the Nf of each step."""
    d.mkdir(exist_ok=True)
    pos, vel, mass = kepler_pair(0.8, 0.1)
    write_ics(d / "ics", pos, vel, mass)
    t_end = ORBITS * PERIOD
    params = write_parameters(d / "pair.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(t_end), "TimeBetSnapshot": repr(t_end),
        "TimeOfFirstSnapshot": repr(t_end), "TimeBetStatistics": repr(PERIOD / 20), "GravitySolver": "direct",
        "SofteningHalo": 0.005, **extra})
    run_gcturb(params, ranks=ranks)
    with h5py.File(d / "out/snapshot_000.hdf5") as f:
        order = np.argsort(f["PartType1/ParticleIDs"][:])
        x, v = f["PartType1/Coordinates"][:][order], f["PartType1/Velocities"][:][order]
    energy = np.loadtxt(d / "out/energy.txt")
    total = energy[:, 2] + energy[:, 3]
    forces = [int(line.split()[1]) for line in (d / "out/timings.txt").read_text().splitlines()
              if line.startswith("Nf=")]
    return np.abs(total / total[0] - 1).max(), x, v, forces


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("pair")
    return {"fixed": run_pair(d / "fixed", {"MaxSizeTimestep": 2e-4, "MinSizeTimestep": 2e-4}),
            "individual": run_pair(d / "individual", INDIVIDUAL),
            "finer": run_pair(d / "finer", {**INDIVIDUAL, "ErrTolIntAccuracy": 0.0025})}


def test_energy_and_orbit_agree_with_a_fixed_small_step(runs):
    fixed_error, x_fixed, _, _ = runs["fixed"]
    error, x, _, forces = runs["individual"]
    print(f"energy error: individual {error:.3g}, fixed 2e-4 {fixed_error:.3g}; "
          f"position difference {np.abs(x - x_fixed).max():.3g}")
    assert sum(1 for n in forces if n == 1) > len(forces) // 4, "the two bodies should be in different bins"
    assert fixed_error < 1e-5
    assert error < 1e-3
    assert np.abs(x - x_fixed).max() < 2e-3


def test_error_is_second_order(runs):
    ratio = runs["individual"][0] / runs["finer"][0]
    print(f"energy error ratio for ErrTolIntAccuracy / 4: {ratio:.3g}")
    assert 3 < ratio < 5


def test_two_ranks_agree_to_the_bit(runs, tmp_path):
    _, x1, v1, forces1 = runs["individual"]
    _, x2, v2, forces2 = run_pair(tmp_path / "two", INDIVIDUAL, ranks=2)
    assert forces1 == forces2
    assert np.array_equal(x1, x2) and np.array_equal(v1, v2)


# MinSizeTimestep 0.05 / 8 (bin 3), above the light body's criterion near pericentre (about
# 0.002, bin 5): the run stops, naming the particle; with NoStopBelowMinTimestep 1 it goes on
# with the light body held at bin 3 there (Gadget-2's NOSTOP_WHEN_BELOW_MINTIMESTEP), notes
# the crossing once in info.txt, and no step uses a bin above 3 (before the last
# MaxSizeTimestep, whose steps are cut to end on TimeMax). The energy error then grows (measured
# 5.1e-3 against 3.5e-4): the floor trades accuracy for steps, which is its point.
def test_min_step_stops_the_run_or_is_a_floor(runs, tmp_path):
    floor = {**INDIVIDUAL, "MinSizeTimestep": 0.05 / 8}
    with pytest.raises(AssertionError, match="below MinSizeTimestep .* particle ID"):
        run_pair(tmp_path / "stop", floor)
    error, _, _, forces = run_pair(tmp_path / "floor", {**floor, "NoStopBelowMinTimestep": 1})
    info = (tmp_path / "floor/out/info.txt").read_text()
    assert info.count("NoStopBelowMinTimestep 1, so such particles take MinSizeTimestep") == 1
    bins, t = set(), 0.0
    for line in (tmp_path / "floor/out/timings.txt").read_text().splitlines():
        if line.startswith("Step="):
            t = float(line.split()[3])
        elif line.startswith("bins:") and t < ORBITS * PERIOD - 0.05:
            bins |= {int(c.split(":")[0]) for c in line.split(";")[1].split()}
    print(f"floor: bins used {sorted(bins)}, energy error {error:.3g} (without the floor "
          f"{runs['individual'][0]:.3g}), {len(forces)} steps (without {len(runs['individual'][3])})")
    assert max(bins) == 3
    assert len(forces) < len(runs["individual"][3])
    assert error < 0.05


# The same pair with the tree (two particles: the walk opens the leaf, an exact pair force
# in single-precision separations) and TreeRemoveNetForce 1: at a step where only the light
# body is active, the "net force" of the new forces is the light body's own pull, which is no
# error; removed, the body would coast through half of its steps. Energy to 1e-3 as above
# (measured 3.5e-4, and positions within 6e-4 of the fixed step); with the net force removed
# at every step: 0.46 and 0.25.
def test_tree_pair_with_individual_steps(runs, tmp_path):
    _, x_fixed, _, _ = runs["fixed"]
    error, x, _, _ = run_pair(tmp_path / "tree", {**INDIVIDUAL, "GravitySolver": "tree", "TreeRemoveNetForce": 1})
    print(f"tree: energy error {error:.3g}, position difference {np.abs(x - x_fixed).max():.3g}")
    assert error < 1e-3
    assert np.abs(x - x_fixed).max() < 2e-3


def kepler_exact(t, e=0.8, mass_ratio=0.1):
    """The pair of kepler_pair at time t: Kepler's equation E - e sin E = t + pi (apocentre
    at t = 0, mean motion 1) solved by Newton's method."""
    mean = t + math.pi
    E = mean
    for _ in range(50):
        E -= (E - e * math.sin(E) - mean) / (1 - e * math.cos(E))
    rate = 1 / (1 - e * math.cos(E))
    root = math.sqrt(1 - e * e)
    rel_x = -np.array([math.cos(E) - e, root * math.sin(E), 0.0])
    rel_v = -np.array([-math.sin(E), root * math.cos(E), 0.0]) * rate
    m2 = mass_ratio / (1 + mass_ratio)
    m1 = 1 - m2
    return np.array([-m2 * rel_x, m1 * rel_x]), np.array([-m2 * rel_v, m1 * rel_v])


# Snapshots between step ends: every PERIOD/7 (no multiple of MaxSizeTimestep / 2^k), each
# written at its time with the positions drifted to it and the velocities predicted from
# mid-step, as Gadget-2 does; the outputs do not shorten any step. Checked at each snapshot:
# - the positions against the exact Kepler orbit at its time, to 5e-3 (measured 2.4e-3, the
#   phase error the steps accumulate over 5 orbits); written before the drift to the output
#   time: 0.23;
# - the energy from the snapshot's x and v against the initial one, to 1e-3 (the bound of
#   energy.txt above; measured 1.7e-4); the mid-step velocities written unpredicted: 1.2e-2;
# - the force evaluations equal those of the run without these outputs (5595). When every
#   output was a synchronisation, reached with ever smaller steps: 7295.
def test_snapshots_between_step_ends(runs, tmp_path):
    d = tmp_path / "snaps"
    d.mkdir()
    pos, vel, mass = kepler_pair(0.8, 0.1)
    write_ics(d / "ics", pos, vel, mass)
    t_end = ORBITS * PERIOD
    params = write_parameters(d / "pair.param", {
        "InitCondFile": "ics.hdf5", "TimeMax": repr(t_end), "TimeBetSnapshot": repr(PERIOD / 7),
        "TimeOfFirstSnapshot": repr(PERIOD / 7), "TimeBetStatistics": repr(PERIOD / 20),
        "GravitySolver": "direct", "SofteningHalo": 0.005, **INDIVIDUAL})
    run_gcturb(params)
    forces = [int(line.split()[1]) for line in (d / "out/timings.txt").read_text().splitlines()
              if line.startswith("Nf=")]
    def energy(x, v):  # the pair is 0.2 or more apart: far beyond the softening's support
        return 0.5 * (mass * (v ** 2).sum(axis=1)).sum() - mass[0] * mass[1] / np.linalg.norm(x[1] - x[0])
    e0 = energy(pos, vel)
    worst_x = worst_e = 0.0
    snaps = sorted((d / "out").glob("snapshot_*.hdf5"))
    for snap in snaps:
        with h5py.File(snap) as f:
            t = f["Header"].attrs["Time"]
            order = np.argsort(f["PartType1/ParticleIDs"][:])
            x, v = f["PartType1/Coordinates"][:][order], f["PartType1/Velocities"][:][order]
        worst_x = max(worst_x, np.abs(x - kepler_exact(t)[0]).max())
        worst_e = max(worst_e, abs(energy(x, v) / e0 - 1))
    print(f"{len(snaps)} snapshots: position error {worst_x:.3g}, energy error {worst_e:.3g}; "
          f"{sum(forces)} force evaluations (without the outputs: {sum(runs['individual'][3])})")
    assert len(snaps) == 35
    assert worst_x < 5e-3
    assert worst_e < 1e-3
    assert sum(forces) == sum(runs["individual"][3])


# --- SPH: the Sod tube of tests/physics/sod_setup.py (1/48 lattice, SETUP=hydro) ----------
# Gas particles of different bins: the active ones' density and force passes take the
# inactive neighbours with their last h, rho, f and their v and A predicted from mid-step
# (the library's own test of the active passes is tests/unit/test_sph_forces.cpp,
# ActiveSubsetGetsTheForcesOfAFullPass). Against the global adaptive step on the same
# criteria: the L1 errors of rho, v and P agree to 2% (measured 0.3%, 0.7%, 0.2%); the
# thermal + kinetic energy is kept to 2e-4 (measured 8.5e-5; global step 1.2e-4; without
# the prediction of the inactive neighbours, 3.6e-4); 2 ranks agree to round-off (measured
# 4e-13 in rho, 7e-12 in v; the viscosity limiter takes an imported neighbour's step as the
# local one's, so not to the bit).
@pytest.fixture(scope="module")
def sod_runs(tmp_path_factory):
    out = {}
    for name, extra, ranks in (("global", {}, 1), ("individual", {"IndividualTimesteps": 1}, 1),
                               ("individual_np2", {"IndividualTimesteps": 1}, 2)):
        d = tmp_path_factory.mktemp(f"sod_{name}")
        run_gcturb(write_sod(d, 48, extra_parameters=extra), ranks=ranks, setup="hydro", timeout=600)
        _, gas = read_final(d)
        energy = np.loadtxt(d / "out/energy.txt")
        total = energy[:, 1] + energy[:, 3]
        forces = [int(line.split()[1]) for line in (d / "out/timings.txt").read_text().splitlines()
                  if line.startswith("Nf=")]
        out[name] = dict(gas=gas, err=errors(gas), energy=abs(total[-1] / total[0] - 1), forces=forces)
    return out


def test_sod_with_individual_steps(sod_runs):
    glob, ind = sod_runs["global"], sod_runs["individual"]
    n = len(ind["gas"]["Density"])
    assert any(f < n for f in ind["forces"]), "some steps should move part of the gas only"
    for key in ("l1_rho", "l1_v", "l1_p"):
        assert ind["err"][key] == pytest.approx(glob["err"][key], rel=0.02), key
    print(f"energy error: individual {ind['energy']:.3g}, global {glob['energy']:.3g}")
    assert ind["energy"] < 2e-4


def test_sod_individual_steps_on_two_ranks(sod_runs):
    one, two = sod_runs["individual"]["gas"], sod_runs["individual_np2"]["gas"]
    assert sod_runs["individual"]["forces"] == sod_runs["individual_np2"]["forces"]
    assert np.abs(one["Density"] - two["Density"]).max() < 1e-10 * one["Density"].max()
    assert np.abs(one["Velocities"] - two["Velocities"]).max() < 1e-10
