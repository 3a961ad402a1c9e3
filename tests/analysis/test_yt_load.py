"""analysis.yt_load against python3-yt: a synthetic HDF5 snapshot whose code units are not
yt's defaults (1 pc, 1e5 Msun, 1 km/s) comes back with its mass in Msun, positions in pc and
velocities in km/s. Without /Units as unit_base, yt would read 1e10 Msun and 1 kpc per unit:
the tolerances (1e-9 relative in cgs, the snapshot is written in double precision; 1e-5 in
Msun, whose value in g differs by 3e-6 between yt and gcturb) are far below that."""
import numpy as np
import pytest

from analysis import common, yt_load
from helpers import write_gas

yt = pytest.importorskip("yt")

UNITS = {"UnitLength_in_cm": common.PARSEC_CM, "UnitMass_in_g": 1e5 * common.SOLAR_MASS_G,
         "UnitVelocity_in_cm_per_s": 1e5}


def test_mass_positions_velocities_in_physical_units(tmp_path):
    rng = np.random.default_rng(2)
    pos = rng.uniform(-3, 3, (300, 3))
    vel = rng.normal(0, 20, (300, 3))
    mass = rng.uniform(1, 2, 300) * 1e-3      # code units: 100-200 Msun each
    f = write_gas(tmp_path / "yt", pos, mass, vel=vel, rho=np.ones(300), h=0.3, units=UNITS)
    ds = yt_load.load(f)
    ad = ds.all_data()
    total = ad["PartType0", "Masses"].sum()
    assert float(total.to("g")) == pytest.approx(mass.sum() * UNITS["UnitMass_in_g"], rel=1e-9)
    # yt's solar mass is 1.988416e33 g, 3e-6 above the 1.98841e33 g of src/core/units.hpp
    assert float(total.to("Msun")) == pytest.approx(mass.sum() * 1e5, rel=1e-5)
    ids = np.asarray(ad["PartType0", "ParticleIDs"]).astype(int) - 1
    assert np.allclose(np.asarray(ad["PartType0", "Coordinates"].to("pc")), pos[ids], rtol=1e-9, atol=1e-9)
    assert np.allclose(np.asarray(ad["PartType0", "Velocities"].to("km/s")), vel[ids], rtol=1e-9, atol=1e-9)
    lo, hi = np.asarray(ds.domain_left_edge.to("pc")), np.asarray(ds.domain_right_edge.to("pc"))
    assert np.all(lo <= pos.min(axis=0)) and np.all(hi >= pos.max(axis=0))
