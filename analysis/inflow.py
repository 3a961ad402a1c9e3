#!/usr/bin/env python3
"""Instantaneous mass inflow rate through radii over a snapshot series.

For each radius R the rate is the mass flux through a thin shell [R - dR/2, R + dR/2]:

    Mdot_in(R) = -sum_shell m_i v_r,i / dR      (v_r = r-hat . v; positive: mass flows in)

in Msun/yr, with 3-D radii about --center (--cylindrical: radii and v_R in the x-y plane, the
flux through a cylinder). This complements the straight-line fit of M(<R) against time in
analysis.profiles, which averages the net rate over a window.

Writes STEM.png (Mdot_in against time per radius), STEM.csv (time and Mdot_in per radius)
and STEM.json (also the mean over the snapshots in --window).

    python3 -m analysis.inflow output/snapshot_*.hdf5 --radius 2 5 10 --shell 0.5
"""

import os
import sys

if not __package__:  # run as a script (python3 analysis/inflow.py): find the package beside it
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis import common

import numpy as np  # after the package: it names a missing numpy and the fix


def build_parser():
    p = common.new_parser("inflow", __doc__)
    p.add_argument("snapshots", nargs="+", help="snapshot file(s), in time order")
    p.add_argument("--radius", type=float, nargs="+", required=True, metavar="PC", help="radii in pc")
    p.add_argument("--shell", type=float, metavar="PC",
                   help="shell thickness dR in pc (default: a tenth of the smallest radius)")
    p.add_argument("--cylindrical", action="store_true", help="cylinders about the z axis instead of spheres")
    p.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="time window in Myr of the mean rate (default: all snapshots)")
    p.add_argument("--output", "-o", metavar="STEM", help="output stem (default: inflow)")
    common.add_center_option(p)
    common.add_type_option(p)
    common.add_unit_options(p)
    return p


def inflow_rates(snap, radii_pc, shell_pc, center_pc, cylindrical):
    """Mdot_in in Msun/yr through each radius."""
    u = snap.units
    rel = snap.pos * u.pc - np.asarray(center_pc)
    vel = snap.vel * u.km_s
    if cylindrical:
        rel, vel = rel[:, :2], vel[:, :2]
    r = np.linalg.norm(rel, axis=1)
    vr = np.sum(rel * vel, axis=1) / np.maximum(r, 1e-300)              # km/s
    m = snap.mass * u.msun
    rates = []
    for R in radii_pc:
        k = np.abs(r - R) < 0.5 * shell_pc
        flux = -np.sum(m[k] * vr[k]) / shell_pc                         # Msun km/s / pc
        rates.append(flux * common.KM_CM / common.PARSEC_CM * common.YEAR_S)   # -> Msun/yr
    return np.array(rates)


def main(argv=None):
    args = build_parser().parse_args(argv)
    if min(args.radius) <= 0:
        raise common.AnalysisError("--radius values must be positive")
    shell = args.shell or 0.1 * min(args.radius)
    if not shell > 0:
        raise common.AnalysisError("--shell must be positive")
    types = common.parse_types(args.types)
    png, stem = common.output_paths(args.output, "inflow")
    times, rates = [], []
    for path in args.snapshots:
        s = common.load(path, args, types)
        times.append(s.time * s.units.myr)
        rates.append(inflow_rates(s, args.radius, shell, args.center, args.cylindrical))
    t, rates = np.array(times), np.array(rates)
    sel = common.in_window(t, args.window)
    common.write_csv(stem + ".csv", [t] + [rates[:, j] for j in range(len(args.radius))],
                     ["time_myr"] + ["mdot_in_msun_per_yr_R%g" % R for R in args.radius],
                     "mass inflow rate through %s of radius R (shell %g pc); positive inwards"
                     % ("cylinders" if args.cylindrical else "spheres", shell))
    common.write_json(stem + ".json", {
        "snapshots": args.snapshots, "time_myr": t, "radius_pc": args.radius, "shell_pc": shell,
        "cylindrical": args.cylindrical, "mdot_in_msun_per_yr": rates, "window_myr": args.window,
        "mean_in_window_msun_per_yr": (rates[sel].mean(axis=0) if sel.any() else None)})
    plt = common.pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    for j, R in enumerate(args.radius):
        ax.plot(t, rates[:, j], "o-", label="R = %g pc" % R)
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel("t [Myr]")
    ax.set_ylabel(r"$\dot M_{\rm in}$ [M$_\odot$ yr$^{-1}$]")
    ax.legend(fontsize=7)
    common.save_figure(fig, png)
    print("wrote %s, %s.csv, %s.json" % (png, stem, stem))
    return 0


if __name__ == "__main__":
    sys.exit(common.run_command(main))
