"""The glass of ics/glass.py (the Sedov test's initial particles): the relaxation
turns Poisson noise into uniform SPH density without pairing, reproducibly from its seed, and
the committed 32^3 tile is such a glass.

Tolerances: a uniform random (Poisson) start has a cubic-spline density rms of about 23% at
64 neighbours; the relaxed tiles reach 0.25% (16^3 after 300 iterations, 32^3 after 400), so
1% after 100 iterations of a 16^3 tile and 0.5% for the committed tile fail a relaxation that
does not work, or one that stopped early, with a margin for other seeds. Pairing (the
cubic spline's instability) puts pairs 0.1 spacings apart; a glass has none closer than
0.8, so 0.5 spacings."""
import numpy as np

from ics import glass


def test_relaxation_makes_a_glass():
    rng = np.random.default_rng(7)
    start = rng.random((16**3, 3))
    rms_random, _ = glass.quality(start)
    assert rms_random > 0.15
    rms, closest = glass.quality(glass.relax(start, iterations=100))
    assert rms < 0.01
    assert closest > 0.5


def test_generation_is_reproducible():
    a = glass.make_tile(8, seed=3, iterations=20)
    assert np.array_equal(a, glass.make_tile(8, seed=3, iterations=20))
    assert not np.array_equal(a, glass.make_tile(8, seed=4, iterations=20))


def test_committed_tile():
    pos = glass.tile(32)
    assert pos.shape == (32**3, 3)
    assert pos.min() >= 0 and pos.max() < 1
    rms, closest = glass.quality(pos)
    assert rms < 0.005
    assert closest > 0.5


def test_replicated_glass_is_periodic():
    # 2^3 copies of the tile at half size: each eighth of the box holds one, and the density
    # across the seams is that of the tile (the tile is periodic)
    tile = glass.tile(32)
    stack = glass.replicate(tile, 2)
    assert stack.min() >= 0 and stack.max() < 1
    counts = np.histogramdd(stack, bins=2, range=[(0, 1)] * 3)[0]
    assert (counts == len(tile)).all()
    rms, closest = glass.quality(stack)
    assert rms < 0.005 and closest > 0.5
