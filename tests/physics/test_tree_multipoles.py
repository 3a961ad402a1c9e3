"""TreeQuadrupoles: the tree's force error with quadrupoles and with monopoles only, against
direct summation, on a Plummer sphere of 8192 particles (a concentrated set: most nodes are
accepted close to their targets, where the quadrupole term matters most).

Three runs of three steps of 1e-7 (nothing moves: the sphere's crossing time is 2.8), forces
written at the end: GravitySolver direct, the tree with TreeQuadrupoles 1 (the default) and with
0, both at ErrTolForceAcc 0.005 with the relative criterion (which the last force computation
uses; the first uses Barnes-Hut). Relative error per particle |a - a_direct| / |a_direct|.

Tolerances: the relative criterion bounds each accepted node's leading neglected term by
ErrTolForceAcc |a_old|; summed over a walk's nodes the 99th percentile stays within a few times
that. Measured here (1 rank): median 2.5e-4 with quadrupoles, 7.5e-4 with monopoles (3.0x); p99
2.7e-3 and 6.4e-3 (the tail is where |a| is small, near the centre). The test asks p99 <
2 ErrTolForceAcc for both, and the monopole median at least 2x the quadrupole one: a monopole
tree that passed for the quadrupole one (the parameter not taken) fails the latter, quadrupole
moments that were wrong fail the former."""
import h5py
import numpy as np
import pytest

from support import run_gcturb, write_ics, write_parameters
from ics.plummer import plummer

N = 8192
DT = 1e-7
TOL = 0.005


def accelerations(d):
    with h5py.File(sorted((d / "out").glob("snapshot_*.hdf5"))[-1]) as f:
        order = np.argsort(f["PartType1/ParticleIDs"][:])
        return f["PartType1/Acceleration"][:][order]


@pytest.fixture(scope="module")
def forces(tmp_path_factory):
    pos, vel, mass = plummer(N, seed=11)
    out = {}
    for run, keys in (("direct", {"GravitySolver": "direct"}), ("quadrupole", {"TreeQuadrupoles": 1}),
                      ("monopole", {"TreeQuadrupoles": 0})):
        d = tmp_path_factory.mktemp("multipoles_" + run)
        write_ics(d / "ics", pos, np.zeros_like(vel), mass)
        params = write_parameters(d / "plummer.param", dict({
            "InitCondFile": "ics.hdf5", "TimeMax": repr(3 * DT), "MaxSizeTimestep": repr(DT),
            "MinSizeTimestep": repr(DT), "TimeBetSnapshot": 1.0, "TimeOfFirstSnapshot": repr(3 * DT),
            "TimeBetStatistics": 1.0, "SofteningHalo": 0.01, "ErrTolForceAcc": TOL,
            "OutputAcceleration": 1, "OutputInDoublePrecision": 1}, **keys))
        run_gcturb(params)
        out[run] = accelerations(d)
    return out


def percentile(a, ref, q):
    return float(np.percentile(np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1), q))


def test_quadrupoles_are_several_times_more_accurate(forces):
    (quad50, quad99), (mono50, mono99) = ([percentile(forces[run], forces["direct"], q) for q in (50, 99)]
                                          for run in ("quadrupole", "monopole"))
    print("relative error median / p99: quadrupoles %.3g / %.3g, monopoles %.3g / %.3g" % (quad50, quad99, mono50, mono99))
    assert quad99 < 2 * TOL and mono99 < 2 * TOL
    assert mono50 > 2 * quad50
