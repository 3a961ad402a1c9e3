#!/usr/bin/env python3
"""Glass initial conditions: equal-mass particles in a periodic unit box with uniform SPH
density and no preferred direction (the cubic lattice has both the density and the
anisotropy: a blast runs ahead along its diagonals).

A tile of n_side^3 particles starts from uniform random positions (seeded) and relaxes as
isothermal SPH gas (P = c^2 rho; the Wendland C2 kernel, with the support that holds
DesNumNgb neighbours at the uniform density) in the overdamped limit: each iteration moves
every particle by tau a_i, a_i = -c^2 sum_j m (1/rho_i + 1/rho_j) grad_i W(r_ij, h) (the SPH
pressure force with P_i/rho_i^2 = c^2/rho_i), velocity damping at its strongest. Its
equilibrium is uniform rho_i; the density noise of the random start decays like a
diffusion with D = tau c^2 per iteration (a wavelength lambda in (lambda/2 pi)^2 / D
iterations). The cubic spline would pair particles at 64 neighbours (found: a 16^3 tile
relaxed with it had pairs 0.1 spacings apart, and its density noise grew again after 150
iterations), the pairing instability Wendland kernels do not have (Dehnen & Aly 2012); the
tile's quality is measured with the cubic spline, the kernel of the runs: a random start
has a density rms of 23%, the 32^3 tile after 400 iterations 0.25%, with no pair closer
than 0.85 spacings. Tiles are periodic, so `replicate` stacks k^3 of them for larger runs.

Tiles are cached in build/ics-cache/glass_<n>_seed<s>_it<iterations>.npy, regenerated bit
for bit from (n, seed, iterations) when missing. The 32^3 tile of seed 1 takes 2 minutes of
CPU (111 s; 4.5 min wall on the shared machine), more than make test may spend, so it is
also committed, in single precision (393 KB): ics/glass_32_seed1.npy, what tile(32) returns.
`python3 ics/glass.py -n 32 --check` regenerates it and compares.

    /usr/bin/python3 ics/glass.py -n 32 --seed 1    # makes (or reads) the tile, prints its quality
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

CACHE = ROOT / "build/ics-cache"
COMMITTED = {(32, 1, 400): Path(__file__).resolve().parent / "glass_32_seed1.npy"}
DES_NUM_NGB = 64
ITERATIONS = 400
# tau c^2 = TAU h^2 (h the support): the overdamped step is stable while tau omega^2 < 2 for
# the shortest modes the kernel resolves; with 0.03 the density rms of 16^3 and 32^3 tiles
# falls monotonically.
TAU = 0.03


def cubic_spline(q):
    """Gadget-2's cubic spline w(q) for support 1 (thesis eq. 2.3, analysis.kernel) and dw/dq."""
    from analysis.kernel import cubic_spline as w

    dw = np.where(q < 0.5, -12 * q + 18 * q**2, -6 * np.clip(1 - q, 0, None) ** 2)
    return w(q), 8 / math.pi * np.where(q < 1, dw, 0.0)


def wendland_c2(q):
    """Wendland C2 (Dehnen & Aly 2012, 3D) w(q) = 21/(2 pi) (1-q)^4 (1+4q) and dw/dq."""
    c = np.clip(1 - q, 0, None)
    return 21 / (2 * math.pi) * c**4 * (1 + 4 * q), 21 / (2 * math.pi) * (-20 * q) * c**3


RELAXATION_KERNEL = wendland_c2


def support(n, des_num_ngb=DES_NUM_NGB, box=1.0):
    """The kernel support that holds des_num_ngb of n particles at uniform density in a box."""
    return box * (3.0 * des_num_ngb / (4.0 * math.pi * n)) ** (1.0 / 3.0)


def pairs_within(pos, h, box=1.0):
    """Pairs (i < j) closer than h in the periodic box, with the separation x_i - x_j."""
    from scipy.spatial import cKDTree

    # boxsize wants positions in [0, box): fold the rare value that rounds to box itself
    pos = np.where(pos >= box, pos - box, pos)
    ij = cKDTree(pos, boxsize=box).query_pairs(h, output_type="ndarray")
    d = pos[ij[:, 0]] - pos[ij[:, 1]]
    d -= box * np.round(d / box)
    return ij[:, 0], ij[:, 1], d


def density(pos, h, box=1.0, kernel=cubic_spline):
    """SPH density (fixed support h, mass box^3 in all) of every particle, and the pairs."""
    n = len(pos)
    i, j, d = pairs_within(pos, h, box)
    m = box**3 / n
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    w, _ = kernel(r / h)
    rho = np.full(n, m * kernel(np.zeros(1))[0][0] / h**3)
    rho += np.bincount(i, m * w / h**3, n) + np.bincount(j, m * w / h**3, n)
    return rho, (i, j, d, r)


def relax(pos, iterations=ITERATIONS, des_num_ngb=DES_NUM_NGB, box=1.0, log=None):
    """Overdamped isothermal SPH relaxation of `pos` (module docstring); returns the positions."""
    n = len(pos)
    h = support(n, des_num_ngb, box)
    m = box**3 / n
    tau = TAU * h * h  # c = 1
    for it in range(iterations):
        rho, (i, j, d, r) = density(pos, h, box, RELAXATION_KERNEL)
        _, dw = RELAXATION_KERNEL(r / h)
        # a_i = -sum_j m (1/rho_i + 1/rho_j) dW/dr (x_i - x_j)/r; dW/dr = dw/dq / h^4
        f = (m * (1 / rho[i] + 1 / rho[j]) * dw / h**4 / np.maximum(r, 1e-12 * h))[:, None] * d
        acc = np.empty_like(pos)
        for k in range(3):
            acc[:, k] = -np.bincount(i, f[:, k], n) + np.bincount(j, f[:, k], n)
        pos = (pos + tau * acc) % box
        if log and (it % 50 == 0 or it == iterations - 1):
            log(f"  iteration {it:4d}: density rms {np.std(rho) / np.mean(rho):.4%}")
    return pos


def make_tile(n_side, seed=1, iterations=ITERATIONS, log=None):
    rng = np.random.default_rng(seed)
    return relax(rng.random((n_side**3, 3)), iterations, log=log)


def tile(n_side, seed=1, iterations=ITERATIONS, cache=CACHE, log=None):
    """The relaxed n_side^3 glass tile of the periodic unit box: the committed one, or from
    the cache, or made."""
    committed = COMMITTED.get((n_side, seed, iterations))
    if committed is not None and committed.exists():
        return np.load(committed).astype(np.float64)
    path = Path(cache) / f"glass_{n_side}_seed{seed}_it{iterations}.npy"
    if path.exists():
        return np.load(path)
    pos = make_tile(n_side, seed, iterations, log=log)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npy")
    np.save(tmp, pos)
    tmp.replace(path)  # atomic: a test running beside a generation never reads half a file
    return pos


def replicate(positions, copies):
    """copies^3 shifted copies of a periodic unit-box tile, scaled back into the unit box."""
    shifts = np.stack(np.meshgrid(*[np.arange(copies)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    return ((positions[None, :, :] + shifts[:, None, :]).reshape(-1, 3)) / copies


def glass(n_side, tile_side=32, seed=1):
    """An n_side^3 glass of the periodic unit box: (n_side / tile_side)^3 copies of the tile
    (n_side <= tile_side: the n_side^3 tile itself)."""
    if n_side <= tile_side:
        return tile(n_side, seed)
    if n_side % tile_side:
        raise ValueError(f"glass: {n_side} particles per side is not a multiple of the tile's {tile_side}")
    return replicate(tile(tile_side, seed), n_side // tile_side)


def quality(pos, des_num_ngb=DES_NUM_NGB):
    """(density rms, smallest pair separation / mean spacing) at DesNumNgb neighbours."""
    n = len(pos)
    rho, (_, _, _, r) = density(pos, support(n, des_num_ngb))
    return float(np.std(rho) / np.mean(rho)), float(r.min() * n ** (1.0 / 3.0))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-n", type=int, default=32, help="particles per side of the tile (default 32)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random start (default 1)")
    ap.add_argument("--iterations", type=int, default=ITERATIONS)
    ap.add_argument("--check", action="store_true", help="regenerate the committed tile and compare")
    a = ap.parse_args(argv)
    if a.check:
        committed = COMMITTED[(a.n, a.seed, a.iterations)]
        made = make_tile(a.n, a.seed, a.iterations, log=print)
        d = np.load(committed) - made
        d -= np.round(d)
        print(f"{committed}: largest difference from the regenerated tile {np.abs(d).max():.3g} (box units)")
        return
    pos = tile(a.n, a.seed, a.iterations, log=print)
    rms, closest = quality(pos)
    print(f"glass {a.n}^3 (seed {a.seed}): density rms {rms:.4%}, closest pair {closest:.3f} spacings")


if __name__ == "__main__":
    main()
