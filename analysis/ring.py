#!/usr/bin/env python3
"""Ring edges along +x (the thesis's radial ring thickness, Fig. 3.3), the ring mass and its
vertical thickness (Table 3.2), for one snapshot or, over a series, against time.

The gas is taken in a narrow region about the +x axis through --center, projected along z:
a wedge |phi| <= W/2 (--wedge W degrees, the default 10) or a strip |y| <= W/2, x > 0
(--strip W pc). Its surface density Sigma(r) along the axis, in bins of --bin-width, gives
the edges r_min and r_max of the ring, by --edges:
  threshold (default): from the peak of Sigma within --range, the radii inwards and
             outwards where Sigma first falls below --fraction of the peak (linear
             interpolation between bin centres; an edge is found to within a bin width);
  quantile:  the radii below which the fractions QLO and QHI (--quantiles) of the region's
             mass within --range lie.
r_max - r_min is the ring's radial thickness. The ring mass is the mass of all the gas (every
azimuth) at cylindrical radius r_min <= r <= r_max, or between the radii of --mass-between;
H_rms and H_half (analysis.common.vertical_thickness: RMS and half-mass |z - z_c|) are the
vertical thickness of that gas.

Writes STEM.png (Sigma along +x with the edges; with several snapshots also r_min, r_max and
the ring mass against time), STEM.csv (one row per snapshot, in time order), STEM_profile.csv
(bin edges and Sigma of every snapshot) and STEM.json.

With --runs DIR... (the eight runs of Table 3.1: output/SBLSP ... output/FBHT) every run's
snapshots (DIR/--pattern) are measured and Fig. 3.3 is drawn for all of them in one panel: the
ring's span r_min..r_max against time, black for a slow bar and blue for a fast one
(/Parameters/OmegaBar below or above --fast-bar, else the name's SB/FB), dashed with turbulence
(/Code/BuildFlags DRIVING=1, else a name ending in T), the runs side by side at each time;
and each run's ring mass against time in a second panel. STEM_runs.csv has one row per run and
snapshot.

    python3 -m analysis.ring output/snapshot_200.hdf5 --range 50 1500
    python3 -m analysis.ring output/snapshot_*.hdf5 --strip 20 --fraction 0.2 --output ring_sblt
    gcturb-ring --runs output/{SB,FB}{LSP,HSP,LT,HT} --range 50 1500 --output fig3_3
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/ring.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("ring", __doc__)
    p.add_argument("snapshots", nargs="*", help="snapshot file(s) (any order: rows are sorted by time)")
    p.add_argument("--runs", nargs="+", metavar="DIR",
                   help="run directories (instead of snapshots): all runs in one figure, as Figs. 3.3-3.5")
    p.add_argument("--labels", nargs="+", metavar="NAME",
                   help="the runs' names, one per --runs directory (default: each directory's name); they "
                        "also decide a run's style when its snapshots do not")
    p.add_argument("--pattern", default="snapshot_*.hdf5",
                   help="snapshot files of a run directory, a glob (default snapshot_*.hdf5)")
    p.add_argument("--fast-bar", type=float, default=50.0, metavar="KM_S_KPC",
                   help="OmegaBar above which a run is a fast bar (default 50: Table 3.1's 40 and 63)")
    region = p.add_mutually_exclusive_group()
    region.add_argument("--wedge", type=float, metavar="DEG",
                        help="full opening angle in degrees of the wedge about +x (default 10)")
    region.add_argument("--strip", type=float, metavar="PC",
                        help="full width in pc of a strip |y| <= W/2, x > 0 about +x (instead of a wedge)")
    p.add_argument("--bin-width", type=float, metavar="PC",
                   help="radial bin width in pc (default: a 200th of the outer end of --range)")
    p.add_argument("--range", type=float, nargs=2, metavar=("RIN", "ROUT"),
                   help="radii in pc searched for the ring (default: 0 to the largest radius in the region); "
                        "excludes e.g. a central concentration")
    p.add_argument("--edges", choices=("threshold", "quantile"), default="threshold",
                   help="how the edges are found (default threshold; see above)")
    p.add_argument("--fraction", type=float, default=0.1,
                   help="threshold edges: where Sigma falls below this fraction of its peak (default 0.1)")
    p.add_argument("--quantiles", type=float, nargs=2, default=(0.05, 0.95), metavar=("QLO", "QHI"),
                   help="quantile edges: the mass fractions at r_min and r_max (default 0.05 0.95)")
    p.add_argument("--mass-between", type=float, nargs=2, metavar=("R1", "R2"),
                   help="ring mass between these radii in pc (default: between the detected edges)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: ring)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def axis_region(rel, args):
    """Mask of the particles in the wedge or strip about +x, and the area factor a(r1, r2)
    of the region between radii r1 < r2 (pc^2)."""
    x, y = rel[:, 0], rel[:, 1]
    if args.strip is not None:
        half = 0.5 * args.strip
        # x > 0 and |y| <= W/2; the radius along the strip is x (thin strip: r ~ x)
        return (x > 0) & (np.abs(y) <= half), lambda r1, r2: args.strip * (r2 - r1), x
    half = np.radians(0.5 * (args.wedge if args.wedge is not None else 10.0))
    r = np.hypot(x, y)
    return np.abs(np.arctan2(y, x)) <= half, lambda r1, r2: half * (r2 ** 2 - r1 ** 2), r


def crossing(centres, sigma, k_in, k_out, threshold):
    """The radius between bin centres k_in (above threshold) and k_out (below) where the linear
    interpolation of Sigma equals the threshold."""
    s_in, s_out = sigma[k_in], sigma[k_out]
    return float(centres[k_in] + (centres[k_out] - centres[k_in]) * (s_in - threshold) / (s_in - s_out))


def threshold_edges(edges, sigma, fraction):
    centres = 0.5 * (edges[1:] + edges[:-1])
    k_peak = int(np.argmax(sigma))
    thr = fraction * sigma[k_peak]
    below = np.flatnonzero(sigma < thr)
    outer, inner = below[below > k_peak], below[below < k_peak]
    r_max = crossing(centres, sigma, outer[0] - 1, outer[0], thr) if len(outer) else float(edges[-1])
    r_min = crossing(centres, sigma, inner[-1] + 1, inner[-1], thr) if len(inner) else float(edges[0])
    return r_min, r_max, float(centres[k_peak]), float(sigma[k_peak])


def measure(snap, args, rng):
    u = snap.units
    rel = snap.pos * u.pc - np.asarray(args.center)
    m = snap.mass * u.msun
    in_region, area, r_axis = axis_region(rel, args)
    r_lo, r_hi = rng if rng else (0.0, float(r_axis[in_region].max()) if in_region.any() else 0.0)
    sel = in_region & (r_axis >= r_lo) & (r_axis <= r_hi)
    if not sel.any() or not r_hi > r_lo:
        raise common.AnalysisError("%s: no gas along +x within radii %g..%g pc" % (snap.path, r_lo, r_hi))
    width = args.bin_width or r_hi / 200.0
    nb = max(1, int(np.ceil((r_hi - r_lo) / width - 1e-9)))
    edges = r_lo + width * np.arange(nb + 1)
    sigma = np.histogram(r_axis[sel], bins=edges, weights=m[sel])[0] / area(edges[:-1], edges[1:])
    if args.edges == "threshold":
        r_min, r_max, r_peak, s_peak = threshold_edges(edges, sigma, args.fraction)
    else:
        r_min = common.weighted_quantile(r_axis[sel], m[sel], args.quantiles[0])
        r_max = common.weighted_quantile(r_axis[sel], m[sel], args.quantiles[1])
        k = int(np.argmax(sigma))
        r_peak, s_peak = float(0.5 * (edges[k] + edges[k + 1])), float(sigma[k])
    m1, m2 = args.mass_between if args.mass_between else (r_min, r_max)
    r_cyl = np.hypot(rel[:, 0], rel[:, 1])
    ring = (r_cyl >= m1) & (r_cyl <= m2)
    h_rms, h_half = common.vertical_thickness(rel[ring, 2], m[ring])
    return {"snapshot": snap.path, "time_myr": snap.time * u.myr, "r_min_pc": r_min, "r_max_pc": r_max,
            "radial_thickness_pc": r_max - r_min, "r_peak_pc": r_peak, "sigma_peak_msun_pc2": s_peak,
            "ring_mass_msun": float(m[ring].sum()), "mass_r1_pc": m1, "mass_r2_pc": m2,
            "H_rms_pc": h_rms, "H_half_pc": h_half, "_edges": edges, "_sigma": sigma}


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.wedge is not None and not 0 < args.wedge <= 360:
        raise common.AnalysisError("--wedge must be in (0, 360] degrees")
    if args.strip is not None and not args.strip > 0:
        raise common.AnalysisError("--strip must be positive")
    if args.bin_width is not None and not args.bin_width > 0:
        raise common.AnalysisError("--bin-width must be positive")
    if args.range and not 0 <= args.range[0] < args.range[1]:
        raise common.AnalysisError("--range needs 0 <= RIN < ROUT")
    if not 0 < args.fraction < 1:
        raise common.AnalysisError("--fraction must be in (0, 1)")
    if not 0 <= args.quantiles[0] < args.quantiles[1] <= 1:
        raise common.AnalysisError("--quantiles needs 0 <= QLO < QHI <= 1")
    if args.mass_between and not 0 <= args.mass_between[0] < args.mass_between[1]:
        raise common.AnalysisError("--mass-between needs 0 <= R1 < R2")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "ring")
    if args.runs:
        return main_runs(args, types, png, stem)
    if not args.snapshots:
        raise common.AnalysisError("give snapshot files or --runs DIR ...")
    rows = sorted((measure(common.load(p, args, types), args, args.range) for p in args.snapshots),
                  key=lambda r: r["time_myr"])
    keys = ["time_myr", "r_min_pc", "r_max_pc", "radial_thickness_pc", "r_peak_pc", "sigma_peak_msun_pc2",
            "ring_mass_msun", "mass_r1_pc", "mass_r2_pc", "H_rms_pc", "H_half_pc"]
    region = "strip |y| <= %g pc" % (0.5 * args.strip) if args.strip else "wedge of %g deg" % (args.wedge or 10.0)
    how = ("Sigma below %g of its peak" % args.fraction if args.edges == "threshold"
           else "mass quantiles %g, %g" % tuple(args.quantiles))
    common.write_csv(stem + ".csv", [[r[k] for r in rows] for k in keys], keys,
                     "ring edges along +x (%s; %s); ring mass at mass_r1 <= r_cyl <= mass_r2\nsnapshots: %s"
                     % (region, how, " ".join(r["snapshot"] for r in rows)))
    cols, names = [], []
    for k, r in enumerate(rows):
        cols += [r["_edges"][:-1], r["_edges"][1:], r["_sigma"]]
        names += ["r_inner_pc_%d" % k, "r_outer_pc_%d" % k, "sigma_msun_pc2_%d" % k]
    cols = common.pad_columns(cols)
    common.write_csv(stem + "_profile.csv", cols, names,
                     "Sigma along +x (%s) per bin; column set k is row k of %s.csv" % (region, os.path.basename(stem)))
    common.write_json(stem + ".json", {"rows": [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows],
                                       "region": region, "edges": how, "center_pc": list(args.center)})
    plot(rows, png)
    print("wrote %s, %s.csv, %s_profile.csv, %s.json" % (png, stem, stem, stem))
    return 0


def run_style(snap, name, fast_bar):
    """(fast bar?, turbulence?) of a run, from its snapshot's parameters and build flags, else
    from its name (Table 3.1: SB/FB..., ...T for the turbulent ones)."""
    omega = (snap.header.get("Parameters", {}) or {}).get("OmegaBar")
    fast = float(omega) > fast_bar if omega is not None else name.upper().startswith("FB")
    driving = common.build_flag(snap.header, "DRIVING")
    turbulent = driving == "1" if driving is not None else name.upper().endswith("T")
    return bool(fast), bool(turbulent)


def main_runs(args, types, png, stem):
    import glob
    if args.labels is not None and len(args.labels) != len(args.runs):
        raise common.AnalysisError("--labels: %d names for %d --runs directories" % (len(args.labels), len(args.runs)))
    labels = args.labels or [os.path.basename(os.path.normpath(d)) for d in args.runs]
    runs = []
    for d, name in zip(args.runs, labels):
        files = sorted(glob.glob(os.path.join(d, args.pattern)))
        if not files:
            raise common.AnalysisError("%s: no snapshot matches %s" % (d, args.pattern))
        snaps = [common.load(f, args, types) for f in files]
        rows = sorted((measure(s, args, args.range) for s in snaps), key=lambda r: r["time_myr"])
        fast, turbulent = run_style(snaps[0], name, args.fast_bar)
        runs.append({"run": name, "directory": d, "fast_bar": fast, "turbulence": turbulent, "rows": rows})
    keys = ["time_myr", "r_min_pc", "r_max_pc", "radial_thickness_pc", "ring_mass_msun", "H_rms_pc", "H_half_pc"]
    table = [(k, r) for k, run in enumerate(runs) for r in run["rows"]]
    common.write_csv(stem + "_runs.csv", [[k for k, _ in table]] + [[r[key] for _, r in table] for key in keys],
                     ["run_index"] + keys, "ring edges along +x per run and snapshot (Fig. 3.3); runs: %s"
                     % " ".join("%d=%s" % (k, run["run"]) for k, run in enumerate(runs)))
    common.write_json(stem + ".json", {"runs": [dict(run, rows=[{k: v for k, v in r.items() if not k.startswith("_")}
                                                                 for r in run["rows"]]) for run in runs],
                                       "center_pc": list(args.center)})
    plot_runs(runs, png)
    print("wrote %s, %s_runs.csv, %s.json (%d runs)" % (png, stem, stem, len(runs)))
    return 0


def plot_runs(runs, png):
    """Fig. 3.3: each run's r_min..r_max against time, the runs side by side; and each run's
    ring mass against time."""
    plt = common.pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.6))
    times = sorted({r["time_myr"] for run in runs for r in run["rows"]})
    step = min(np.diff(times)) if len(times) > 1 else 1.0
    for k, run in enumerate(runs):
        colour, ls = ("b" if run["fast_bar"] else "k"), ("--" if run["turbulence"] else "-")
        shift = (k - 0.5 * (len(runs) - 1)) * 0.8 * step / max(len(runs), 1)
        t = np.array([r["time_myr"] for r in run["rows"]]) + shift
        lo, hi = [r["r_min_pc"] for r in run["rows"]], [r["r_max_pc"] for r in run["rows"]]
        a1.vlines(t, lo, hi, colors=colour, linestyles=ls, label=run["run"])
        a1.plot(t, lo, "_", color=colour, ms=6)
        a1.plot(t, hi, "_", color=colour, ms=6)
        a2.plot(t - shift, [r["ring_mass_msun"] for r in run["rows"]], color=colour, ls=ls, marker="o", ms=3,
                label=run["run"])
    a1.set_xlabel("t [Myr]")
    a1.set_ylabel("ring radius along +x [pc]")
    a1.legend(fontsize=7, ncol=2)
    a2.set_xlabel("t [Myr]")
    a2.set_ylabel(r"$M_{\rm ring}$ [M$_\odot$]")
    common.save_figure(fig, png)


def plot(rows, png):
    plt = common.pyplot()
    series = len(rows) > 1
    fig, axes = plt.subplots(1, 3 if series else 1, figsize=(14 if series else 5.5, 4.2), squeeze=False)
    ax = axes[0][0]
    for r in rows:
        c = 0.5 * (r["_edges"][1:] + r["_edges"][:-1])
        line, = ax.plot(c, r["_sigma"], drawstyle="steps-mid", label="t = %.3g Myr" % r["time_myr"])
        for x in (r["r_min_pc"], r["r_max_pc"]):
            ax.axvline(x, color=line.get_color(), lw=0.8, ls="--")
    ax.set_xlabel("r along +x [pc]")
    ax.set_ylabel(r"$\Sigma$ [M$_\odot$ pc$^{-2}$]")
    ax.legend(fontsize=7)
    if series:
        t = [r["time_myr"] for r in rows]
        ax = axes[0][1]
        ax.vlines(t, [r["r_min_pc"] for r in rows], [r["r_max_pc"] for r in rows])   # as Fig. 3.3
        ax.plot(t, [r["r_min_pc"] for r in rows], "_", ms=10, color="k")
        ax.plot(t, [r["r_max_pc"] for r in rows], "_", ms=10, color="k")
        ax.set_xlabel("t [Myr]")
        ax.set_ylabel("ring radius along +x [pc]")
        ax = axes[0][2]
        ax.plot(t, [r["ring_mass_msun"] for r in rows], "o-")
        ax.set_xlabel("t [Myr]")
        ax.set_ylabel(r"$M_{\rm ring}$ [M$_\odot$]")
    common.save_figure(fig, png)


if __name__ == "__main__":
    sys.exit(common.run_command(main))
