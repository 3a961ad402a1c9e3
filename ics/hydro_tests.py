#!/usr/bin/env python3
"""Initial conditions, exact solutions and measures of the SPH validation problems
(Sedov, Evrard, external pressure), in code units with G = 1 where gravity matters:

  sedov   Sedov-Taylor blast: rho = 1 on a cubic lattice (or a glass, --glass: ics/glass.py)
          in a periodic unit box, cold (u = --u-background), energy E in the particles
          around the centre by kernel weighting. R(t) = xi (E t^2 / rho)^(1/5), xi from the
          self-similar solution (sedov_xi: 1.1517 for gamma = 5/3).
  evrard  Evrard (1988) collapse: M = R = 1, rho = 1 / (2 pi r) for r < 1, u = 0.05, at rest
          (a lattice sphere stretched radially, r -> r^(3/2), so that M(<r) = r^2).
  sphere  uniform sphere of radius R and density rho at rest on a cubic lattice, with U =
          c_s^2 (isothermal gas: the U block holds c_s^2, docs/formats.md), for the
          external-pressure test: P = rho c_s^2.
  gresho  Gresho-Chan (1990) vortex in a thin periodic slab on a cubic lattice (gresho_ics;
          a library function only, for tests/physics/test_gresho.py): the shear flow that
          shows the artificial viscosity's strength and the Balsara switch.

    /usr/bin/python3 ics/hydro_tests.py sedov -n 32 -o sedov          # writes sedov.hdf5
    /usr/bin/python3 ics/hydro_tests.py sedov -n 64 --glass -o sedov  # 2^3 copies of the glass tile
    /usr/bin/python3 ics/hydro_tests.py evrard -n 4000 -o evrard
    /usr/bin/python3 ics/hydro_tests.py sphere -n 8000 --cs 1 -o sphere

Lattices need no random numbers; --seed (where given) jitters them reproducibly.
"""
import argparse
import functools
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

GAMMA = 5.0 / 3.0
DES_NUM_NGB = 64  # Gadget-2's DesNumNgb: the kernel support that holds the blast energy


def cubic_spline(q):
    """Gadget-2's cubic spline for h = 1 (thesis eq. 2.3), the kernel of the energy deposit."""
    from analysis.kernel import cubic_spline as w

    return w(q)


def kernel_support(particle_mass, rho, des_num_ngb=DES_NUM_NGB):
    """h of eq. 2.4: (4 pi/3) h^3 rho = DesNumNgb m."""
    return (3.0 * des_num_ngb * particle_mass / (4.0 * math.pi * rho)) ** (1.0 / 3.0)


def cubic_lattice(n_side, length=1.0):
    """Cell centres of an n_side^3 cubic lattice filling [0, length)^3, x fastest."""
    a = length / n_side
    c = (np.arange(n_side) + 0.5) * a
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)


def lattice_ball(n_target, radius=1.0):
    """Points of a cubic lattice inside a sphere of `radius` about 0, the spacing chosen so that
    about n_target fall inside; returns (positions, spacing)."""
    spacing = radius * (4.0 * math.pi / 3.0 / n_target) ** (1.0 / 3.0)
    n_side = int(math.ceil(2.0 * radius / spacing)) + 2
    # A lattice point at the centre (odd offsets keep the ball symmetric under x -> -x).
    c = (np.arange(n_side) - (n_side - 1) / 2.0) * spacing
    z, y, x = np.meshgrid(c, c, c, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    return pos[np.einsum("ij,ij->i", pos, pos) < radius * radius], spacing


def jitter(pos, amplitude, seed):
    if amplitude > 0:
        rng = np.random.default_rng(seed)
        pos = pos + rng.uniform(-amplitude, amplitude, pos.shape)
    return pos


# --- Sedov-Taylor ----------------------------------------------------------------------------

@functools.lru_cache(maxsize=4)
def sedov_profiles(gamma=GAMMA, n_steps=4000, lam_min=1e-3):
    """The self-similar blast (Sedov 1959) in units of the shock: lambda = r/R, and
    rho/rho_0 = D, v / Rdot = U, p / (rho_0 Rdot^2) = P, integrated with RK4 from the strong
    shock (Rankine-Hugoniot: U = 2/(g+1), D = (g+1)/(g-1), P = 2/(g+1)) inward.

    With R = xi (E t^2/rho_0)^(1/5), Rdot = 2R/(5t) and Rddot = -3/2 Rdot^2/R, the equations
    of mass, momentum and entropy (d/dt ln(p rho^-g) = 0) become, with w = U - lambda:
        w D' + D U' = -2 D U / lambda
        w U' + P'/D = 3/2 U
        w P' - g P w D'/D = 3 P
    Returns (lambda, D, U, P) from 1 down to lam_min."""
    g = gamma

    def rhs(lam, y):
        d, u, p = y
        w = u - lam
        a = np.array([[w, d, 0.0], [0.0, w, 1.0 / d], [-g * p * w / d, 0.0, w]])
        b = np.array([-2.0 * d * u / lam, 1.5 * u, 3.0 * p])
        return np.linalg.solve(a, b)

    # Steps uniform in ln(lambda): the profiles vary as powers of lambda near the centre.
    s = np.linspace(0.0, math.log(lam_min), n_steps + 1)
    y = np.array([(g + 1) / (g - 1), 2 / (g + 1), 2 / (g + 1)])
    out = [y]
    for k in range(n_steps):
        ds = s[k + 1] - s[k]
        f = lambda sv, yv: math.exp(sv) * rhs(math.exp(sv), yv)  # d/ds = lambda d/dlambda
        k1 = f(s[k], y)
        k2 = f(s[k] + ds / 2, y + ds / 2 * k1)
        k3 = f(s[k] + ds / 2, y + ds / 2 * k2)
        k4 = f(s[k + 1], y + ds * k3)
        y = y + ds / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y)
    out = np.array(out)
    return np.exp(s), out[:, 0], out[:, 1], out[:, 2]


@functools.lru_cache(maxsize=4)
def sedov_xi(gamma=GAMMA):
    """xi of R = xi (E t^2/rho)^(1/5): the blast energy E = 4 pi rho Rdot^2 R^3 I with
    I = int_0^1 lambda^2 (D U^2/2 + P/(g-1)) dlambda and Rdot^2 R^3 = (4/25) R^5/t^2, so
    xi = (25 / (16 pi I))^(1/5): 1.1517 for gamma = 5/3, 1.0328 for 7/5 (Kamm & Timmes 2007)."""
    lam, d, u, p = sedov_profiles(gamma)
    f = lam**2 * (0.5 * d * u**2 + p / (gamma - 1))
    integral = -np.trapz(f, lam)  # lam decreases; the part below lam_min is ~1e-9
    return (25.0 / (16.0 * math.pi * integral)) ** 0.2


def sedov_radius(t, energy=1.0, rho=1.0, gamma=GAMMA):
    return sedov_xi(gamma) * (energy * t * t / rho) ** 0.2


def sedov_ics(n_side, energy=1.0, rho=1.0, u_background=1e-6, des_num_ngb=DES_NUM_NGB, seed=None,
              jitter_fraction=0.0, glass=False):
    """A periodic unit box of n_side^3 equal-mass particles at rest, on a cubic lattice or
    (glass=True) a glass (ics/glass.py: copies of its 32^3 tile, made with `seed`); the blast
    energy goes to the particles within the kernel support h_b around the centre (0.5, 0.5, 0.5),
    in proportion to W(r, h_b) (Gadget-2's cubic spline), h_b the radius that holds des_num_ngb
    particles at the lattice density. Returns dict(pos, vel, mass, u, box, h_blast)."""
    if glass:
        from ics import glass as glasses

        pos = glasses.glass(n_side, seed=1 if seed is None else seed)
    else:
        pos = cubic_lattice(n_side)
    pos = jitter(pos, jitter_fraction / n_side, seed) % 1.0
    n = len(pos)
    mass = np.full(n, rho / n)
    h_b = kernel_support(rho / n, rho, des_num_ngb)
    r = np.linalg.norm(pos - 0.5, axis=1)
    w = cubic_spline(r / h_b)
    u = np.full(n, u_background)
    u += energy * w / np.sum(mass * w)  # sum m u over the blast = E
    return dict(pos=pos, vel=np.zeros_like(pos), mass=mass, u=u, box=1.0, h_blast=h_b)


def radial_bins(pos, values, weights, centre, box, width, r_max):
    """Weighted means of `values` in spherical shells of `width` around `centre` (periodic box
    of side `box`, or None); returns (bin centres, means) of the non-empty shells."""
    d = pos - centre
    if box:
        d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=1)
    edges = np.arange(0.0, r_max + width, width)
    idx = np.digitize(r, edges) - 1
    keep = (idx >= 0) & (idx < len(edges) - 1)
    wsum = np.bincount(idx[keep], weights[keep], len(edges) - 1)
    vsum = np.bincount(idx[keep], weights[keep] * values[keep], len(edges) - 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    full = wsum > 0
    return centres[full], vsum[full] / wsum[full]


def profile_shock(r, rho, rho0=1.0):
    """The two shock-radius estimators of a spherically averaged density profile rho(r)
    (r increasing): the density peak, refined by the parabola through the peak and its two
    neighbours, and the outer half-jump radius, where rho falls to (peak + rho0)/2 outside
    the peak (linear between the two samples around it; the Sod test's definition of its
    shock position, tests/physics/sod_setup.py). Returns dict(peak_radius, peak, half_radius)."""
    k = int(np.argmax(rho))
    radius = r[k]
    if 0 < k < len(r) - 1:
        y0, y1, y2 = rho[k - 1], rho[k], rho[k + 1]
        curvature = y0 - 2 * y1 + y2
        if curvature < 0:  # the vertex, for samples a uniform `width` apart
            width = 0.5 * (r[k + 1] - r[k - 1])
            radius = r[k] + 0.5 * width * (y0 - y2) / curvature
    level = 0.5 * (rho[k] + rho0)
    below = np.nonzero(rho[k:] < level)[0]
    half = np.nan
    if len(below):
        j = k + below[0]
        half = float(np.interp(level, [rho[j], rho[j - 1]], [r[j], r[j - 1]]))
    return dict(peak_radius=float(radius), peak=float(rho[k]), half_radius=half)


def shock_radius(pos, density, mass, centre=(0.5, 0.5, 0.5), box=1.0, width=None, r_max=0.5, rho0=1.0):
    """profile_shock of a blast snapshot's mass-weighted mean SPH density in spherical shells
    of `width` (default half the mean interparticle spacing) around the centre."""
    if width is None:
        width = 0.5 * box / len(pos) ** (1.0 / 3.0)
    r, rho = radial_bins(pos, density, mass, np.asarray(centre), box, width, r_max)
    return profile_shock(r, rho, rho0)


AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
DIAGONALS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) / math.sqrt(3)


def shock_anisotropy(pos, density, mass, centre=(0.5, 0.5, 0.5), box=1.0, cone_degrees=20.0, rho0=1.0):
    """The half-jump shock radius of the particles within cone_degrees of the diagonals over
    that within the cones about the axes, minus 1: a cubic lattice's blast is not spherical
    (at 64^3 R_half is 1.5% smaller on the diagonals, the density peak 8% larger), a
    glass's is (within 0.25%)."""
    d = pos - np.asarray(centre)
    d -= box * np.round(d / box)
    unit = d / np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
    cosine = math.cos(math.radians(cone_degrees))
    radii = []
    for directions in (DIAGONALS, AXES):
        near = (unit @ directions.T).max(axis=1) > cosine
        radii.append(shock_radius(pos[near], density[near], mass[near], centre, box,
                                  width=0.5 * box / len(pos) ** (1.0 / 3.0), rho0=rho0)["half_radius"])
    return radii[0] / radii[1] - 1


def sedov_density(r, t, energy=1.0, rho=1.0, gamma=GAMMA):
    """The exact density at radii r and time t (rho outside the shock)."""
    lam, d, _, _ = sedov_profiles(gamma)
    x = np.asarray(r, dtype=float) / sedov_radius(t, energy, rho, gamma)
    return rho * np.where(x < 1.0, np.interp(x, lam[::-1], d[::-1]), 1.0)


def smoothed_density(s, r, rho, h):
    """The cubic-spline kernel estimate of a spherically symmetric density rho(r) (given on
    the fine, increasing grid r) at radius s: int rho(|x|) W(|x - s e|, h) d^3x, which with
    d = |x - s e| as variable is (2 pi/s) int r rho(r) [Q(r + s) - Q(|r - s|)] dr,
    Q(d) = int_0^d W(x) x dx = (8/(pi h)) q(d/h), q(u) = int_0^min(u,1) w(v) v dv."""
    v = np.linspace(0.0, 1.0, 2001)
    q = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] * cubic_spline(v[1:]) + v[:-1] * cubic_spline(v[:-1])) * np.diff(v))])
    Q = lambda d: np.interp(d / h, v, q) / h  # cubic_spline() holds the 8/pi
    return 2.0 * math.pi / s * np.trapz(r * rho * (Q(r + s) - Q(np.abs(r - s))), r)


def adaptive_smoothed_density(s, t, particle_mass, des_num_ngb=DES_NUM_NGB, energy=1.0, rho=1.0, gamma=GAMMA):
    """The SPH estimate of the exact density at radius s by a particle there: the kernel
    smoothing (smoothed_density) with that particle's own support h, which SPH sets by
    (4 pi/3) h^3 rho = DesNumNgb m (eq. 2.4 with the mean mass): fewer neighbours, a wider
    kernel, so ahead of the shock h is (4)^(1/3) = 1.6 times the h of the compressed shell.
    Solved by fixed-point iteration on h (converges: rho_smoothed changes slowly with h).
    Returns (density, h)."""
    h = kernel_support(particle_mass, rho, des_num_ngb)
    for _ in range(30):
        r = np.linspace(max(s - h, 0.0), s + h, 4001)
        value = smoothed_density(s, r, sedov_density(r, t, energy, rho, gamma), h)
        h_new = kernel_support(particle_mass, value, des_num_ngb)
        if abs(h_new - h) < 1e-6 * h:
            break
        h = 0.5 * (h + h_new)  # damped: the undamped map can overshoot at the steep front
    return value, h


def smoothed_sedov_shock(t, particle_mass, des_num_ngb=DES_NUM_NGB, energy=1.0, rho=1.0, gamma=GAMMA,
                         samples=141):
    """profile_shock of the exact density as SPH particles of mass particle_mass would
    estimate it (adaptive_smoothed_density): what each estimator returns for a perfect solver
    at this resolution. Most of the swept-up mass sits in a shell a few percent of R thick
    behind the shock, so the smoothed profile peaks inside R by a part of h (-3.3% of R at
    64^3 and t = 0.02, -2.6% at 0.06) and its outer half-jump lies outside R (+1.7%, +0.8%);
    both biases fall with h/R (at 32^3: -3.8% and +5.5% at t = 0.02)."""
    R = sedov_radius(t, energy, rho, gamma)
    h0 = kernel_support(particle_mass, rho, des_num_ngb)
    s = np.linspace(max(R - 1.2 * h0, 0.5 * h0), R + 1.2 * h0, samples)
    profile = np.array([adaptive_smoothed_density(x, t, particle_mass, des_num_ngb, energy, rho, gamma)[0]
                        for x in s])
    return profile_shock(s, profile, rho)


# --- Evrard ---------------------------------------------------------------------------------

def evrard_ics(n_target, mass=1.0, radius=1.0, u=0.05, seed=None, jitter_fraction=0.0):
    """Evrard (1988): rho = M / (2 pi R^2 r) inside R, u = 0.05 G M / R, at rest. A uniform
    lattice ball (M(<s) = s^3) mapped by r = s^(3/2) (M(<r) = r^2), which keeps the mass per
    particle equal. Returns dict(pos, vel, mass, u); potential energy -2/3 G M^2/R."""
    pos, spacing = lattice_ball(n_target)
    pos = jitter(pos, jitter_fraction * spacing, seed)
    s = np.linalg.norm(pos, axis=1)
    s = np.where(s > 0, s, 1.0)
    pos = pos * (np.sqrt(s) * radius)[:, None]  # |x| -> |x|^(3/2) R
    n = len(pos)
    return dict(pos=pos, vel=np.zeros_like(pos), mass=np.full(n, mass / n), u=np.full(n, u))


# --- uniform sphere (external pressure) ----------------------------------------------------

def uniform_sphere(n_target, radius=1.0, rho=1.0, cs=1.0):
    """A uniform sphere at rest on a cubic lattice, U = c_s^2 (isothermal). Returns
    dict(pos, vel, mass, u, pressure)."""
    pos, _ = lattice_ball(n_target, radius)
    n = len(pos)
    m = rho * 4.0 * math.pi / 3.0 * radius**3 / n
    return dict(pos=pos, vel=np.zeros_like(pos), mass=np.full(n, m), u=np.full(n, cs * cs), pressure=rho * cs * cs)


def mass_radius(pos, mass, fraction=0.9, centre=None):
    """The radius about the centre of mass (or `centre`) that encloses `fraction` of the mass."""
    if centre is None:
        centre = (pos * mass[:, None]).sum(axis=0) / mass.sum()
    r = np.linalg.norm(pos - centre, axis=1)
    order = np.argsort(r)
    cumulative = np.cumsum(mass[order]) / mass.sum()
    return float(np.interp(fraction, cumulative, r[order]))


# --- writing --------------------------------------------------------------------------------

def gresho_velocity(r):
    """The azimuthal velocity of the Gresho-Chan (1990) vortex: 5r (r < 0.2), 2 - 5r (r < 0.4),
    0 beyond; with rho = 1 and the pressure of gresho_pressure it is a stationary solution
    of the Euler equations (dP/dr = rho v^2 / r) for any gamma."""
    r = np.asarray(r, dtype=float)
    return np.where(r < 0.2, 5.0 * r, np.where(r < 0.4, 2.0 - 5.0 * r, 0.0))


def gresho_pressure(r):
    """P(r) of the Gresho vortex (Gresho & Chan 1990; Springel 2010 sec. 8.4): 5 + 12.5 r^2,
    9 + 12.5 r^2 - 20 r + 4 ln(5 r), 3 + 4 ln 2, the integral of v^2 / r, continuous."""
    r = np.asarray(r, dtype=float)
    mid = 9.0 + 12.5 * r**2 - 20.0 * r + 4.0 * np.log(np.maximum(5.0 * r, 1e-300))
    return np.where(r < 0.2, 5.0 + 12.5 * r**2, np.where(r < 0.4, mid, 3.0 + 4.0 * math.log(2.0)))


def gresho_ics(n_side, n_z, gamma=GAMMA):
    """The Gresho vortex about (0.5, 0.5) in a periodic slab 1 x 1 x n_z/n_side: a cubic lattice
    of spacing 1/n_side (n_z layers, uniform in z), rho = 1, v_phi and u = P / ((gamma-1) rho)
    at each particle. Returns pos, vel, mass, u and the box sides."""
    d = 1.0 / n_side
    i, j, k = np.meshgrid(np.arange(n_side), np.arange(n_side), np.arange(n_z), indexing="ij")
    pos = np.stack([(i.ravel() + 0.5) * d, (j.ravel() + 0.5) * d, (k.ravel() + 0.5) * d], axis=1)
    dx, dy = pos[:, 0] - 0.5, pos[:, 1] - 0.5
    r = np.hypot(dx, dy)
    vphi = gresho_velocity(r)
    rinv = np.where(r > 0, 1.0 / np.maximum(r, 1e-300), 0.0)
    vel = np.stack([-vphi * dy * rinv, vphi * dx * rinv, np.zeros_like(r)], axis=1)
    return dict(pos=pos, vel=vel, mass=np.full(len(r), d**3), u=gresho_pressure(r) / (gamma - 1),
                box=(1.0, 1.0, n_z * d))


def write_gas(base, ics, box=0.0, fmt=3):
    """Writes the gas of `ics` (pos, vel, mass, u) as type 0 at `base` (+ .hdf5 for HDF5, the
    analysis/snapshot.py writer, double precision); returns the file name."""
    from analysis import snapshot

    n = len(ics["mass"])
    gas = dict(Coordinates=ics["pos"], Velocities=ics["vel"], Masses=ics["mass"], InternalEnergy=ics["u"],
               ParticleIDs=np.arange(1, n + 1, dtype=np.uint32))
    names = snapshot.write_snapshot(str(base), {0: gas}, header={"BoxSize": box}, fmt=fmt, double_precision=True)
    return names[0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="problem", required=True)
    s = sub.add_parser("sedov", help="Sedov-Taylor blast in a periodic unit box")
    s.add_argument("-n", type=int, default=64, help="particles per side of the lattice (default 64)")
    s.add_argument("--energy", type=float, default=1.0, help="blast energy E (default 1)")
    s.add_argument("--u-background", type=float, default=1e-6, help="u of the cold gas (default 1e-6)")
    s.add_argument("--jitter", type=float, default=0.0, help="random offsets up to this x spacing (default 0)")
    s.add_argument("--seed", type=int, default=1, help="seed of the jitter and the glass (default 1)")
    s.add_argument("--glass", action="store_true", help="a glass (ics/glass.py) instead of the lattice")
    e = sub.add_parser("evrard", help="Evrard (1988) collapse, M = R = G = 1")
    e.add_argument("-n", type=int, default=10000, help="about this many particles (default 10000)")
    e.add_argument("--u", type=float, default=0.05, help="specific thermal energy (default 0.05)")
    e.add_argument("--jitter", type=float, default=0.0, help="random offsets up to this x spacing (default 0)")
    e.add_argument("--seed", type=int, default=1, help="seed of the jitter (default 1)")
    p = sub.add_parser("sphere", help="uniform isothermal sphere (external-pressure test)")
    p.add_argument("-n", type=int, default=8000, help="about this many particles (default 8000)")
    p.add_argument("--radius", type=float, default=1.0, help="radius (default 1)")
    p.add_argument("--rho", type=float, default=1.0, help="density (default 1)")
    p.add_argument("--cs", type=float, default=1.0, help="isothermal sound speed (default 1): U = cs^2")
    for q in (s, e, p):
        q.add_argument("--format", type=int, default=3, choices=(1, 3), help="1: Gadget format 1, 3: HDF5 (default)")
        q.add_argument("-o", "--output", required=True, help="IC file to write (HDF5: the name without .hdf5)")
    a = ap.parse_args(argv)
    if a.problem == "sedov":
        ics = sedov_ics(a.n, a.energy, u_background=a.u_background, seed=a.seed, jitter_fraction=a.jitter,
                        glass=a.glass)
        name = write_gas(a.output, ics, box=1.0, fmt=a.format)
        print(f"{name}: {len(ics['mass'])} particles, blast kernel h = {ics['h_blast']:.5g}, "
              f"xi(5/3) = {sedov_xi():.5f}")
    elif a.problem == "evrard":
        ics = evrard_ics(a.n, u=a.u, seed=a.seed, jitter_fraction=a.jitter)
        name = write_gas(a.output, ics, fmt=a.format)
        print(f"{name}: {len(ics['mass'])} particles")
    else:
        ics = uniform_sphere(a.n, a.radius, a.rho, a.cs)
        name = write_gas(a.output, ics, fmt=a.format)
        print(f"{name}: {len(ics['mass'])} particles, P = {ics['pressure']:.6g} (code units), "
              f"R90 = {mass_radius(ics['pos'], ics['mass']):.5f}")


if __name__ == "__main__":
    main()
