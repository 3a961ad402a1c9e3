"""analysis.streams: two dense synthetic streams, well apart, that DBSCAN separates; diffuse
gas below the density threshold and a dense clump inside r_min are left out."""
import json
import subprocess
import sys

import numpy as np
import pytest

from analysis import common, streams
from helpers import ROOT_DIR, write_gas

MMW = 2.0


def rho_code(n_cm3):
    return n_cm3 * MMW * common.PROTON_MASS_G * common.PARSEC_CM ** 3 / common.SOLAR_MASS_G


def stream(rng, start, end, n, width=0.01):
    t = rng.uniform(0, 1, n)[:, None]
    return np.asarray(start) + t * (np.asarray(end) - np.asarray(start)) + rng.normal(0, width, (n, 3))


@pytest.fixture
def scene(tmp_path):
    rng = np.random.default_rng(3)
    s1 = stream(rng, (3, 0, 0), (4, 1, 0), 400)            # two arcs 1+ pc apart
    s2 = stream(rng, (-3, 0, 0.2), (-4, -1.5, 0.2), 500)
    diffuse = rng.uniform(-5, 5, (2000, 3))
    core = rng.normal(0, 0.01, (100, 3))                      # dense, but inside r_min = 2 pc
    pos = np.concatenate([s1, s2, diffuse, core])
    n = np.concatenate([np.full(900, 3e5), np.full(2000, 1e3), np.full(100, 1e7)])
    vel = np.zeros_like(pos)
    vel[:400] = (0, 0, -50.0)                                 # stream 1 moves away from a face-on observer
    f = write_gas(tmp_path / "streams", pos, 0.01, vel=vel, rho=rho_code(n), h=0.05, mu=MMW)
    return tmp_path, f


def test_two_streams_separated(scene):
    d, f = scene
    stem = str(d / "st")
    assert streams.main([f, "--inclination", "0", "--pa", "270", "--output", stem]) == 0
    out = json.load(open(stem + ".json"))
    assert out["selected"] == 900
    assert out["clusters"] == 2
    members = np.loadtxt(stem + "_members.csv", delimiter=",", skiprows=2)
    ids, labels = members[:, 0].astype(int), members[:, 1].astype(int)
    lab1 = set(labels[ids <= 400]) - {-1}
    lab2 = set(labels[(ids > 400) & (ids <= 900)]) - {-1}
    assert len(lab1) == 1 and len(lab2) == 1 and lab1 != lab2
    assert np.mean(labels == -1) < 0.02
    rows = {r["label"]: r for r in out["rows"]}
    r1 = rows[lab1.pop()]
    assert r1["mean_v_los_km_s"] == pytest.approx(50.0, rel=0.05)
    assert r1["x_pc"] == pytest.approx(3.5, abs=0.1)
    assert r1["mass_msun"] == pytest.approx(0.01 * 400, rel=0.05)


def test_eps_too_large_merges(scene):
    d, f = scene
    stem = str(d / "merged")
    assert streams.main([f, "--eps", "20", "--output", stem]) == 0
    assert json.load(open(stem + ".json"))["clusters"] == 1


def test_help_and_errors(tmp_path):
    run = lambda *a: subprocess.run([sys.executable, "-m", "analysis.streams", *a], cwd=ROOT_DIR,
                                    capture_output=True, text=True, timeout=60)
    r = run("--help")
    assert r.returncode == 0 and "--min-samples" in r.stdout and "--nmin" in r.stdout
    nodens = write_gas(tmp_path / "nodens", np.ones((3, 3)), 1.0)
    r = run(nodens, "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "Density" in r.stderr and "Traceback" not in r.stderr


def dense_scene(tmp_path, name, groups):
    """Gas of the given position arrays, all at n = 3e5 cm^-3 (above --nmin); returns the file
    and the ParticleID ranges of the groups."""
    pos = np.concatenate(groups)
    f = write_gas(tmp_path / name, pos, 0.01, rho=rho_code(np.full(len(pos), 3e5)), h=0.05, mu=MMW)
    edges = np.cumsum([0] + [len(g) for g in groups])
    return f, [(lo + 1, hi) for lo, hi in zip(edges[:-1], edges[1:])]


def run_streams(f, stem, *options):
    assert streams.main([f, "--output", stem, *options]) == 0
    out = json.load(open(stem + ".json"))
    members = np.loadtxt(stem + "_members.csv", delimiter=",", skiprows=2)
    return out, members[:, 0].astype(int), members[:, 1].astype(int)


def one_label_each(ids, labels, ranges):
    """The single cluster label of each group's particles (None if the group is split between
    clusters or more than 5% of it is noise: DBSCAN may leave a few border points out)."""
    found = []
    for lo, hi in ranges:
        group = labels[(ids >= lo) & (ids <= hi)]
        lab = set(group.tolist()) - {-1}
        found.append(lab.pop() if len(lab) == 1 and np.mean(group == -1) < 0.05 else None)
    return found


def test_face_on_finds_three_thick_streams(tmp_path):
    """Three arcs, thin in x-y (0.01 pc) but spread over +-0.3 pc in z: projected face-on (the
    default, thesis §4.4.4) each is one dense cluster; in 3-D the same particles are too sparse
    for eps = 0.05 pc and min_samples = 10 (about 2 neighbours each), so they are noise."""
    rng = np.random.default_rng(5)
    groups = []
    for k, phi in enumerate((0.3, 2.4, 4.5)):
        a = np.linspace(phi, phi + 0.6, 400)
        r = 3.0 + 0.5 * k
        g = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(-0.3, 0.3, len(a))])
        g[:, :2] += rng.normal(0, 0.01, (len(a), 2))
        groups.append(g)
    f, ranges = dense_scene(tmp_path, "three", groups)
    out, ids, labels = run_streams(f, str(tmp_path / "faceon"))
    assert out["options"]["space"] == "face-on"
    found = one_label_each(ids, labels, ranges)
    assert out["clusters"] == 3 and None not in found and len(set(found)) == 3
    out3, _, labels3 = run_streams(f, str(tmp_path / "3d"), "--space", "3d")
    assert np.mean(labels3 == -1) > 0.5


def test_projection_merges_streams_apart_in_z(tmp_path):
    """Two streams on the same x-y arc, 1 pc apart in z (20 eps): face-on they fall on top of
    each other and are one cluster; in 3-D they are two."""
    rng = np.random.default_rng(6)
    a = np.linspace(0.0, 0.8, 400)
    arc = np.column_stack([3.5 * np.cos(a), 3.5 * np.sin(a), np.zeros(len(a))])
    groups = [arc + (0, 0, z) + rng.normal(0, 0.01, arc.shape) for z in (-0.5, 0.5)]
    f, ranges = dense_scene(tmp_path, "stacked", groups)
    out, ids, labels = run_streams(f, str(tmp_path / "faceon"))
    assert out["clusters"] == 1
    out3, ids3, labels3 = run_streams(f, str(tmp_path / "3d"), "--space", "3d")
    found = one_label_each(ids3, labels3, ranges)
    assert out3["clusters"] == 2 and None not in found and found[0] != found[1]


def test_sky_view_superposes_streams_along_the_line_of_sight(tmp_path):
    """Two streams that are 1 pc apart along the observer's line of sight at the CND's
    orientation (i = 70, PA = 20, the defaults of thesis §4.4.3): on the sky they coincide
    (one cluster, "the tilt ... superposes streams"), face-on they are ~0.9 pc apart (two)."""
    rng = np.random.default_rng(7)
    rot = common.observer_rotation(70.0, 20.0)
    s = np.linspace(-0.5, 0.5, 400)
    sky = np.column_stack([s, np.full(len(s), 3.0), np.zeros(len(s))])   # observer frame X, Y, Z
    groups = [(sky + (0, 0, z) + rng.normal(0, 0.01, sky.shape)) @ rot for z in (-0.5, 0.5)]
    f, ranges = dense_scene(tmp_path, "los", groups)
    out, ids, labels = run_streams(f, str(tmp_path / "faceon"))
    found = one_label_each(ids, labels, ranges)
    assert out["clusters"] == 2 and None not in found and found[0] != found[1]
    outs, _, _ = run_streams(f, str(tmp_path / "sky"), "--space", "sky")
    assert outs["clusters"] == 1 and outs["options"]["inclination_deg"] == 70.0
