"""analysis.maps: the kernel-weighted projection of a uniform sphere against its analytic
column density N(R) = 2 n sqrt(a^2 - R^2), in cm^-3 pc."""
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import common, maps
from helpers import ROOT_DIR, write_gas

A = 1.0          # sphere radius, pc
D = A / 20.0     # lattice spacing, pc
H = 2.5 * D      # smoothing length (~65 neighbours inside h)
MU = 2.0


def lattice_sphere():
    """A cubic lattice (spacing D) whose particle masses are the fraction of their cell inside
    the sphere (cell mass 1 Msun): the sphere's surface is then not a staircase, and its
    smoothed density is the uniform sphere's in every direction."""
    g = np.arange(-A - D, A + 1.5 * D, D)
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    r = np.linalg.norm(pos, axis=1)
    frac = (r <= A).astype(float)
    edge = np.abs(r - A) < 0.87 * D
    sub = (np.arange(8) + 0.5) / 8 - 0.5
    sx, sy, sz = np.meshgrid(sub, sub, sub, indexing="ij")
    offsets = D * np.column_stack([sx.ravel(), sy.ravel(), sz.ravel()])
    frac[edge] = (np.linalg.norm(pos[edge][:, None, :] + offsets[None], axis=2) <= A).mean(axis=1)
    keep = frac > 0
    return pos[keep], frac[keep]


def analytic_column_cm3_pc(R, mass_msun):
    rho_msun_pc3 = mass_msun / D ** 3              # each lattice site holds a cell D^3
    n_cm3 = rho_msun_pc3 * common.SOLAR_MASS_G / common.PARSEC_CM ** 3 / (MU * common.PROTON_MASS_G)
    return 2.0 * n_cm3 * np.sqrt(np.clip(A ** 2 - R ** 2, 0, None))


@pytest.fixture(scope="module")
def sphere(tmp_path_factory):
    d = tmp_path_factory.mktemp("sphere")
    pos, mass = lattice_sphere()
    return d, write_gas(d / "sphere", pos, mass, h=H, rho=np.ones(len(pos)), mu=MU)


@pytest.mark.parametrize("inclination,pa", [(0, 270), (90, 270), (70, 20)])
def test_uniform_sphere_column_density(sphere, inclination, pa):
    d, snap = sphere
    stem = str(d / ("m%d" % inclination))
    npix, width = 96, 2.4
    assert maps.main([snap, "--inclination", str(inclination), "--pa", str(pa), "--width", str(width),
                      "--npix", str(npix), "--output", stem]) == 0
    n_col = np.loadtxt(stem + "_i%g.csv" % inclination, delimiter=",")
    centres = (np.arange(npix) + 0.5) * width / npix - width / 2
    X, Y = np.meshgrid(centres, centres)
    R = np.hypot(X, Y)
    want = analytic_column_cm3_pc(R, 1.0)
    inner = R < A - 2 * H
    err = np.abs(n_col[inner] / want[inner] - 1)
    print("i %g: max relative error %.4f inside R < %.2f pc" % (inclination, err.max(), A - 2 * H))
    assert err.max() < 0.02, "max relative error %.4f" % err.max()
    meta = json.load(open(stem + ".json"))
    # mass conservation: the map holds every particle's mass
    assert meta["panels"][0]["mass_in_map_msun"] == pytest.approx(lattice_sphere()[1].sum(), rel=1e-6)


def test_beam_conserves_mass_and_smooths(sphere):
    d, snap = sphere
    stem = str(d / "beam")
    assert maps.main([snap, "--inclination", "0", "--width", "3", "--npix", "64", "--beam", "0.3",
                      "--output", stem, "--scale", "linear"]) == 0
    meta = json.load(open(stem + ".json"))
    assert meta["panels"][0]["mass_in_map_msun"] == pytest.approx(lattice_sphere()[1].sum(), rel=1e-3)
    n_col = np.loadtxt(stem + "_i0.csv", delimiter=",")
    assert n_col.max() < analytic_column_cm3_pc(0.0, 1.0)


def test_help_and_errors(tmp_path, sphere):
    run = lambda *a: subprocess.run([sys.executable, "-m", "analysis.maps", *a], cwd=ROOT_DIR,
                                    capture_output=True, text=True, timeout=60)
    r = run("--help")
    assert r.returncode == 0 and "--inclination" in r.stdout and "--beam" in r.stdout
    r = run(str(tmp_path / "nope.hdf5"))
    assert r.returncode == 2 and "no such file" in r.stderr and "Traceback" not in r.stderr
    nodens = write_gas(tmp_path / "noh", np.zeros((3, 3)), 1.0)
    r = run(nodens, "--output", str(tmp_path / "x"))
    assert r.returncode == 2 and "SmoothingLength" in r.stderr and "Traceback" not in r.stderr


def test_clump_sizes_through_the_beam(tmp_path):
    """--clumps (Fig. 4.5, analysis.clumps) on two Gaussian blobs (sigma 0.1 pc: FWHM w = 0.2355
    pc; 3000 particles of h = 0.05 pc each) over a faint uniform disk (1/20 of the peak after the
    beam; --clump-contrast 20 keeps its noise out): two clumps at the blobs' centres, of size
    sqrt(w^2 + b^2), 0.279 pc with Fig. 4.5's beam b = 0.15 pc and 0.379 pc with 0.3 pc.
    Tolerance 5%: the kernel and the 0.02-pc pixels widen the blobs by a few %; a radius for a
    diameter, or the beam left out, is off by 16% or more."""
    rng = np.random.default_rng(4)
    centres = np.array([[2.0, 0.0, 0.0], [-1.5, 1.5, 0.0]])
    blobs = np.concatenate([c + rng.normal(0, 0.1, (3000, 3)) for c in centres])
    r, phi = 4 * np.sqrt(rng.uniform(0, 1, 20000)), rng.uniform(0, 2 * np.pi, 20000)
    disk = np.column_stack([r * np.cos(phi), r * np.sin(phi), rng.normal(0, 0.05, 20000)])
    pos = np.concatenate([blobs, disk])
    mass = np.concatenate([np.full(6000, 1.0), np.full(20000, 0.2)])
    h = np.concatenate([np.full(6000, 0.05), np.full(20000, 0.3)])
    f = write_gas(tmp_path / "blobs", pos, mass, rho=np.ones(len(pos)), h=h, mu=MU)
    w = 2 * np.sqrt(2 * np.log(2)) * 0.1
    for beam in (0.15, 0.3):
        want = np.hypot(w, beam)
        stem = str(tmp_path / ("c%g" % beam))
        assert maps.main([f, "--inclination", "0", "--width", "8", "--npix", "400", "--beam", str(beam), "--clumps",
                          "--clump-contrast", "20", "--output", stem]) == 0
        found = json.load(open(stem + ".json"))["panels"][0]["clumps"]
        assert len(found) == 2
        for c in found:
            d = np.hypot(centres[:, 0] - c["x_pc"], centres[:, 1] - c["y_pc"])
            assert d.min() < 0.03
            print("beam %g: size %.4f pc, expected %.4f" % (beam, c["size_pc"], want))
            assert c["size_pc"] == pytest.approx(want, rel=0.05), (beam, c["size_pc"], want)
