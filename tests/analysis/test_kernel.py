"""analysis.kernel.project against the projected kernel it sums.

- A particle wholly inside the image deposits exactly its weight (the renormalisation).
- A particle whose support is a million pixels wide (gas thrown far out keeps h of hundreds of
  pc over a map of a few pc): each pixel holds weight F(q)/h^2 at its centre's q, summed over
  the image alone; over its whole footprint the sum would need ~1e13 values."""
import numpy as np
import pytest

from analysis import kernel


def test_particle_inside_deposits_its_weight():
    image = kernel.project([0.1], [-0.2], [0.7], [3.0], (-2.0, 2.0, -2.0, 2.0), (64, 64))
    assert image.sum() * (4.0 / 64) ** 2 == pytest.approx(3.0, rel=1e-12)


def test_particle_wider_than_the_image():
    extent, n = (-1.0, 1.0, -1.0, 1.0), 50
    x, y, h, w = 0.3, -0.4, 1e6 * 2.0 / n, 5.0
    image = kernel.project([x], [y], [h], [w], extent, (n, n))
    centres = -1.0 + (np.arange(n) + 0.5) * 2.0 / n
    xc, yc = np.meshgrid(centres, centres)
    expected = w * kernel.projected_kernel(np.hypot(xc - x, yc - y) / h) / h ** 2
    assert image == pytest.approx(expected, rel=1e-12)
    assert expected.min() > 0
