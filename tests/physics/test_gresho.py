"""The Gresho-Chan vortex through the program (SETUP=hydro): the strength of the artificial
viscosity and its Balsara switch, seen where they matter, in a shear flow.

The vortex (ics.hydro_tests.gresho_ics: v_phi = 5r, 2 - 5r, 0 at r < 0.2, 0.4, beyond; rho = 1;
P from dP/dr = rho v^2/r; gamma = 5/3) is a stationary solution of the Euler equations, so
whatever kinetic energy it loses, SPH took from it; the part the artificial viscosity took is
the heat it made, the only source of entropy in Gadget-2's scheme (Springel 2005 eq. 9):
Q = sum_i m_i (A_i(t) - A_i(0)) rho_i^(gamma-1)/(gamma-1). In shear the Balsara factor
|div v| / (|div v| + |curl v|) is near 0, and Q is what the residual compressions of the particle
noise cost; with BalsaraSwitch 0 every approaching pair is damped and the vortex spins down by
angular-momentum transport.

A cubic lattice of spacing 1/32 in the periodic slab 1 x 1 x 6/32 (6144 particles; h = 2.5
spacings, below the slab's 6), 64 +- 2 neighbours, alpha 0.75, CourantFac 0.15, to t = 0.3 (a
quarter turn of the peak at r = 0.2, 96 steps), 2 ranks. Measured (each run is deterministic;
other rank counts change round-off only, as in tests/physics/test_sod.py):

                              Q / E_kin(0)   E_kin lost   L1(v_phi)
    the code, BalsaraSwitch 1     0.1037       0.1427       0.0886
    the code, BalsaraSwitch 0     0.3235       0.3366       0.1003
    alpha doubled (1.5)           0.1490       0.1800       0.0868

The bounds sit near the geometric means of the code's value and alpha doubled's: Q < 0.124
(margins -16% / +20%), the loss < 0.160 (-11% / +12%). The L1 of v_phi is no measure of the
viscosity here (alpha doubled lowers it: the noise is damped faster); it is only asked to grow
with the switch off. 54 s of CPU for the two runs (about 30 s on an idle 2-core machine).
"""
import numpy as np
import pytest

from support import run_gcturb, write_parameters
from ics import hydro_tests
from sod_setup import PERIODIC_SPH_PARAMETERS
from analysis import snapshot

N_SIDE, N_Z = 32, 6
T_END = 0.3
HEAT_BOUND = 0.124  # Q / E_kin(0) with the switch on (test_viscous_heat_bounded)
LOSS_BOUND = 0.160  # kinetic energy lost with the switch on, as a fraction of E_kin(0)
OFF_RATIO = 1.5    # the switch off must make at least this much more heat and loss


def measure(directory):
    """Q / E_kin(0), the fraction of E_kin(0) lost, and the per-particle L1 of v_phi against
    the stationary profile over r < 0.5, from the first and the last snapshot."""
    def load(path):
        header, parts = snapshot.read_snapshot(str(path))
        gas = parts[0]
        order = np.argsort(gas["ParticleIDs"])
        return float(header["Time"]), {k: v[order] for k, v in gas.items()}

    paths = sorted((directory / "out").glob("snapshot_*.hdf5"))
    (t0, first), (t1, last) = load(paths[0]), load(paths[-1])
    g = hydro_tests.GAMMA

    def entropy(gas):  # A = (gamma-1) u / rho^(gamma-1) (docs/formats.md: the U block is u)
        return (g - 1) * gas["InternalEnergy"] / gas["Density"] ** (g - 1)

    def kinetic(gas):
        return 0.5 * np.sum(gas["Masses"] * np.sum(gas["Velocities"] ** 2, axis=1))

    heat = np.sum(last["Masses"] * (entropy(last) - entropy(first)) * last["Density"] ** (g - 1) / (g - 1))
    d = last["Coordinates"][:, :2] - 0.5
    r = np.hypot(d[:, 0], d[:, 1])
    v = last["Velocities"]
    vphi = (d[:, 0] * v[:, 1] - d[:, 1] * v[:, 0]) / np.maximum(r, 1e-12)
    inside = r < 0.5
    return dict(t0=t0, t1=t1, heat=heat / kinetic(first), loss=1 - kinetic(last) / kinetic(first),
                l1=float(np.mean(np.abs(vphi[inside] - hydro_tests.gresho_velocity(r[inside])))))


def run_vortex(directory, ranks=2, extra=None):
    ics = hydro_tests.gresho_ics(N_SIDE, N_Z)
    hydro_tests.write_gas(directory / "ics", ics, box=1.0)
    values = {
        "InitCondFile": "ics.hdf5",
        "BoxSize": "%g %g %g" % ics["box"],
        "TimeMax": T_END,
        "TimeOfFirstSnapshot": 0.0,
        "TimeBetSnapshot": T_END,
        **PERIODIC_SPH_PARAMETERS,
    }
    values.update(extra or {})
    run_gcturb(write_parameters(directory / "gresho.param", values), ranks=ranks, setup="hydro")
    return measure(directory)


@pytest.fixture(scope="module")
def vortex(tmp_path_factory):
    return {switch: run_vortex(tmp_path_factory.mktemp(f"gresho_balsara{switch}"), extra={"BalsaraSwitch": switch})
            for switch in (1, 0)}


def test_reaches_t_end(vortex):
    for m in vortex.values():
        assert m["t0"] == 0.0 and m["t1"] == pytest.approx(T_END, abs=1e-12)


def test_viscous_heat_bounded(vortex):
    # The heat of the viscosity with the switch on; the bound lies between the code's value
    # and that with alpha doubled (see the module docstring).
    on = vortex[1]
    print(f"\nGresho, switch on: {on}\nswitch off: {vortex[0]}")
    assert on["heat"] < HEAT_BOUND, on


def test_kinetic_energy_loss_bounded(vortex):
    on = vortex[1]
    assert on["loss"] < LOSS_BOUND, on


def test_switch_off_spins_the_vortex_down(vortex):
    # Without the switch the viscosity acts on the shear: far more heat and spin-down.
    on, off = vortex[1], vortex[0]
    assert off["heat"] > OFF_RATIO * on["heat"], (on, off)
    assert off["loss"] > OFF_RATIO * on["loss"], (on, off)
    assert off["l1"] > on["l1"], (on, off)
