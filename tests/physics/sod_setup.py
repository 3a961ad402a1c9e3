"""The Sod shock tube through the program: ICs, parameters, the exact Riemann solution (Toro
2009, chapter 4) and the per-particle errors. Shared by tests/physics/test_sod.py and
bench/hydro/run.py; its periodic-box SPH parameters also by tests/physics/test_gresho.py."""
import math
from pathlib import Path

import numpy as np

GAMMA = 5.0 / 3.0
LEFT = (1.0, 0.0, 1.0)     # rho, u, P
RIGHT = (0.125, 0.0, 0.1)
BOX = (2.0, 0.125, 0.125)  # periodic; second interface at x = 0 = 2, far from 0.6 < x < 1.4
T_END = 0.2
# The SPH of the periodic-box runs without gravity (this tube, the Gresho vortex): the adaptive
# Courant step, 64 +- 2 neighbours, alpha 0.75, no gas softening.
PERIODIC_SPH_PARAMETERS = {
    "PeriodicBoundariesOn": 1,
    "MaxSizeTimestep": 0.01,
    "MinSizeTimestep": 1e-7,
    "DesNumNgb": 64,
    "MaxNumNgbDeviation": 2,
    "ArtBulkViscConst": 0.75,
    "CourantFac": 0.15,
    "SofteningGas": 0,
}


class ExactRiemann:
    """Exact solution of the 1D Riemann problem for an ideal gas: Newton on p*, then sampling."""

    def __init__(self, left=LEFT, right=RIGHT, gamma=GAMMA):
        self.l, self.r, self.g = left, right, gamma
        self.cl = math.sqrt(gamma * left[2] / left[0])
        self.cr = math.sqrt(gamma * right[2] / right[0])
        p = 0.5 * (left[2] + right[2])
        for _ in range(100):
            fl, dfl = self._f(p, left, self.cl)
            fr, dfr = self._f(p, right, self.cr)
            p_new = max(1e-14, p - (fl + fr + right[1] - left[1]) / (dfl + dfr))
            done = abs(p_new - p) < 1e-15 * (p_new + p)
            p = p_new
            if done:
                break
        self.p_star = p
        fl, _ = self._f(p, left, self.cl)
        fr, _ = self._f(p, right, self.cr)
        self.u_star = 0.5 * (left[1] + right[1]) + 0.5 * (fr - fl)

    def _f(self, p, k, c):
        g = self.g
        rho, _, pk = k
        if p > pk:
            a, b = 2 / ((g + 1) * rho), (g - 1) / (g + 1) * pk
            q = math.sqrt(a / (b + p))
            return (p - pk) * q, q * (1 - (p - pk) / (2 * (b + p)))
        return (2 * c / (g - 1) * ((p / pk) ** ((g - 1) / (2 * g)) - 1),
                1 / (rho * c) * (p / pk) ** (-(g + 1) / (2 * g)))

    def star_density(self, k):
        g6 = (self.g - 1) / (self.g + 1)
        ratio = self.p_star / k[2]
        return k[0] * (ratio + g6) / (g6 * ratio + 1) if ratio > 1 else k[0] * ratio ** (1 / self.g)

    def shock_speed(self):
        g, (rho, u, p) = self.g, self.r
        return u + self.cr * math.sqrt((g + 1) / (2 * g) * self.p_star / p + (g - 1) / (2 * g))

    def sample(self, xi):
        """(rho, u, P) arrays at x/t = xi, for the right-moving shock and left rarefaction."""
        xi = np.asarray(xi, dtype=float)
        g = self.g
        g1, g2 = (g - 1) / (2 * g), 2 / (g + 1)
        (rl, ul, pl), (rr, ur, pr) = self.l, self.r
        rho, u, p = np.empty_like(xi), np.empty_like(xi), np.empty_like(xi)
        head, tail = ul - self.cl, self.u_star - self.cl * (self.p_star / pl) ** g1
        shock = self.shock_speed()
        regions = [
            (xi <= head, (rl, ul, pl)),
            ((xi > tail) & (xi <= self.u_star), (self.star_density(self.l), self.u_star, self.p_star)),
            ((xi > self.u_star) & (xi < shock), (self.star_density(self.r), self.u_star, self.p_star)),
            (xi >= shock, (rr, ur, pr)),
        ]
        for mask, (a, b, c) in regions:
            rho[mask], u[mask], p[mask] = a, b, c
        fan = (xi > head) & (xi <= tail)
        c = g2 + (g - 1) / (g + 1) / self.cl * (ul - xi[fan])
        rho[fan] = rl * c ** (2 / (g - 1))
        u[fan] = g2 * (self.cl + (g - 1) / 2 * ul + xi[fan])
        p[fan] = pl * c ** (2 * g / (g - 1))
        return rho, u, p


def lattice(spacing, x0, x1):
    n = [int(round((x1 - x0) / spacing)), int(round(BOX[1] / spacing)), int(round(BOX[2] / spacing))]
    i, j, k = np.meshgrid(*[np.arange(m) for m in n], indexing="ij")
    return np.stack([x0 + (i.ravel() + 0.5) * spacing, (j.ravel() + 0.5) * spacing,
                     (k.ravel() + 0.5) * spacing], axis=1)


def write_sod(directory, cells_per_unit, ranks_hint=None, extra_parameters=None):
    """ICs (left lattice 1/cells_per_unit, right 2/cells_per_unit, equal masses) and the
    parameter file in `directory`; returns the parameter file's path."""
    from analysis import snapshot
    from support import write_parameters

    directory = Path(directory)
    a = 1.0 / cells_per_unit
    left, right = lattice(a, 0.0, 1.0), lattice(2 * a, 1.0, 2.0)
    pos = np.concatenate([left, right])
    n = len(pos)
    mass = np.full(n, LEFT[0] * a ** 3)
    u = np.concatenate([np.full(len(left), LEFT[2] / ((GAMMA - 1) * LEFT[0])),
                        np.full(len(right), RIGHT[2] / ((GAMMA - 1) * RIGHT[0]))])
    parts = {0: dict(Coordinates=pos, Velocities=np.zeros_like(pos), Masses=mass,
                     ParticleIDs=np.arange(1, n + 1, dtype=np.uint32), InternalEnergy=u)}
    snapshot.write_snapshot(str(directory / "ics"), parts, header={"BoxSize": BOX[0]}, fmt=3, double_precision=True)
    values = {
        "InitCondFile": "ics.hdf5",
        "BoxSize": "%g %g %g" % BOX,
        "TimeMax": T_END,
        "TimeBetSnapshot": T_END,
        "TimeOfFirstSnapshot": T_END,
        **PERIODIC_SPH_PARAMETERS,
    }
    values.update(extra_parameters or {})
    return write_parameters(directory / "sod.param", values)


def read_final(directory):
    from analysis import snapshot

    paths = sorted(Path(directory, "out").glob("snapshot_*.hdf5"))
    header, parts = snapshot.read_snapshot(str(paths[-1]))
    gas = parts[0]
    order = np.argsort(gas["ParticleIDs"])
    return header, {k: v[order] for k, v in gas.items()}


def errors(gas, t=T_END):
    """Per-particle L1 of rho, v_x, P over 0.6 < x < 1.4, and the shock and contact positions
    with the mean h there (the largest x with rho above the mid level of each jump)."""
    ex = ExactRiemann()
    x, rho, vx = gas["Coordinates"][:, 0], gas["Density"], gas["Velocities"][:, 0]
    p = (GAMMA - 1) * rho * gas["InternalEnergy"]
    h = gas["SmoothingLength"]
    sel = (x > 0.6) & (x < 1.4)
    e_rho, e_u, e_p = ex.sample((x[sel] - 1.0) / t)
    out = dict(l1_rho=np.mean(np.abs(rho[sel] - e_rho)), l1_v=np.mean(np.abs(vx[sel] - e_u)),
               l1_p=np.mean(np.abs(p[sel] - e_p)), n=int(sel.sum()))
    rho_l, rho_r = ex.star_density(ex.l), ex.star_density(ex.r)

    def crossing(level, lo, hi):
        inside = (x > lo) & (x < hi) & (rho > level)
        best = x[inside].max() if inside.any() else lo
        near = np.abs(x - best) < 0.02
        return best, h[near].mean()

    out["shock"], out["h_shock"] = crossing(0.5 * (rho_r + RIGHT[0]), 1.0, 1.6)
    out["contact"], out["h_contact"] = crossing(0.5 * (rho_l + rho_r), 1.0, out["shock"] - 0.01)
    out["shock_exact"] = 1.0 + ex.shock_speed() * t
    out["contact_exact"] = 1.0 + ex.u_star * t
    tail = 1.0 + (ex.u_star - math.sqrt(GAMMA * ex.p_star / rho_l)) * t
    plateau = (x > tail + 0.02) & (x < out["contact_exact"] - 0.03)
    out["plateau_rho"] = rho[plateau].mean()
    out["plateau_rho_exact"] = rho_l
    return out
