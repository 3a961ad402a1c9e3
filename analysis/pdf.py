#!/usr/bin/env python3
"""Mass-weighted density PDF with its lognormal fit, the mass-weighted median density, and the
mean and RMS number density over a snapshot series (thesis Figs. 2.11-2.15, eq. 2.17).

For each snapshot: n = rho/(mu m_p) per gas particle (cm^-3), x = ln(n/n0), and the mass
fraction per bin of x. The fit is the Gaussian of eq. 2.17 in x,

    f_M = C exp[-(x - mu)^2 / (2 sigma^2)],

with mean mu and dispersion sigma (the thesis prints the exponent as (x - |mu|)^2/sigma^2 with
its minus sign lost; the table also gives sigma_eq217 = sqrt(2) sigma, the width in that
literal form). n0 is by default the volume-weighted mean density M / sum(m/rho) of each
snapshot (then, for a lognormal, mu = +sigma^2/2), or the value of --n0. The mass-weighted
median density (half the mass above, half below) is n0 e^mu for a lognormal.

n_mean is the mass-weighted mean sum(m n)/sum(m) and n_rms = sqrt(sum(m n^2)/sum(m)); over a
series the table has one row per snapshot, and STEM.json adds the mean and the RMS about the
mean of n_mean over the snapshots in --window (default: all).

Writes STEM.png (the PDFs with their fits and medians; with several snapshots also n_mean and
n_rms against time), STEM.csv (one row per snapshot), STEM_pdf.csv (bin centres and the mass
fraction per bin of every snapshot) and STEM.json.

    python3 -m analysis.pdf output/snapshot_050.hdf5 output/snapshot_100.hdf5
    python3 -m analysis.pdf output/snapshot_*.hdf5 --window 50 100 --output pdf_nt2
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/pdf.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("pdf", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot file(s), in time order")
    p.add_argument("--n0", type=float, metavar="CM3",
                   help="reference number density n0 in cm^-3 (default: each snapshot's volume-weighted mean)")
    p.add_argument("--bin-width", type=float, default=0.1, metavar="DX",
                   help="bin width in x = ln(n/n0) (default 0.1)")
    p.add_argument("--range", type=float, nargs=2, metavar=("XMIN", "XMAX"),
                   help="range of x = ln(n/n0) (default: the data's)")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="time window in Myr for the series' mean and RMS of n_mean (default: all snapshots)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: density_pdf)")
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def gaussian(x, c, mu, sigma):
    return c * np.exp(-0.5 * ((x - mu) / sigma) ** 2)  # thesis eq. 2.17


def fit_lognormal(centres, fraction, x, weights):
    """(C, mu, sigma) of eq. 2.17 fitted to the binned mass fraction; the weighted moments of x
    start the fit (and are returned when it fails)."""
    from scipy.optimize import curve_fit
    m = np.average(x, weights=weights)
    s = np.sqrt(np.average((x - m) ** 2, weights=weights))
    width = centres[1] - centres[0] if len(centres) > 1 else 1.0
    guess = (width / (np.sqrt(2 * np.pi) * max(s, 1e-6)), m, max(s, 1e-6))
    if len(centres) < 4 or s == 0:
        return guess, False
    try:
        popt, _ = curve_fit(gaussian, centres, fraction, p0=guess, maxfev=10000)
    except (RuntimeError, ValueError):
        return guess, False
    popt[2] = abs(popt[2])
    return tuple(popt), True


def measure(snap, args):
    rho = snap.require("Density")
    n = snap.units.number_density_cm3(rho)
    m = snap.mass
    n0 = args.n0 if args.n0 else m.sum() / np.sum(m / n)
    x = np.log(n / n0)
    lo, hi = args.range if args.range else (x.min(), x.max())
    if not hi > lo:
        lo, hi = lo - args.bin_width, hi + args.bin_width
    nb = max(1, int(np.ceil((hi - lo) / args.bin_width)))
    edges = lo + args.bin_width * np.arange(nb + 1)
    hist, _ = np.histogram(x, bins=edges, weights=m)
    fraction = hist / m.sum()
    centres = 0.5 * (edges[1:] + edges[:-1])
    (c, mu, sigma), ok = fit_lognormal(centres, fraction, x, m)
    return {
        "snapshot": snap.path, "time_myr": snap.time * snap.units.myr, "n0_cm3": n0,
        "n_mean_cm3": float(np.sum(m * n) / m.sum()), "n_rms_cm3": float(np.sqrt(np.sum(m * n ** 2) / m.sum())),
        "n_median_cm3": common.weighted_quantile(n, m, 0.5),
        "fit_C": c, "fit_mu": mu, "fit_sigma": sigma, "sigma_eq217": np.sqrt(2.0) * sigma, "fit_converged": ok,
        "units": snap.units.as_dict(), "_centres": centres, "_fraction": fraction,
    }


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.bin_width > 0:
        raise common.AnalysisError("--bin-width must be positive")
    if args.n0 is not None and not args.n0 > 0:
        raise common.AnalysisError("--n0 must be positive")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "density_pdf")
    rows = [measure(common.load(p, args, types, need=("Density",)), args) for p in args.snapshots]
    keys = ["time_myr", "n0_cm3", "n_mean_cm3", "n_rms_cm3", "n_median_cm3", "fit_C", "fit_mu", "fit_sigma",
            "sigma_eq217"]
    common.write_csv(stem + ".csv", [[r[k] for r in rows] for k in keys], keys,
                     "mass-weighted density statistics; n in cm^-3, x = ln(n/n0), fit of thesis eq. 2.17\n"
                     "snapshots: " + " ".join(r["snapshot"] for r in rows))
    # the bins of all snapshots on one grid when --range fixes it, else each its own
    cols, names = [], []
    for k, r in enumerate(rows):
        cols += [r["_centres"], r["_fraction"]]
        names += ["x_%d" % k, "mass_fraction_%d" % k]
    cols = common.pad_columns(cols)
    common.write_csv(stem + "_pdf.csv", cols, names, "x = ln(n/n0) bin centres and mass fraction per bin; "
                     "column pair k is snapshot k of %s.csv" % os.path.basename(stem))
    times = np.array([r["time_myr"] for r in rows])
    sel = common.in_window(times, args.window)
    series = {}
    if sel.any():
        nm = np.array([r["n_mean_cm3"] for r in rows])[sel]
        series = {"window_myr": args.window, "snapshots_in_window": int(sel.sum()),
                  "n_mean_over_time_cm3": float(nm.mean()),
                  "n_mean_rms_about_mean_cm3": float(np.sqrt(np.mean((nm - nm.mean()) ** 2)))}
    common.write_json(stem + ".json", {"rows": [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows],
                                       "series": series, "bin_width": args.bin_width})
    plot(rows, png)
    print("wrote %s, %s.csv, %s_pdf.csv, %s.json" % (png, stem, stem, stem))
    return 0


def plot(rows, png):
    plt = common.pyplot()
    series = len(rows) > 1
    fig, axes = plt.subplots(1, 2 if series else 1, figsize=(10 if series else 5.5, 4.2), squeeze=False)
    ax = axes[0][0]
    for r in rows:
        line, = ax.semilogy(r["_centres"], np.where(r["_fraction"] > 0, r["_fraction"], np.nan), drawstyle="steps-mid",
                            label="t = %.3g Myr" % r["time_myr"])
        xs = np.linspace(r["_centres"][0], r["_centres"][-1], 300)
        ax.semilogy(xs, gaussian(xs, r["fit_C"], r["fit_mu"], r["fit_sigma"]), "--", color=line.get_color(), lw=0.8)
        ax.axvline(np.log(r["n_median_cm3"] / r["n0_cm3"]), color=line.get_color(), lw=0.8)
    top = max(r["_fraction"].max() for r in rows)
    ax.set_ylim(top * 1e-4, top * 2)
    ax.set_xlabel(r"$x = \ln(n/n_0)$")
    ax.set_ylabel("mass fraction")
    ax.legend(fontsize=7)
    if series:
        ax = axes[0][1]
        t = [r["time_myr"] for r in rows]
        ax.semilogy(t, [r["n_mean_cm3"] for r in rows], "o-", label=r"$n_{\rm ave}$ (mass-weighted)")
        ax.semilogy(t, [r["n_rms_cm3"] for r in rows], "s-", label=r"$n_{\rm RMS}$")
        ax.semilogy(t, [r["n_median_cm3"] for r in rows], "^-", label="median")
        ax.set_xlabel("t [Myr]")
        ax.set_ylabel(r"$n$ [cm$^{-3}$]")
        ax.legend(fontsize=7)
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
