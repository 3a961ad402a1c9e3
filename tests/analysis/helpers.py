"""Synthetic snapshots with known answers for the analysis tests (written with
analysis.snapshot.write_snapshot, read back by the commands)."""
import numpy as np

from pathlib import Path

from analysis import snapshot

ROOT_DIR = str(Path(__file__).resolve().parents[2])

# pc, Msun, km/s: the code units of the synthetic snapshots
PC_MSUN_KMS = {"UnitLength_in_cm": 3.0856775814913673e18, "UnitMass_in_g": 1.98841e33,
               "UnitVelocity_in_cm_per_s": 1e5}


def write_gas(base, pos, mass, vel=None, rho=None, h=None, time=0.0, fmt=3, mu=2.0, units=PC_MSUN_KMS,
              u=1.0, code=None, parameters=None, ids=None):
    """Gas (type 0) as an HDF5 (fmt 3) or format-1 snapshot; returns the file name. u: the U
    block (c_s^2 for isothermal gas); code, parameters: extra /Code and /Parameters attributes;
    ids: the ParticleIDs (default 1..n)."""
    n = len(pos)
    gas = {"Coordinates": np.asarray(pos), "Velocities": np.zeros((n, 3)) if vel is None else np.asarray(vel),
           "Masses": np.broadcast_to(np.asarray(mass, float), (n,)).copy(),
           "ParticleIDs": np.arange(1, n + 1, dtype=np.uint32) if ids is None else np.asarray(ids, dtype=np.uint32),
           "InternalEnergy": np.broadcast_to(np.asarray(u, float), (n,)).copy()}
    if rho is not None:
        gas["Density"] = np.asarray(rho)
    if h is not None:
        gas["SmoothingLength"] = np.broadcast_to(np.asarray(h, float), (n,)).copy()
    if fmt == 1 and (rho is None) != (h is None):
        raise ValueError("format 1 needs both or neither of Density and SmoothingLength")
    kw = {}
    if fmt == 3:
        kw = {"units": dict(units), "parameters": dict({"MeanMolecularWeight": mu}, **(parameters or {})),
              "code": code}
    names = snapshot.write_snapshot(str(base), {0: gas}, {"Time": time}, fmt=fmt, double_precision=True, **kw)
    return names[0]
