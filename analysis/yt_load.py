"""gcturb HDF5 snapshots into yt (python3-yt, or `pip install '.[yt]'`) in their own units.

yt's Gadget frontend does not read a snapshot's /Units group: without `unit_base` it takes
Gadget-2's defaults (1 kpc/h, 1e10 Msun/h, 1 km/s), so a run in pc, Msun, km/s comes out 1e3
times too large and 1e10 times too heavy. `load` passes /Units (UnitLength_in_cm,
UnitMass_in_g, UnitVelocity_in_cm_per_s; docs/formats.md) as yt's unit_base, and, for a
non-periodic run (BoxSize 0), a cubic bounding box around all particles, which yt needs.

    from analysis import yt_load
    ds = yt_load.load("output/cmz_fiducial/snapshot_010.hdf5")
    ds.all_data()["PartType0", "Masses"].sum().to("Msun")
"""

import h5py
import numpy as np

from analysis import common

UNIT_KEYS = ("UnitLength_in_cm", "UnitMass_in_g", "UnitVelocity_in_cm_per_s")


def unit_base_of(path):
    """yt's unit_base from the snapshot's /Units (Gadget-2's defaults where it has none)."""
    with h5py.File(path, "r") as f:
        units = dict(f["Units"].attrs) if "Units" in f else {}
    return {k: float(units.get(k, d)) for k, d in zip(UNIT_KEYS, common.GADGET2_DEFAULT_UNITS)}


def bounding_box_of(path, pad=0.01):
    """A cube (code units) holding every particle, padded by `pad` of its side; None for a
    periodic box (BoxSize > 0), which yt takes from the header."""
    with h5py.File(path, "r") as f:
        if float(f["Header"].attrs.get("BoxSize", 0.0)) > 0:
            return None
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for name in f:
            if name.startswith("PartType") and "Coordinates" in f[name] and len(f[name]["Coordinates"]):
                x = f[name]["Coordinates"][...]
                lo, hi = np.minimum(lo, x.min(axis=0)), np.maximum(hi, x.max(axis=0))
    if not np.all(np.isfinite(lo)):
        raise common.AnalysisError("%s: no particles" % path)
    centre, half = 0.5 * (lo + hi), 0.5 * max(float(np.max(hi - lo)), 1e-30) * (1 + pad)
    return [[c - half, c + half] for c in centre]


def load(path, **kwargs):
    """yt.load(path) with the snapshot's units (and a bounding box when not periodic); other
    keyword arguments go to yt.load."""
    import yt
    kwargs.setdefault("unit_base", unit_base_of(path))
    box = bounding_box_of(path)
    if box is not None:
        kwargs.setdefault("bounding_box", box)
    return yt.load(path, **kwargs)
