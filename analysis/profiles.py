#!/usr/bin/env python3
"""Surface density Sigma(r) and enclosed mass M(<r); over a snapshot series M(<R) against time
at chosen radii with the straight-line fit that gives the inflow rate Mdot (thesis Figs.
2.8-2.10, 3.4-3.5).

Radii are cylindrical, in the disk plane (x, y) about --center (--spherical: M(<r) within
spheres; Sigma is always per unit area of the plane). Sigma is in Msun pc^-2 and as a number
column in cm^-3 pc; M in Msun. Mdot = dM(<R)/dt in Msun/yr from a least-squares line through
M(<R, t) over --window (positive: mass flows in).

Writes STEM.png, STEM.csv (bin edges, Sigma and M(<r) of every snapshot), STEM.json and, with
--radius, STEM_series.csv (time and M(<R) per radius) with the fits in STEM.json.

    python3 -m analysis.profiles output/snapshot_100.hdf5 --rmax 300
    python3 -m analysis.profiles output/snapshot_*.hdf5 --radius 50 100 --window 50 250
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/profiles.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("profiles", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot file(s), in time order")
    p.add_argument("--rmax", type=float, metavar="PC",
                   help="outer radius of the profile in pc (default: the largest particle radius)")
    p.add_argument("--nbins", type=int, default=50, help="number of radial bins (default 50)")
    p.add_argument("--log", action="store_true", help="logarithmic bins from --rmin to --rmax")
    p.add_argument("--rmin", type=float, default=0.0, metavar="PC",
                   help="inner radius in pc (default 0; with --log: rmax/1000)")
    p.add_argument("--spherical", action="store_true",
                   help="M(<r) within spheres of radius r (default: within cylinders about the z axis)")
    p.add_argument("--radius", type=float, nargs="+", metavar="PC",
                   help="radii in pc at which to follow M(<R) over time and fit Mdot")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="time window in Myr of the Mdot fit (default: all snapshots)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: profiles)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def radii(snap, center_pc, spherical):
    rel = snap.pos * snap.units.pc - np.asarray(center_pc)
    r_cyl = np.hypot(rel[:, 0], rel[:, 1])
    return r_cyl, (np.linalg.norm(rel, axis=1) if spherical else r_cyl)


def fit_line(t, y):
    """Least-squares slope and intercept, and the slope's standard error."""
    if len(t) < 2 or np.ptp(t) == 0:
        return float("nan"), float("nan"), float("nan")
    A = np.column_stack([t, np.ones_like(t)])
    coef, res, _, _ = np.linalg.lstsq(A, y, rcond=None)
    err = float("nan")
    if len(t) > 2:
        resid = y - A @ coef
        err = float(np.sqrt(np.sum(resid ** 2) / (len(t) - 2) / np.sum((t - t.mean()) ** 2)))
    return float(coef[0]), float(coef[1]), err


def enclosed_mass(r_enc, mass, radius):
    """M(<R): the mass of the particles at r <= R."""
    return float(mass[r_enc <= radius].sum())


def mdot_fits(t_myr, menc_msun, radii_pc, window_myr=None):
    """The inflow rate Mdot = dM(<R)/dt from a least-squares line through M(<R, t) over the
    snapshots with t in window_myr (None: all): (selection mask, one fit dict per radius).
    menc_msun[k, j] is M(<radii_pc[j]) at t_myr[k]; Mdot is in Msun/yr, positive inwards."""
    t_myr = np.asarray(t_myr, dtype=float)
    sel = common.in_window(t_myr, window_myr)
    fits = []
    for j, R in enumerate(radii_pc):
        slope, icpt, err = fit_line(t_myr[sel], np.asarray(menc_msun, dtype=float)[sel, j])   # Msun/Myr
        fits.append({"radius_pc": R, "mdot_msun_per_yr": slope / 1e6, "mdot_error_msun_per_yr": err / 1e6,
                     "intercept_msun": icpt, "snapshots_in_window": int(sel.sum())})
    return sel, fits


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.nbins < 1:
        raise common.AnalysisError("--nbins must be at least 1")
    if args.rmax is not None and not args.rmax > args.rmin:
        raise common.AnalysisError("--rmax must exceed --rmin")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "profiles")
    snaps = []
    for path in args.snapshots:
        s = common.load(path, args, types)
        r_cyl, r_enc = radii(s, args.center, args.spherical)
        snaps.append((s, r_cyl, r_enc, s.mass * s.units.msun))
    rmax = args.rmax or max(max(r_cyl.max(), r_enc.max()) for _, r_cyl, r_enc, _ in snaps)
    if args.log:
        rmin = args.rmin if args.rmin > 0 else rmax / 1000.0
        edges = np.geomspace(rmin, rmax, args.nbins + 1)
    else:
        edges = np.linspace(args.rmin, rmax, args.nbins + 1)
    area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2)
    cols, names, per_snap = [edges[:-1], edges[1:]], ["r_inner_pc", "r_outer_pc"], []
    for k, (s, r_cyl, r_enc, m) in enumerate(snaps):
        sigma = np.histogram(r_cyl, bins=edges, weights=m)[0] / area
        n_col = sigma * common.SOLAR_MASS_G / common.PARSEC_CM ** 3 / (s.units.mu * common.PROTON_MASS_G)
        order = np.argsort(r_enc)
        cum = np.concatenate([[0.0], np.cumsum(m[order])])
        menc = cum[np.searchsorted(r_enc[order], edges[1:], side="right")]
        cols += [sigma, n_col, menc]
        names += ["sigma_msun_pc2_%d" % k, "N_cm3_pc_%d" % k, "M_enc_msun_%d" % k]
        per_snap.append({"snapshot": s.path, "time_myr": s.time * s.units.myr, "mass_msun": float(m.sum()),
                         "units": s.units.as_dict()})
    common.write_csv(stem + ".csv", cols, names,
                     "Sigma(r) per annulus [r_inner, r_outer) and M(<r_outer) (%s); column set k is snapshot k"
                     % ("spheres" if args.spherical else "cylinders"))
    result = {"snapshots": per_snap, "spherical": args.spherical, "center_pc": list(args.center)}
    series = None
    if args.radius:
        t = np.array([p["time_myr"] for p in per_snap])
        menc = np.array([[enclosed_mass(r_enc, m, R) for R in args.radius] for _, _, r_enc, m in snaps])
        sel, fits = mdot_fits(t, menc, args.radius, args.window)
        common.write_csv(stem + "_series.csv", [t] + [menc[:, j] for j in range(len(args.radius))],
                         ["time_myr"] + ["M_enc_msun_R%g" % R for R in args.radius], "M(<R) against time")
        result["mdot_fits"] = fits
        result["window_myr"] = args.window
        series = (t, menc, sel, fits)
    common.write_json(stem + ".json", result)
    plot(edges, cols, per_snap, series, args, png)
    print("wrote %s, %s.csv, %s.json%s" % (png, stem, stem, ", %s_series.csv" % stem if series else ""))
    return 0


def plot(edges, cols, per_snap, series, args, png):
    plt = common.pyplot()
    n = 3 if series else 2
    fig, axes = plt.subplots(1, n, figsize=(4.8 * n, 4.2))
    rc = 0.5 * (edges[1:] + edges[:-1])
    for k, p in enumerate(per_snap):
        sigma, menc = cols[2 + 3 * k], cols[4 + 3 * k]
        axes[0].plot(rc, np.where(sigma > 0, sigma, np.nan), drawstyle="steps-mid", label="t = %.3g Myr" % p["time_myr"])
        axes[1].plot(edges[1:], menc)
    axes[0].set_yscale("log")
    axes[0].set_xlabel("r [pc]")
    axes[0].set_ylabel(r"$\Sigma$ [M$_\odot$ pc$^{-2}$]")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("r [pc]")
    axes[1].set_ylabel(r"$M(<r)$ [M$_\odot$]")
    if args.log:
        for ax in axes[:2]:
            ax.set_xscale("log")
    if series:
        t, menc, sel, fits = series
        for j, f in enumerate(fits):
            line, = axes[2].plot(t, menc[:, j], "o", label="R = %g pc: %.3g M$_\\odot$/yr" % (f["radius_pc"], f["mdot_msun_per_yr"]))
            if np.isfinite(f["mdot_msun_per_yr"]):
                ts = t[sel]
                axes[2].plot(ts, f["mdot_msun_per_yr"] * 1e6 * ts + f["intercept_msun"], "-", color=line.get_color())
        axes[2].set_xlabel("t [Myr]")
        axes[2].set_ylabel(r"$M(<R)$ [M$_\odot$]")
        axes[2].legend(fontsize=7)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
