"""The Evrard (1988) collapse, adiabatic gamma = 5/3 gas with
self-gravity, M = R = G = 1, rho = 1/(2 pi r), u = 0.05, at rest (ics/hydro_tests.py evrard),
with the example parameter file paramfiles/examples/evrard.param.

The total energy (thermal + kinetic + potential, energy.txt columns 2-4) must stay within 1%
of its initial value: the entropy-conserving grad-h SPH with symmetric forces conserves
energy up to the time integration, the viscous heating returning what viscosity takes.
make test runs a small version (N_TEST particles, direct-summation gravity so the force
errors are not the tree's, to T_TEST through the maximum compression at t ~ 1), with the
global step and with individual steps (IndividualTimesteps 1, the limiter, MaxSizeTimestep
0.1; measured max |dE/E| 0.41% against 0.28% with the global step of the same MaxSizeTimestep,
and 0.33% with the example's 0.01); the
full-size run (2e4 particles, the tree, to t = 3, with the energy plot) is
`bench/hydro/full_size.py evrard`.
"""
import numpy as np
import pytest

from support import ROOT, read_parameters, run_gcturb, write_parameters
from ics import hydro_tests

N_TEST = 2000
T_TEST = 1.3
TOLERANCE = 0.01  # total energy conserved to 1%


def run_evrard(workdir, n, t_max=3.0, ranks=1, solver="tree", setup="generic", extra=None):
    """Runs the collapse of about n particles in `workdir` (`extra`: more parameters); returns
    the energy log (rows of energy.txt) and the process."""
    ics = hydro_tests.evrard_ics(n)
    hydro_tests.write_gas(workdir / "evrard_ics", ics)
    params = read_parameters(ROOT / "paramfiles/examples/evrard.param")
    params.update(InitCondFile="evrard_ics.hdf5", OutputDir="out", TimeMax=repr(t_max), GravitySolver=solver,
                  TimeBetSnapshot=repr(t_max), **(extra or {}))
    proc = run_gcturb(write_parameters(workdir / "evrard.param", params), ranks=ranks, setup=setup)
    return np.loadtxt(workdir / "out/energy.txt", ndmin=2), proc


def summary(energy):
    t, thermal, potential, kinetic = energy[:, 0], energy[:, 1], energy[:, 2], energy[:, 3]
    total = thermal + potential + kinetic
    k = int(np.argmax(thermal))
    change = np.abs(total - total[0]).max() / abs(total[0])
    return (f"t = {t[0]:g}..{t[-1]:g}: E = {total[0]:.5f} -> {total[-1]:.5f}, max |dE/E| = {change:.3%}; "
            f"thermal peaks at t = {t[k]:.3f} ({thermal[k]:.4f}); potential at t = 0 {potential[0]:.4f}"), change


def test_evrard_ics():
    ics = hydro_tests.evrard_ics(20000)
    r = np.linalg.norm(ics["pos"], axis=1)
    assert r.max() < 1.0
    assert ics["mass"].sum() == pytest.approx(1.0)
    # M(<r) = r^2: the enclosed mass fraction at r = 0.5 is 1/4 (lattice granularity ~1%)
    assert np.mean(r < 0.5) == pytest.approx(0.25, abs=0.01)


@pytest.fixture(scope="module")
def collapse(tmp_path_factory):
    return run_evrard(tmp_path_factory.mktemp("evrard"), N_TEST, t_max=T_TEST, ranks=2, solver="direct")


def test_energy_conserved(collapse):
    energy, _ = collapse
    text, change = summary(energy)
    print(f"\nEvrard, {N_TEST} particles, direct gravity, 2 ranks: {text}")
    assert energy[-1, 0] == pytest.approx(T_TEST)
    # the start: W = -2/3 G M^2/R for rho ~ 1/r (softening and the discrete sphere: ~2%), U = 0.05
    assert energy[0, 2] == pytest.approx(-2.0 / 3.0, rel=0.03)
    assert energy[0, 1] == pytest.approx(0.05, rel=1e-6)
    # the collapse happened: the gas heated well above its start by the bounce
    assert energy[:, 1].max() > 0.5
    assert change < TOLERANCE


@pytest.fixture(scope="module")
def collapse_individual(tmp_path_factory):
    return run_evrard(tmp_path_factory.mktemp("evrard_individual"), N_TEST, t_max=T_TEST, ranks=2, solver="direct",
                      extra={"IndividualTimesteps": 1, "MaxSizeTimestep": 0.1})


def test_energy_conserved_with_individual_steps(collapse_individual):
    energy, _ = collapse_individual
    text, change = summary(energy)
    print(f"\nEvrard, {N_TEST} particles, direct gravity, individual steps, 2 ranks: {text}")
    assert energy[-1, 0] == pytest.approx(T_TEST)
    assert energy[:, 1].max() > 0.5
    assert change < TOLERANCE
